// Shadowless: the pybind11 module shadowless.core, exposing the VTK-free core to numpy.
//
//   compute_field(volume, *, ...) -> Field   precompute the ambient light field (Eqs 7-12)
//   render(volume, *, ...) -> (image, stats) CPU fusion ray caster (Eqs 13-16), or the
//                                            fusion shader through the headless GL host
//                                            (backend='egl' | 'osmesa' | 'auto')
//   render_reference(volume, *, ...)         the reference renderer: the fusion with the
//                                            ambient term gathered, no field (docs/reference.md)
//   gl_backends()                            which GL host backends work here
//   presets(), preset(), parameter_specs(), check_parameter(), enum_specs(),
//   shading_reads_field(), resolve_sample_distance(), check_spacing(), volume_limits(),
//   camera_framing(), parse_opacity(), parse_color(), finite_range(), write_exr(), read_exr()
//
// Volumes are 3-D numpy arrays indexed [z, y, x] (C order, i.e. VTK's x-fastest point
// order), used in place when C-contiguous. compute_field and render take everything but
// the volume by keyword; every default is the core's (Limits.h, the core's structs), never
// re-typed. std::invalid_argument from the core becomes ValueError, prefixed with the
// Python function's name where the module calls the core's checks (prefixed()).
#include "shadowless/AmbientField.h"
#include "shadowless/Enums.h"
#include "shadowless/ErrorBudget.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/Interpolation.h"
#include "shadowless/KeyLights.h"
#include "shadowless/LightRig.h"
#include "shadowless/Limits.h"
#include "shadowless/ReferenceRenderer.h"
#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"
#ifdef SHADOWLESS_WITH_GLHOST
#include "shadowless/gl/Host.h"
#endif

#include <map>
#include <memory>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#ifndef SHADOWLESS_VERSION
#define SHADOWLESS_VERSION "0.1.0"
#endif

namespace py = pybind11;
using namespace shadowless;

namespace
{
// ---- small helpers --------------------------------------------------------------------

std::string reprOf(py::handle h)
{
  return py::repr(h).cast<std::string>();
}

std::string strOf(py::handle h)
{
  return py::str(h).cast<std::string>();
}

std::string num(double v)
{
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

[[noreturn]] void valueError(const std::string& msg)
{
  throw py::value_error(msg);
}

[[noreturn]] void raise(PyObject* type, const std::string& msg)
{
  PyErr_SetString(type, msg.c_str());
  throw py::error_already_set();
}

bool isSequence(py::handle obj)
{
  return PySequence_Check(obj.ptr()) && !py::isinstance<py::str>(obj) &&
    !py::isinstance<py::bytes>(obj);
}

double toDouble(py::handle obj, const std::string& what)
{
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj))
  {
    valueError(what);
  }
  try
  {
    return obj.cast<double>();
  }
  catch (const py::cast_error&)
  {
    valueError(what);
  }
}

/// n numbers from a Python sequence (tuple, list, 1-D array); ValueError otherwise.
std::vector<double> numbers(py::handle obj, std::size_t n, const std::string& what)
{
  if (!isSequence(obj))
  {
    valueError(what + ", got " + reprOf(obj));
  }
  py::sequence s = py::reinterpret_borrow<py::sequence>(obj);
  if (s.size() != n)
  {
    valueError(what + ", got " + reprOf(obj));
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    out[i] = toDouble(s[i], what + ", got " + reprOf(obj));
  }
  return out;
}

glm::dvec3 vec3Arg(const std::string& fn, const char* name, py::handle obj)
{
  const auto v = numbers(obj, 3, fn + ": " + name + " must be 3 numbers (x, y, z)");
  return glm::dvec3(v[0], v[1], v[2]);
}

py::tuple tuple3(const glm::dvec3& v)
{
  return py::make_tuple(v.x, v.y, v.z);
}

/// Run a check of the core; the std::invalid_argument it throws (which names the value and
/// the limit) becomes a ValueError that names the Python function too.
template <typename F>
void prefixed(const std::string& fn, F&& check)
{
  try
  {
    check();
  }
  catch (const std::invalid_argument& e)
  {
    valueError(fn + ": " + e.what());
  }
}

/// Range check against the one table of limits (Limits.h), naming the Python argument.
void checkParameterArg(const std::string& fn, const char* arg, const char* specName, double value)
{
  prefixed(fn, [&] { checkParameter(specName, value, arg); });
}

/// A spacing the core accepts (checkSpacing, Volume.h).
glm::dvec3 spacingArg(const std::string& fn, py::handle obj)
{
  const glm::dvec3 spacing = vec3Arg(fn, "spacing", obj);
  prefixed(fn, [&] { checkSpacing(spacing); });
  return spacing;
}

glm::dvec3 originArg(const std::string& fn, py::handle obj)
{
  const glm::dvec3 origin = vec3Arg(fn, "origin", obj);
  if (!(std::isfinite(origin.x) && std::isfinite(origin.y) && std::isfinite(origin.z)))
  {
    valueError(fn + ": origin must be 3 finite numbers, got " + reprOf(obj));
  }
  return origin;
}

// ---- volumes ----------------------------------------------------------------------------

/// The image's direction matrix (VolumeView::direction): None for the identity, or 9
/// numbers row-major / a 3x3 nested sequence or array, column j index axis j in the world.
glm::dmat3 directionArg(const std::string& fn, py::handle obj)
{
  glm::dmat3 d(1.0);
  if (obj.is_none())
  {
    return d;
  }
  const std::string what = fn + ": direction must be None or 9 numbers (3x3, row-major)";
  py::object flat;
  try
  {
    flat = py::module_::import("numpy").attr("asarray")(obj, "float64").attr("reshape")(-1);
  }
  catch (const py::error_already_set&)
  {
    valueError(what + ", got " + reprOf(obj));
  }
  const auto v = numbers(flat.attr("tolist")(), 9, what + ", got " + reprOf(obj));
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      d[c][r] = v[3 * r + c]; // glm is column-major
    }
  }
  return d;
}

py::tuple directionTuple(const glm::dmat3& d)
{
  py::list l;
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      l.append(d[c][r]);
    }
  }
  return py::tuple(l);
}

struct VolumeArg
{
  py::array array; ///< keeps the (possibly copied) data alive while the view is used
  VolumeView view;
};

const char* const AllowedDtypes = "uint8, int16, uint16, int32, float32, float64";

VolumeArg volumeArg(const std::string& fn, py::handle obj, py::handle spacing, py::handle origin,
  py::handle direction = py::none())
{
  if (!py::isinstance<py::array>(obj))
  {
    throw py::type_error(fn + ": volume must be a 3-D numpy array indexed [z, y, x], got " +
      strOf(py::type::handle_of(obj).attr("__name__")));
  }
  VolumeArg out;
  out.array = py::reinterpret_borrow<py::array>(obj);
  py::array& a = out.array;
  if (a.ndim() == 4)
  {
    // As the mapper: one component per point; the caller picks one, e.g. volume[..., 0].
    valueError(fn + ": volume must be a 3-D array indexed [z, y, x], got ndim=4 (shape " +
      reprOf(py::getattr(a, "shape")) + "), i.e. " + std::to_string(a.shape(3)) +
      " components per point; only single-component scalars are supported (select one, e.g. "
      "volume[..., 0])");
  }
  if (a.ndim() != 3)
  {
    valueError(fn + ": volume must be a 3-D array indexed [z, y, x], got ndim=" +
      std::to_string(a.ndim()) + " (shape " + reprOf(py::getattr(a, "shape")) + ")");
  }
  if (a.size() == 0)
  {
    valueError(fn + ": volume is empty (shape " + reprOf(py::getattr(a, "shape")) +
      "); every axis needs at least one point");
  }
  for (int d = 0; d < 3; ++d)
  {
    if (a.shape(d) > INT_MAX)
    {
      valueError(fn + ": volume axis " + std::to_string(d) + " has " +
        std::to_string(a.shape(d)) + " points, more than " + std::to_string(INT_MAX));
    }
  }
  const py::dtype dt = a.dtype();
  const char kind = dt.kind();
  const auto size = dt.itemsize();
  ScalarType type;
  if (kind == 'u' && size == 1)
    type = ScalarType::UInt8;
  else if (kind == 'i' && size == 2)
    type = ScalarType::Int16;
  else if (kind == 'u' && size == 2)
    type = ScalarType::UInt16;
  else if (kind == 'i' && size == 4)
    type = ScalarType::Int32;
  else if (kind == 'f' && size == 4)
    type = ScalarType::Float32;
  else if (kind == 'f' && size == 8)
    type = ScalarType::Float64;
  else
  {
    valueError(fn + ": volume has dtype " + strOf(dt) +
      ", which is not supported; allowed dtypes: " + AllowedDtypes);
  }
  if (!py::getattr(dt, "isnative").cast<bool>())
  {
    // Byte-swapped data (e.g. '>i2'): one native copy.
    a = a.attr("astype")(dt.attr("newbyteorder")("="));
  }
  if (!(a.flags() & py::array::c_style) ||
    !(a.flags() & py::detail::npy_api::NPY_ARRAY_ALIGNED_))
  {
    // Strided views, Fortran order, misaligned buffers: one contiguous copy.
    a = py::module_::import("numpy").attr("ascontiguousarray")(a);
  }
  out.view.data = a.data();
  out.view.type = type;
  out.view.dims = { static_cast<int>(a.shape(2)), static_cast<int>(a.shape(1)),
    static_cast<int>(a.shape(0)) };
  out.view.spacing = spacingArg(fn, spacing);
  out.view.origin = originArg(fn, origin);
  out.view.direction = directionArg(fn, direction);
  prefixed(fn, [&] { out.view.validate(); });
  return out;
}

// ---- transfer functions -----------------------------------------------------------------

std::vector<OpacityPoint> opacityArg(const std::string& fn, py::handle obj)
{
  std::vector<OpacityPoint> out;
  if (obj.is_none())
  {
    return out;
  }
  if (py::isinstance<py::str>(obj))
  {
    return TransferFunction::parseOpacity(obj.cast<std::string>());
  }
  const std::string what = fn + ": opacity must be a sequence of (x, a) pairs or a string \"x:a,...\"";
  if (!isSequence(obj))
  {
    valueError(what + ", got " + reprOf(obj));
  }
  for (py::handle item : py::reinterpret_borrow<py::sequence>(obj))
  {
    const auto v = numbers(item, 2, what + "; bad item");
    out.push_back({ v[0], v[1] });
  }
  return out;
}

std::vector<ColorPoint> colorArg(const std::string& fn, py::handle obj)
{
  std::vector<ColorPoint> out;
  if (obj.is_none())
  {
    return out;
  }
  if (py::isinstance<py::str>(obj))
  {
    return TransferFunction::parseColor(obj.cast<std::string>());
  }
  const std::string what =
    fn + ": color must be a sequence of (x, r, g, b) tuples or a string \"x:r:g:b,...\"";
  if (!isSequence(obj))
  {
    valueError(what + ", got " + reprOf(obj));
  }
  for (py::handle item : py::reinterpret_borrow<py::sequence>(obj))
  {
    const auto v = numbers(item, 4, what + "; bad item");
    out.push_back({ v[0], v[1], v[2], v[3] });
  }
  return out;
}

TransferFunction tfArg(const std::string& fn, py::handle opacity, py::handle color, double unitDistance,
  py::handle gradientOpacity = py::none())
{
  TransferFunction tf;
  prefixed(fn, [&] {
    tf.opacity = opacityArg(fn, opacity);
    tf.color = colorArg(fn, color);
    tf.gradientOpacity = opacityArg(fn + " (gradient_opacity)", gradientOpacity);
  });
  if (!(std::isfinite(unitDistance) && unitDistance > 0.0))
  {
    valueError(fn + ": unit_distance must be a finite number > 0, got " + num(unitDistance));
  }
  tf.unitDistance = unitDistance;
  prefixed(fn, [&] { tf.validate(); });
  return tf;
}

/// The scalar range the tables span: scalar_range, or the volume's finite range; an
/// empty range [r, r] is widened to [r, r + 1].
std::array<double, 2> rangeArg(const std::string& fn, py::handle scalarRange, const VolumeView& v)
{
  std::array<double, 2> r;
  if (scalarRange.is_none())
  {
    py::gil_scoped_release release;
    r = v.finiteRange();
  }
  else
  {
    const auto s = numbers(scalarRange, 2, fn + ": scalar_range must be None or (min, max)");
    if (!(std::isfinite(s[0]) && std::isfinite(s[1]) && s[0] <= s[1]))
    {
      valueError(fn + ": scalar_range must be finite with min <= max, got " + reprOf(scalarRange));
    }
    r = { s[0], s[1] };
  }
  if (r[0] == r[1])
  {
    r[1] = r[0] + 1.0;
  }
  return r;
}

// ---- enumerations, with the Python spellings ------------------------------------------

/// A core enumeration's table (Enums.h), typed by its enum.
template <typename E>
struct Choices
{
  const EnumSpec& spec;
};

template <typename E>
E choiceArg(const std::string& fn, const char* arg, const std::string& value, const Choices<E>& choices)
{
  for (const EnumEntry& e : choices.spec.entries)
  {
    if (value == e.name)
    {
      return static_cast<E>(e.value);
    }
  }
  valueError(fn + ": " + arg + "='" + value + "' is not allowed; allowed: " + choices.spec.names());
}

const Choices<LightSet> LightSets{ lightSetSpec() };
const Choices<FieldPrecision> Precisions{ fieldPrecisionSpec() };
const Choices<FieldSampling> Samplings{ fieldSamplingSpec() };
const Choices<ShadingMode> Modes{ shadingModeSpec() };
const Choices<AmbientInterpolation> Interpolations{ ambientInterpolationSpec() };
const Choices<TransmittedReading> TransmittedReadings{ transmittedReadingSpec() };

/// The field scales allowed: 1/d for the powers of two d in the divisor's range.
std::vector<int> allowedDivisors()
{
  std::vector<int> out;
  for (int d = limits::FieldResolutionDivisorMin; d <= limits::FieldResolutionDivisorMax; d *= 2)
  {
    out.push_back(d);
  }
  return out;
}

int divisorArg(const std::string& fn, double fieldScale)
{
  std::string allowed;
  for (int d : allowedDivisors())
  {
    if (std::abs(fieldScale * d - 1.0) < 1e-9)
    {
      return d;
    }
    allowed += (allowed.empty() ? "" : ", ") + num(1.0 / d);
  }
  valueError(fn + ": field_scale=" + num(fieldScale) + " is not allowed; allowed: " + allowed);
}

// ---- the Field object -------------------------------------------------------------------

struct FieldHandle
{
  AmbientField field;
  int divisor = 0;          ///< 0 when unknown (from_values)
  py::dict parameters;      ///< the arguments it was computed with
  std::uint64_t opacityHash = 0;
  glm::dmat3 direction{ 1.0 }; ///< the volume's: the light rig is fixed to the world through it
  bool directionKnown = true;  ///< false for from_values without one (not checked)
};

py::object auditDict(const FieldHandle& h)
{
  if (!h.parameters.contains("audit") || !h.parameters["audit"].cast<bool>())
  {
    return py::none();
  }
  const EnergyAudit& a = h.field.audit;
  py::dict d;
  d["emitted"] = a.emitted;
  d["absorbed"] = a.absorbed;
  d["exited"] = a.exited;
  d["clipped"] = a.clipped;
  d["terminated"] = a.terminated;
  d["capped"] = a.capped;
  d["reflected_rays"] = a.reflectedRays;
  d["budget_dropped_rays"] = a.budgetDroppedRays;
  d["relative_closure_error"] = a.relativeClosureError();
  return std::move(d);
}

py::array fieldValues(py::object self)
{
  auto& h = self.cast<FieldHandle&>();
  const FieldGrid& g = h.field.grid();
  const std::vector<py::ssize_t> shape = { g.dims[2], g.dims[1], g.dims[0] };
  py::array_t<float> a;
  if (h.field.precision() == FieldPrecision::Float32)
  {
    a = py::array_t<float>(shape, h.field.float32Data().data(), self); // a view, no copy
  }
  else
  {
    auto* v = new std::vector<float>(h.field.toFloat32());
    py::capsule owner(v, [](void* p) { delete static_cast<std::vector<float>*>(p); });
    a = py::array_t<float>(shape, v->data(), owner);
  }
  a.attr("setflags")(py::arg("write") = false);
  return std::move(a);
}

FieldHandle fieldFromValues(py::object values, py::object spacing, py::object origin,
  const std::string& precision, int lights, std::uint64_t opacityHash, py::object direction)
{
  const std::string fn = "Field.from_values";
  if (!py::isinstance<py::array>(values))
  {
    throw py::type_error(fn + ": values must be a 3-D numpy array indexed [z, y, x]");
  }
  auto arr = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(values);
  if (!arr || arr.ndim() != 3 || arr.size() == 0)
  {
    valueError(fn + ": values must be a non-empty 3-D array indexed [z, y, x], got shape " +
      reprOf(py::getattr(values, "shape")));
  }
  FieldGrid g;
  g.dims = { static_cast<int>(arr.shape(2)), static_cast<int>(arr.shape(1)),
    static_cast<int>(arr.shape(0)) };
  g.spacing = spacingArg(fn, spacing);
  g.origin = originArg(fn, origin);
  std::vector<float> v(arr.data(), arr.data() + arr.size());
  FieldHandle h;
  h.field = AmbientField::fromValues(g, std::move(v), choiceArg(fn, "precision", precision, Precisions));
  h.field.lights = lights;
  h.opacityHash = opacityHash;
  h.direction = directionArg(fn, direction);
  h.directionKnown = !direction.is_none();
  h.parameters["precision"] = precision;
  return h;
}

// ---- progress and cancellation ------------------------------------------------------------

/// Holds a Python exception raised inside the progress callback (or a pending signal
/// such as Ctrl-C), to re-raise once the core has unwound. Used with the GIL held.
struct PendingError
{
  PyObject* type = nullptr;
  PyObject* value = nullptr;
  PyObject* traceback = nullptr;
  bool set() const { return this->type != nullptr; }
  void fetch() { PyErr_Fetch(&this->type, &this->value, &this->traceback); }
  [[noreturn]] void restoreAndThrow()
  {
    PyErr_Restore(this->type, this->value, this->traceback);
    this->type = this->value = this->traceback = nullptr;
    throw py::error_already_set();
  }
  ~PendingError()
  {
    Py_XDECREF(this->type);
    Py_XDECREF(this->value);
    Py_XDECREF(this->traceback);
  }
};

/// The core's progress callback for a Python `progress` (None or callable(fraction)
/// returning None/True to go on, False to cancel). The core calls it from the thread that
/// released the GIL; it takes the GIL back. Pending signals (Ctrl-C) cancel too; an
/// exception the callable raises cancels and is kept in `pending`.
ProgressCallback pythonProgress(PendingError& pending, const py::object& progress)
{
  return [&pending, &progress](double fraction) -> bool {
    py::gil_scoped_acquire gil;
    if (pending.set())
    {
      return false;
    }
    if (PyErr_CheckSignals() != 0)
    {
      pending.fetch();
      return false;
    }
    if (progress.is_none())
    {
      return true;
    }
    PyObject* r = PyObject_CallFunction(progress.ptr(), "d", fraction);
    if (!r)
    {
      pending.fetch();
      return false;
    }
    int keep = 1;
    if (r != Py_None)
    {
      keep = PyObject_IsTrue(r);
    }
    Py_DECREF(r);
    if (keep < 0)
    {
      pending.fetch();
      return false;
    }
    return keep != 0;
  };
}

void checkProgressArg(const std::string& fn, const py::object& progress)
{
  if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
  {
    throw py::type_error(fn + ": progress must be None or a callable(fraction), got " + reprOf(progress));
  }
}

// ---- compute_field ------------------------------------------------------------------------

FieldHandle computeField(py::object volume, py::object spacing, py::object origin, py::object direction,
  py::object opacity, py::object color, double unitDistance, py::object scalarRange, int lights,
  const std::string& lightSet, double radiusScale, double fieldScale, const std::string& precision,
  const std::string& sampling, double f0, double epsilon, double spawnEpsilon, int generations, int threads,
  bool audit, py::object progress, double memoryLimitGiB, py::object gradientOpacity, bool crop)
{
  const std::string fn = "compute_field";
  VolumeArg vol = volumeArg(fn, volume, spacing, origin, direction);
  const TransferFunction tf = tfArg(fn, opacity, color, unitDistance, gradientOpacity);
  const auto range = rangeArg(fn, scalarRange, vol.view);

  checkParameterArg(fn, "lights", "NumberOfLights", lights);
  checkParameterArg(fn, "radius_scale", "DiscRadiusScale", radiusScale);
  checkParameterArg(fn, "f0", "F0", f0);
  checkParameterArg(fn, "epsilon", "Epsilon", epsilon);
  checkParameterArg(fn, "spawn_epsilon", "SpawnEpsilon", spawnEpsilon);
  checkParameterArg(fn, "generations", "ReflectionGenerations", generations);
  if (threads < 0)
  {
    valueError(fn + ": threads=" + std::to_string(threads) + " must be >= 0 (0: all cores)");
  }
  checkParameterArg(fn, "memory_limit_gib", "MemoryLimitGiB", memoryLimitGiB);
  checkProgressArg(fn, progress);

  AmbientFieldParams params;
  params.numberOfLights = lights;
  params.lightSet = choiceArg(fn, "light_set", lightSet, LightSets);
  params.discRadiusScale = radiusScale;
  params.f0 = f0;
  params.epsilon = epsilon;
  params.spawnEpsilon = spawnEpsilon;
  params.reflectionGenerations = generations;
  params.resolutionDivisor = divisorArg(fn, fieldScale);
  params.precision = choiceArg(fn, "precision", precision, Precisions);
  params.sampling = choiceArg(fn, "sampling", sampling, Samplings);
  params.threads = threads;
  params.energyAudit = audit;
  params.crop = crop;
  params.memoryLimitBytes = memoryLimitBytes(memoryLimitGiB); // 0: automatic
  prefixed(fn, [&] { params.validate(); });

  // The core calls progress from this thread; the GIL is released around the
  // computation and taken back here. Pending signals (Ctrl-C) cancel too.
  PendingError pending;
  params.progress = pythonProgress(pending, progress);

  FieldHandle h;
  try
  {
    py::gil_scoped_release release;
    const TransferTable table(tf, range[0], range[1]);
    h.opacityHash = table.opacityHash();
    h.field = computeAmbientField(vol.view, table, params);
  }
  catch (const Cancelled&)
  {
    if (pending.set())
    {
      pending.restoreAndThrow(); // the callback's own exception, or KeyboardInterrupt
    }
    throw;
  }
  catch (const std::invalid_argument& e)
  {
    valueError(fn + ": " + e.what()); // e.g. the memory limit, naming the need and the limit
  }
  if (pending.set())
  {
    pending.restoreAndThrow();
  }
  h.divisor = params.resolutionDivisor;
  h.direction = vol.view.direction;
  py::dict& p = h.parameters;
  p["lights"] = lights;
  p["light_set"] = lightSet;
  p["radius_scale"] = radiusScale;
  p["field_scale"] = 1.0 / params.resolutionDivisor;
  p["precision"] = precision;
  p["sampling"] = sampling;
  p["f0"] = f0;
  p["epsilon"] = epsilon;
  p["spawn_epsilon"] = spawnEpsilon;
  p["generations"] = generations;
  p["unit_distance"] = unitDistance;
  p["scalar_range"] = py::make_tuple(range[0], range[1]);
  p["threads"] = threads;
  p["audit"] = audit;
  p["direction"] = directionTuple(h.direction);
  p["crop"] = crop;
  return h;
}

// ---- check_field_memory ---------------------------------------------------------------

/// The memory check of compute_field for a volume that need not exist: its shape, spacing
/// and dtype only (the core reads no scalar before the check).
py::dict checkFieldMemory(py::object shape, py::object spacing, py::object direction, py::object dtype,
  int lights, double fieldScale, double f0, double memoryLimitGiB)
{
  const std::string fn = "check_field_memory";
  const auto zyx = numbers(shape, 3, fn + ": shape must be 3 integers (z, y, x)");
  VolumeView view;
  for (int a = 0; a < 3; ++a)
  {
    const double n = zyx[2 - a];
    if (!(n >= 1.0 && n <= INT_MAX && n == std::floor(n)))
    {
      valueError(fn + ": shape " + reprOf(shape) + " must be 3 integers in [1, " +
        std::to_string(INT_MAX) + "]");
    }
    view.dims[a] = static_cast<int>(n);
  }
  const std::string typeName = strOf(py::module_::import("numpy").attr("dtype")(dtype));
  std::string allowed;
  bool known = false;
  for (ScalarType t : { ScalarType::UInt8, ScalarType::Int16, ScalarType::UInt16, ScalarType::Int32,
         ScalarType::Float32, ScalarType::Float64 })
  {
    known = known || typeName == scalarTypeName(t);
    view.type = typeName == scalarTypeName(t) ? t : view.type;
    allowed += (allowed.empty() ? "" : ", ") + std::string(scalarTypeName(t));
  }
  if (!known)
  {
    valueError(fn + ": dtype " + typeName + " is not supported; allowed: " + allowed);
  }
  view.spacing = vec3Arg(fn, "spacing", spacing);
  view.direction = directionArg(fn, direction); // the grid's in-plane axes follow the world
  static const char never_read = 0;
  view.data = &never_read; // validate() asks for data; nothing reads it
  checkParameterArg(fn, "lights", "NumberOfLights", lights);
  checkParameterArg(fn, "f0", "F0", f0);
  checkParameterArg(fn, "memory_limit_gib", "MemoryLimitGiB", memoryLimitGiB);
  AmbientFieldParams params;
  params.numberOfLights = lights;
  params.f0 = f0;
  params.resolutionDivisor = divisorArg(fn, fieldScale);
  params.memoryLimitBytes = memoryLimitBytes(memoryLimitGiB);
  double need = 0.0;
  prefixed(fn, [&] {
    view.validate();
    need = checkPrecomputeMemory(view, params);
  });
  py::dict d;
  d["need_bytes"] = need;
  d["limit_bytes"] = params.memoryLimitBytes;
  return d;
}

// ---- render -----------------------------------------------------------------------------

Camera cameraArg(const std::string& fn, py::handle obj, Camera cam)
{
  if (obj.is_none())
  {
    return cam;
  }
  if (!py::isinstance<py::dict>(obj))
  {
    valueError(fn + ": camera must be None or a dict, got " + reprOf(obj));
  }
  const char* const keys =
    "position, focal_point, view_up, view_angle, parallel, parallel_scale, clipping_range, world_to_ndc";
  for (auto item : py::reinterpret_borrow<py::dict>(obj))
  {
    const std::string key = strOf(item.first);
    py::handle v = item.second;
    if (key == "position")
      cam.position = vec3Arg(fn, "camera['position']", v);
    else if (key == "focal_point")
      cam.focalPoint = vec3Arg(fn, "camera['focal_point']", v);
    else if (key == "view_up")
      cam.viewUp = vec3Arg(fn, "camera['view_up']", v);
    else if (key == "view_angle")
      cam.viewAngle = toDouble(v, fn + ": camera['view_angle'] must be a number");
    else if (key == "parallel")
      cam.parallel = PyObject_IsTrue(v.ptr()) == 1;
    else if (key == "parallel_scale")
      cam.parallelScale = toDouble(v, fn + ": camera['parallel_scale'] must be a number");
    else if (key == "world_to_ndc")
    {
      // A 4x4 world -> NDC matrix, row-major (vtkCamera's composite projection transform).
      const auto m = numbers(v, 16, fn + ": camera['world_to_ndc'] must be 16 numbers (4x4, row-major)");
      cam.useWorldToNdc = true;
      cam.worldToNdc = matrixFromRowMajor(m.data());
    }
    else if (key == "clipping_range")
    {
      const auto r = numbers(v, 2, fn + ": camera['clipping_range'] must be (near, far)");
      cam.nearPlane = r[0];
      cam.farPlane = r[1];
    }
    else
      valueError(fn + ": unknown camera key '" + key + "'; allowed: " + keys);
  }
  return cam;
}

/// The framing angles render() and camera_framing() (the gpu backend's camera) accept.
void checkFraming(const std::string& fn, double azimuth, double elevation, double viewAngle)
{
  if (!(std::isfinite(viewAngle) && viewAngle > 0.0 && viewAngle < 180.0))
  {
    valueError(fn + ": view_angle=" + num(viewAngle) + " must be in (0, 180) degrees");
  }
  if (!(std::isfinite(azimuth) && std::isfinite(elevation)))
  {
    valueError(fn + ": azimuth and elevation must be finite, got " + num(azimuth) + ", " +
      num(elevation));
  }
}

/// The core's framing (ResetCamera, Azimuth, Elevation with the view up turned along).
Camera framingCamera(const Box& box, double azimuth, double elevation, double viewAngle)
{
  return Camera::framing(box, azimuth, elevation, viewAngle);
}

/// camera_framing(): the camera render() frames a box with, as a dict.
py::dict cameraFraming(py::object bounds, double azimuth, double elevation, double viewAngle)
{
  const std::string what = "camera_framing: bounds must be 6 finite numbers (xmin, xmax, ymin, "
                           "ymax, zmin, zmax) with min <= max";
  const auto v = numbers(bounds, 6, what);
  Box b;
  for (int a = 0; a < 3; ++a)
  {
    b.min[a] = v[2 * a];
    b.max[a] = v[2 * a + 1];
    if (!(std::isfinite(b.min[a]) && std::isfinite(b.max[a]) && b.min[a] <= b.max[a]))
    {
      valueError(what + ", got " + reprOf(bounds));
    }
  }
  checkFraming("camera_framing", azimuth, elevation, viewAngle);
  const Camera c = framingCamera(b, azimuth, elevation, viewAngle);
  py::dict d;
  d["position"] = tuple3(c.position);
  d["focal_point"] = tuple3(c.focalPoint);
  d["view_up"] = tuple3(c.viewUp);
  d["view_angle"] = c.viewAngle;
  return d;
}

#ifdef SHADOWLESS_WITH_GLHOST
/// One host per backend for the process (a context and its compiled shader), made on
/// first use. Deliberately never destroyed: GL drivers tear themselves down at exit.
gl::Host& glHost(gl::Backend b)
{
  static std::map<gl::Backend, gl::Host*> hosts;
  auto it = hosts.find(b);
  if (it == hosts.end())
  {
    it = hosts.emplace(b, gl::Host::create(b).release()).first;
  }
  return *it->second;
}

/// The fusion shader through the GL host: the image in `image`, timings in `stats`
/// (seconds: the median of the timed draws) and the returned dict.
py::dict glRender(const std::string& backend, const VolumeView& view, const TransferTable& table,
  const AmbientField* field, const Camera& cam, const RenderParams& rp, int timedFrames, Image& image,
  RenderStats& stats)
{
  gl::FrameResult r;
  gl::ContextInfo info;
  try
  {
    py::gil_scoped_release release;
    gl::Host& host = glHost(gl::backendFromName(backend));
    info = host.info();
    r = host.renderFusion(view, field, table, cam, rp, timedFrames);
  }
  catch (const gl::UnavailableError& e)
  {
    raise(PyExc_RuntimeError, std::string("render: ") + e.what());
  }
  image = std::move(r.image);
  stats.seconds = r.timings.medianDrawSeconds();
  stats.sampleDistance = r.sampleDistance;
  py::dict d;
  d["gl_backend"] = gl::backendName(info.backend);
  d["egl_platform"] = info.eglPlatform;
  d["gl_vendor"] = info.vendor;
  d["gl_renderer"] = info.renderer;
  d["gl_version"] = info.version;
  d["upload_seconds"] = r.timings.uploadSeconds;
  d["compile_seconds"] = r.timings.compileSeconds;
  d["first_draw_seconds"] = r.timings.firstDrawSeconds;
  d["draw_seconds"] = r.timings.drawSeconds;
  d["readback_seconds"] = r.timings.readbackSeconds;
  d["timed_frames"] = timedFrames;
  return d;
}
#endif

/// The render parameters render() and render_reference() share, checked (ValueError
/// naming the argument, the value and the limit).
RenderParams renderParamsArg(const std::string& fn, int width, int height, double azimuth, double elevation,
  double viewAngle, double dim1, double dim2, double exposure, const std::string& mode, double sampleDistance,
  double earlyTermination, bool linear, py::object background, int threads)
{
  RenderParams rp;
  if (width < 1 || height < 1 || width > limits::ImageSizeMax || height > limits::ImageSizeMax)
  {
    valueError(fn + ": width and height must be in [1, " + std::to_string(limits::ImageSizeMax) + "], got " + std::to_string(width) +
      " x " + std::to_string(height));
  }
  rp.width = width;
  rp.height = height;
  checkParameterArg(fn, "dim1", "Dim1", dim1);
  checkParameterArg(fn, "dim2", "Dim2", dim2);
  checkParameterArg(fn, "exposure", "Exposure", exposure);
  checkParameterArg(fn, "sample_distance", "SampleDistance", sampleDistance);
  checkParameterArg(fn, "early_termination", "EarlyTerminationThreshold", earlyTermination);
  checkFraming(fn, azimuth, elevation, viewAngle);
  if (threads < 0)
  {
    valueError(fn + ": threads=" + std::to_string(threads) + " must be >= 0 (0: all cores)");
  }
  rp.dim1 = dim1;
  rp.dim2 = dim2;
  rp.exposure = exposure;
  rp.sampleDistance = sampleDistance;
  rp.earlyTermination = earlyTermination;
  rp.mode = choiceArg(fn, "mode", mode, Modes);
  rp.linearScalars = linear;
  rp.background = vec3Arg(fn, "background", background);
  rp.threads = threads;
  prefixed(fn, [&] { rp.validate(); });
  return rp;
}

/// The core's image (rows bottom to top) as a numpy (height, width, 4) float32 array,
/// rows top to bottom.
py::array_t<float> imageArray(const std::string& fn, const Image& image, int width, int height)
{
  if (image.width != width || image.height != height ||
    image.rgba.size() != 4 * static_cast<std::size_t>(width) * height)
  {
    raise(PyExc_RuntimeError, fn + ": the core returned a " + std::to_string(image.width) + " x " +
      std::to_string(image.height) + " image for a " + std::to_string(width) + " x " +
      std::to_string(height) + " request");
  }
  py::array_t<float> out({ static_cast<py::ssize_t>(height), static_cast<py::ssize_t>(width),
    static_cast<py::ssize_t>(4) });
  float* dst = out.mutable_data();
  const std::size_t row = 4 * static_cast<std::size_t>(width);
  for (int y = 0; y < height; ++y)
  {
    std::memcpy(dst + static_cast<std::size_t>(height - 1 - y) * row,
      image.rgba.data() + static_cast<std::size_t>(y) * row, row * sizeof(float));
  }
  return out;
}

// ---- key lights (KeyLights.h) ------------------------------------------------------------

/// A key light from a dict: direction (x, y, z) in dataset coordinates towards the light,
/// or headlight=True; intensity (>= 0, default 1) times color (default (1, 1, 1)).
KeyLight keyLightArg(const std::string& fn, std::size_t i, py::handle item)
{
  const std::string what = fn + ": key_lights[" + std::to_string(i) + "]";
  if (!py::isinstance<py::dict>(item))
  {
    throw py::type_error(what + " must be a dict (direction, intensity, color, headlight), got " + reprOf(item));
  }
  const py::dict d = py::reinterpret_borrow<py::dict>(item);
  for (auto kv : d)
  {
    const std::string key = py::str(kv.first);
    if (key != "direction" && key != "intensity" && key != "color" && key != "headlight")
    {
      valueError(what + " has an unknown key '" + key + "' (known: direction, intensity, color, headlight)");
    }
  }
  KeyLight l;
  l.headlight = d.contains("headlight") && d["headlight"].cast<bool>();
  if (!l.headlight)
  {
    if (!d.contains("direction"))
    {
      valueError(what + " needs a direction (or headlight=True)");
    }
    const auto v = numbers(d["direction"], 3, what + ": direction must be (x, y, z)");
    l.direction = glm::dvec3(v[0], v[1], v[2]);
    if (!(std::isfinite(glm::length(l.direction)) && glm::length(l.direction) > 0.0))
    {
      valueError(what + ": direction must be finite and non-zero, got " + reprOf(d["direction"]));
    }
    l.direction = glm::normalize(l.direction);
  }
  const double intensity = d.contains("intensity") ? d["intensity"].cast<double>() : 1.0;
  const glm::dvec3 color = d.contains("color") ? vec3Arg(what, "color", d["color"]) : glm::dvec3(1.0);
  if (!(intensity >= 0.0 && intensity <= limits::DimMax))
  {
    valueError(what + ": intensity is " + num(intensity) + "; it must be in [0, " + num(limits::DimMax) + "]");
  }
  l.color = color * intensity;
  return l;
}

/// vtkVolumeProperty's coefficients from a dict (ambient, diffuse, specular,
/// specular_power), each defaulting to the property's default.
Material materialArg(const std::string& fn, py::object material)
{
  Material m;
  if (material.is_none())
  {
    return m;
  }
  if (!py::isinstance<py::dict>(material))
  {
    throw py::type_error(fn + ": material must be None or a dict, got " + reprOf(material));
  }
  for (auto kv : py::reinterpret_borrow<py::dict>(material))
  {
    const std::string key = py::str(kv.first);
    const double v = kv.second.cast<double>();
    if (key == "ambient") m.ambient = v;
    else if (key == "diffuse") m.diffuse = v;
    else if (key == "specular") m.specular = v;
    else if (key == "specular_power") m.specularPower = v;
    else valueError(fn + ": material has an unknown key '" + key + "' (known: ambient, diffuse, specular, specular_power)");
  }
  prefixed(fn, [&] { m.validate(); });
  return m;
}

/// The shadow volumes of the non-headlight key lights (one sweep each through the medium
/// classified on the field grid of `divisor`), pointed to by the lights.
double computeShadows(const VolumeView& v, const TransferTable& table, int divisor, int threads,
  std::vector<KeyLight>& lights, std::vector<ShadowVolume>& shadows)
{
  const auto start = std::chrono::steady_clock::now();
  shadows.reserve(lights.size()); // the lights point into it
  bool any = false;
  for (const KeyLight& l : lights)
  {
    any = any || !l.headlight;
  }
  if (!any)
  {
    return 0.0;
  }
  const ClassifiedMedium medium = classifyShadowMedium(v, table, divisor, threads);
  for (KeyLight& l : lights)
  {
    if (!l.headlight)
    {
      shadows.push_back(computeShadowVolume(medium, l.direction, threads));
      l.shadow = &shadows.back();
    }
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

py::tuple render(py::object volume, py::object spacing, py::object origin, py::object direction, py::object opacity,
  py::object color, double unitDistance, py::object scalarRange, py::object field, int width,
  int height, double azimuth, double elevation, double viewAngle, double dim1, double dim2,
  double exposure, const std::string& mode, const std::string& interpolation, double sampleDistance,
  double earlyTermination, bool linear, py::object background, int threads, py::object camera,
  const std::string& backend, int timedFrames, py::object keyLights, bool shade, py::object material,
  const std::string& transmitted, double shadowScale, py::object gradientOpacity)
{
  const std::string fn = "render";
  const bool onGL = backend != "cpu";
  if (onGL && backend != "egl" && backend != "osmesa" && backend != "auto")
  {
    valueError(fn + ": backend='" + backend + "' is not one of cpu, egl, osmesa, auto");
  }
  if (timedFrames < 0 || timedFrames > 1000)
  {
    valueError(fn + ": timed_frames=" + std::to_string(timedFrames) + " must be in [0, 1000]");
  }
#ifndef SHADOWLESS_WITH_GLHOST
  if (onGL)
  {
    raise(PyExc_RuntimeError, fn + ": backend='" + backend + "' needs the GL host, which this build left out "
      "(configure with -DSHADOWLESS_BUILD_GLHOST=ON)");
  }
#endif
  VolumeArg vol = volumeArg(fn, volume, spacing, origin, direction);
  const TransferFunction tf = tfArg(fn, opacity, color, unitDistance, gradientOpacity);
  const auto range = rangeArg(fn, scalarRange, vol.view);

  RenderParams rp = renderParamsArg(fn, width, height, azimuth, elevation, viewAngle, dim1, dim2, exposure, mode,
    sampleDistance, earlyTermination, linear, background, threads);
  rp.interpolation = choiceArg(fn, "interpolation", interpolation, Interpolations);
  rp.shade = shade;
  rp.material = materialArg(fn, material);
  rp.transmitted = choiceArg(fn, "transmitted", transmitted, TransmittedReadings);
  if (!keyLights.is_none())
  {
    std::size_t i = 0;
    for (py::handle item : keyLights)
    {
      rp.keyLights.push_back(keyLightArg(fn, i++, item));
    }
  }
  const int shadowDivisor = divisorArg(fn, shadowScale);
  prefixed(fn, [&] { validateKeyLights(std::vector<KeyLight>(rp.keyLights.size(), KeyLight{ {}, {}, true })); });

  const AmbientField* f = nullptr;
  std::uint64_t fieldOpacityHash = 0;
  glm::dmat3 fieldDirection{ 1.0 };
  if (!field.is_none())
  {
    try
    {
      const FieldHandle& fh = field.cast<FieldHandle&>();
      f = &fh.field;
      fieldOpacityHash = fh.opacityHash;
      fieldDirection = fh.directionKnown ? fh.direction : vol.view.direction;
    }
    catch (const py::cast_error&)
    {
      throw py::type_error(fn + ": field must be None or a shadowless.core.Field, got " + reprOf(field));
    }
    // A field belongs to one volume geometry: its grid is a box of the cells of a grid
    // that covers the volume's cell box (all of them, or the crop, docs/core.md), and its
    // lights were fixed to the world by the volume's direction matrix.
    if (fieldDirection != vol.view.direction)
    {
      valueError(fn + ": field was computed for another direction matrix, " + reprOf(directionTuple(fieldDirection)) +
        "; the volume's is " + reprOf(directionTuple(vol.view.direction)) + " (its lights are fixed to the world)");
    }
    const Box fb = f->grid().box();
    const Box vb = vol.view.cellBox();
    const double tol = 1e-4 * glm::length(vb.size());
    bool fits = true;
    for (int a = 0; a < 3; ++a)
    {
      const double h = f->grid().spacing[a];
      const double first = (fb.min[a] - vb.min[a]) / h, cells = (vb.max[a] - vb.min[a]) / h;
      fits = fits && fb.min[a] >= vb.min[a] - tol && fb.max[a] <= vb.max[a] + tol &&
        std::abs(first - std::round(first)) <= 1e-3 && std::abs(cells - std::round(cells)) <= 1e-3;
    }
    if (!fits)
    {
      std::ostringstream s;
      s << fn << ": field was computed for another volume geometry: its box is [" << fb.min.x
        << ", " << fb.min.y << ", " << fb.min.z << "] - [" << fb.max.x << ", " << fb.max.y << ", "
        << fb.max.z << "], the volume's cell box is [" << vb.min.x << ", " << vb.min.y << ", "
        << vb.min.z << "] - [" << vb.max.x << ", " << vb.max.y << ", " << vb.max.z << "]";
      valueError(s.str());
    }
  }
  else if (shadingReadsField(rp.mode, rp.dim1))
  {
    valueError(fn + ": mode='" + mode +
      "' with dim1 > 0 needs the ambient field: pass field=compute_field(...) (modes "
      "'transmitted' and 'dvr', and dim1=0, need none)");
  }

  const Camera cam = cameraArg(fn, camera,
    framingCamera(vol.view.pointBox(), azimuth, elevation, viewAngle));

  Image image;
  RenderStats stats;
  std::uint64_t opacityHash = 0;
  py::dict glStats;
  std::vector<ShadowVolume> shadows;
  double shadowSeconds = 0.0;
  prefixed(fn, [&] {
    const TransferTable table(tf, range[0], range[1]);
    opacityHash = table.opacityHash();
    {
      py::gil_scoped_release release;
      shadowSeconds = computeShadows(vol.view, table, shadowDivisor, threads, rp.keyLights, shadows);
    }
    if (!onGL)
    {
      py::gil_scoped_release release;
      image = renderFusion(vol.view, table, f, cam, rp, &stats);
    }
#ifdef SHADOWLESS_WITH_GLHOST
    else
    {
      glStats = glRender(backend, vol.view, table, f, cam, rp, timedFrames, image, stats);
    }
#endif
  });
  if (fieldOpacityHash != 0 && opacityHash != fieldOpacityHash && shadingReadsField(rp.mode, rp.dim1))
  {
    // What the field depends on (opacity, unit distance, range) differs: a stale field.
    if (PyErr_WarnEx(PyExc_RuntimeWarning,
          "render: the field was computed for another opacity transfer function, unit "
          "distance or scalar range; compute it again for this one",
          1) != 0)
    {
      throw py::error_already_set();
    }
  }
  // The core's rows run bottom to top (OpenGL); numpy images run top to bottom.
  py::array_t<float> out = imageArray(fn, image, width, height);
  py::dict s;
  s["seconds"] = stats.seconds;
  s["samples"] = onGL ? py::object(py::none()) : py::object(py::int_(stats.samples));
  s["sample_distance"] = stats.sampleDistance;
  s["backend"] = backend;
  s["key_lights"] = rp.keyLights.size();
  s["shadow_seconds"] = shadowSeconds;
  for (auto item : glStats)
  {
    s[item.first] = item.second;
  }
  return py::make_tuple(out, s);
}

// ---- render_reference -------------------------------------------------------------------

py::tuple renderReferenceArg(py::object volume, py::object spacing, py::object origin, py::object direction,
  py::object opacity,
  py::object color, double unitDistance, py::object scalarRange, int width, int height, double azimuth,
  double elevation, double viewAngle, double dim1, double dim2, double exposure, const std::string& mode,
  double sampleDistance, double earlyTermination, bool linear, py::object background, int threads,
  py::object camera, int directions, double shadowStep, double shadowCutoff, py::object progress,
  py::object gradientOpacity)
{
  const std::string fn = "render_reference";
  VolumeArg vol = volumeArg(fn, volume, spacing, origin, direction);
  const TransferFunction tf = tfArg(fn, opacity, color, unitDistance, gradientOpacity);
  const auto range = rangeArg(fn, scalarRange, vol.view);
  const RenderParams rp = renderParamsArg(fn, width, height, azimuth, elevation, viewAngle, dim1, dim2, exposure, mode,
    sampleDistance, earlyTermination, linear, background, threads);
  ReferenceParams ref;
  ref.directions = directions;
  ref.shadowStep = shadowStep;
  ref.shadowCutoff = shadowCutoff;
  prefixed(fn, [&] {
    checkRange("directions", directions, limits::ReferenceDirectionsMin, limits::ReferenceDirectionsMax);
    checkRange("shadow_cutoff", shadowCutoff, limits::ReferenceShadowCutoffMin, limits::ReferenceShadowCutoffMax);
    resolveShadowStep(vol.view, shadowStep, "shadow_step");
    ref.validate();
  });
  checkProgressArg(fn, progress);
  const Camera cam = cameraArg(fn, camera, framingCamera(vol.view.pointBox(), azimuth, elevation, viewAngle));

  PendingError pending;
  ref.progress = pythonProgress(pending, progress);
  Image image;
  ReferenceStats st;
  try
  {
    prefixed(fn, [&] {
      py::gil_scoped_release release;
      const TransferTable table(tf, range[0], range[1]);
      image = renderReference(vol.view, table, cam, rp, ref, &st);
    });
  }
  catch (const Cancelled&)
  {
    if (pending.set())
    {
      pending.restoreAndThrow(); // the callback's own exception, or KeyboardInterrupt
    }
    throw;
  }
  if (pending.set())
  {
    pending.restoreAndThrow();
  }
  py::dict s;
  s["seconds"] = st.render.seconds;
  s["samples"] = st.render.samples;
  s["sample_distance"] = st.render.sampleDistance;
  s["backend"] = "reference";
  s["directions"] = st.directions;
  s["shadow_step"] = st.shadowStep;
  s["shadow_cutoff"] = st.shadowCutoff;
  s["gathers"] = st.gathers;
  s["shadow_rays"] = st.shadowRays;
  s["shadow_samples"] = st.shadowSamples;
  return py::make_tuple(imageArray(fn, image, width, height), s);
}

/// V_ref(p) of the reference's gather at caller-given points (n, 3), dataset coordinates:
/// the exact mean transmittance the field approximates (the trade study's field error).
py::array_t<double> referenceTransmittanceArg(py::object volume, py::object points, py::object spacing,
  py::object origin, py::object opacity, py::object color, double unitDistance, py::object scalarRange,
  int directions, double shadowStep, double shadowCutoff, py::object direction, py::object gradientOpacity)
{
  const std::string fn = "reference_transmittance";
  VolumeArg vol = volumeArg(fn, volume, spacing, origin, direction);
  const TransferFunction tf = tfArg(fn, opacity, color, unitDistance, gradientOpacity);
  const auto range = rangeArg(fn, scalarRange, vol.view);
  auto pts = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
  if (!pts || pts.ndim() != 2 || pts.shape(1) != 3)
  {
    throw py::value_error(fn + ": points must be an array of shape (n, 3)");
  }
  ReferenceParams ref;
  ref.directions = directions;
  ref.shadowStep = shadowStep;
  ref.shadowCutoff = shadowCutoff;
  const py::ssize_t n = pts.shape(0);
  py::array_t<double> out(n);
  const double* in = pts.data();
  double* o = out.mutable_data();
  prefixed(fn, [&] {
    py::gil_scoped_release release;
    const TransferTable table(tf, range[0], range[1]);
    const ReferenceAmbient gather(vol.view, table, ref);
    for (py::ssize_t i = 0; i < n; ++i)
    {
      o[i] = gather.meanTransmittance(glm::dvec3(in[3 * i], in[3 * i + 1], in[3 * i + 2]));
    }
  });
  return out;
}

// ---- the error budget (ErrorBudget.h) --------------------------------------------------

py::dict settingDict(const FieldSetting& s)
{
  py::dict d;
  d["lights"] = s.lights;
  d["field_scale"] = 1.0 / s.divisor;
  d["precision"] = precisionName(s.precision);
  return d;
}

double opticalDepthArg(py::object volume, double cellSize, double fieldScale, py::object spacing, py::object origin,
  py::object opacity, double unitDistance, py::object scalarRange)
{
  const std::string fn = "optical_depth_per_cell";
  VolumeArg vol = volumeArg(fn, volume, spacing, origin);
  const TransferFunction tf = tfArg(fn, opacity, py::none(), unitDistance);
  const auto range = rangeArg(fn, scalarRange, vol.view);
  const double cell = cellSize > 0.0 ? cellSize
                                     : std::min(vol.view.spacing.x, vol.view.spacing.y) * divisorArg(fn, fieldScale);
  double tau = 0.0;
  prefixed(fn, [&] {
    py::gil_scoped_release release;
    tau = opticalDepthPerCell(vol.view, TransferTable(tf, range[0], range[1]), cell);
  });
  return tau;
}

py::dict chooseFieldSettingArg(py::object volume, double maxError, const std::string& sampling, py::object spacing,
  py::object origin, py::object opacity, double unitDistance, py::object scalarRange)
{
  const std::string fn = "choose_field_setting";
  VolumeArg vol = volumeArg(fn, volume, spacing, origin);
  const TransferFunction tf = tfArg(fn, opacity, py::none(), unitDistance);
  const auto range = rangeArg(fn, scalarRange, vol.view);
  const FieldSampling rule = choiceArg(fn, "sampling", sampling, Samplings);
  ErrorBudgetChoice c;
  prefixed(fn, [&] {
    py::gil_scoped_release release;
    c = chooseFieldSetting(maxError, vol.view, TransferTable(tf, range[0], range[1]), rule);
  });
  py::dict d = settingDict(c.setting);
  d["predicted_field_error"] = c.predictedError;
  d["optical_depth_per_cell"] = c.opticalDepth;
  d["cost"] = c.cost;
  d["bytes"] = c.bytes;
  d["met"] = c.met;
  d["max_field_error"] = maxError;
  d["sampling"] = sampling;
  return d;
}

// ---- EXR output ---------------------------------------------------------------------------

void writeExr(py::object path, py::object rgba)
{
  const std::string fn = "write_exr";
  const std::string p = strOf(py::module_::import("os").attr("fspath")(path));
  if (!py::isinstance<py::array>(rgba))
  {
    throw py::type_error(fn + ": rgba must be a numpy array of shape (height, width, 4)");
  }
  auto in = py::reinterpret_borrow<py::array>(rgba);
  if (in.ndim() != 3 || in.shape(2) != 4 || in.shape(0) < 1 || in.shape(1) < 1)
  {
    valueError(fn + ": rgba must have shape (height, width, 4) with height, width >= 1, got " +
      reprOf(py::getattr(in, "shape")));
  }
  if (in.dtype().kind() != 'f')
  {
    valueError(fn + ": rgba must be a floating-point array (float32), got dtype " +
      strOf(in.dtype()));
  }
  if (in.shape(0) > INT_MAX || in.shape(1) > INT_MAX)
  {
    valueError(fn + ": rgba is too large");
  }
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(in);
  const int h = static_cast<int>(a.shape(0));
  const int w = static_cast<int>(a.shape(1));
  std::string error;
  {
    py::gil_scoped_release release;
    try
    {
      Imf::Header header(w, h);
      const char* names[4] = { "R", "G", "B", "A" };
      for (const char* n : names)
      {
        header.channels().insert(n, Imf::Channel(Imf::FLOAT));
      }
      // Row 0 of the array is the top scanline (EXR's y = 0, increasing y).
      char* base = const_cast<char*>(reinterpret_cast<const char*>(a.data()));
      const std::size_t xStride = 4 * sizeof(float);
      const std::size_t yStride = xStride * static_cast<std::size_t>(w);
      Imf::FrameBuffer fb;
      for (int c = 0; c < 4; ++c)
      {
        fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xStride, yStride));
      }
      Imf::OutputFile file(p.c_str(), header);
      file.setFrameBuffer(fb);
      file.writePixels(h);
    }
    catch (const std::exception& e)
    {
      error = e.what();
      if (error.empty())
      {
        error = "unknown OpenEXR error";
      }
    }
  }
  if (!error.empty())
  {
    raise(PyExc_OSError, fn + ": cannot write '" + p + "': " + error);
  }
}

/// An OpenEXR image as float32 (height, width, 4) when it has an A channel, else
/// (height, width, 3); top row first; R, G or B missing read as 0 (OpenEXR's fill).
py::array_t<float> readExr(py::object path)
{
  const std::string fn = "read_exr";
  const std::string p = strOf(py::module_::import("os").attr("fspath")(path));
  std::string error;
  std::vector<float> pixels;
  int w = 0, h = 0, channels = 4;
  {
    py::gil_scoped_release release;
    try
    {
      Imf::InputFile file(p.c_str());
      const Imath::Box2i dw = file.header().dataWindow();
      w = dw.max.x - dw.min.x + 1;
      h = dw.max.y - dw.min.y + 1;
      channels = file.header().channels().findChannel("A") ? 4 : 3;
      pixels.assign(static_cast<std::size_t>(w) * h * channels, 0.0f);
      const std::size_t xStride = channels * sizeof(float);
      const std::size_t yStride = xStride * static_cast<std::size_t>(w);
      // Slices are addressed by (x, y) in the data window: shift the base to its corner.
      char* base = reinterpret_cast<char*>(pixels.data()) - dw.min.x * xStride - dw.min.y * yStride;
      const char* names[4] = { "R", "G", "B", "A" };
      Imf::FrameBuffer fb;
      for (int c = 0; c < channels; ++c)
      {
        fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xStride, yStride, 1, 1, 0.0));
      }
      file.setFrameBuffer(fb);
      file.readPixels(dw.min.y, dw.max.y);
    }
    catch (const std::exception& e)
    {
      error = e.what();
      if (error.empty())
      {
        error = "unknown OpenEXR error";
      }
    }
  }
  if (!error.empty())
  {
    raise(PyExc_OSError, fn + ": cannot read '" + p + "': " + error);
  }
  py::array_t<float> out({ static_cast<py::ssize_t>(h), static_cast<py::ssize_t>(w), static_cast<py::ssize_t>(channels) });
  std::memcpy(out.mutable_data(), pixels.data(), pixels.size() * sizeof(float));
  return out;
}

py::list opacityList(const std::vector<OpacityPoint>& pts)
{
  py::list l;
  for (const auto& p : pts)
  {
    l.append(py::make_tuple(p.x, p.a));
  }
  return l;
}

py::list enumSpecsList()
{
  py::list out;
  for (const EnumSpec* spec : enumSpecs())
  {
    py::list entries;
    for (const EnumEntry& e : spec->entries)
    {
      py::dict d;
      d["value"] = e.value;
      d["vtk_name"] = e.vtkName;
      d["name"] = e.name;
      entries.append(d);
    }
    py::dict d;
    d["name"] = spec->property;
    d["what"] = spec->what;
    d["entries"] = entries;
    d["invalidates_field"] = spec->invalidatesField;
    out.append(d);
  }
  return out;
}

double resolveSampleDistanceArg(py::handle dims, py::handle spacing, double sampleDistance, py::handle direction)
{
  const std::string fn = "resolve_sample_distance";
  checkParameterArg(fn, "sample_distance", "SampleDistance", sampleDistance);
  const auto d = numbers(dims, 3, fn + ": dims must be 3 point counts (x, y, z)");
  VolumeView v;
  v.spacing = vec3Arg(fn, "spacing", spacing);
  v.direction = directionArg(fn, direction);
  for (int a = 0; a < 3; ++a)
  {
    if (!(d[a] >= 1 && d[a] <= INT_MAX && d[a] == std::floor(d[a])))
    {
      valueError(fn + ": dims must be 3 integers >= 1, got " + reprOf(dims));
    }
    if (!(std::isfinite(v.spacing[a]) && v.spacing[a] > 0.0))
    {
      valueError(fn + ": spacing must be 3 finite numbers > 0, got " + reprOf(spacing));
    }
    v.dims[a] = static_cast<int>(d[a]);
  }
  return resolveSampleDistance(v, sampleDistance);
}

py::list colorList(const std::vector<ColorPoint>& pts)
{
  py::list l;
  for (const auto& p : pts)
  {
    l.append(py::make_tuple(p.x, p.r, p.g, p.b));
  }
  return l;
}

// ---- the module's two main functions ---------------------------------------------------
//
// Every argument but the volume is keyword-only. The numeric defaults are the core's own:
// Limits.h for the parameters of parameter_specs(), the core's structs for the rest.

const char* const ComputeFieldDoc = R"doc(Precompute the ambient light field V of a volume (Eqs 7-12); returns a Field.

volume: 3-D numpy array [z, y, x] of uint8, int16, uint16, int32, float32 or float64, one
  scalar per point (used in place when C-contiguous and native, else copied once); NaN
  and Inf are transparent.
spacing, origin: (x, y, z) of the point grid; each spacing within volume_limits()'s
  spacing_min..spacing_max, the widest at most spacing_ratio_max times the thinnest.
direction: None (the identity) or the image's direction matrix, 9 numbers row-major or
  3x3 (column j: index axis j in the world, VolumeImage.direction): the volume stays in
  its dataset frame (origin + spacing * index), but the lights are fixed to the world
  and the grid's in-plane spacing is that of the index axes nearest world x and y, so
  a flipped or permuted file gets the axial file's field. Finite, |det| >= 1e-6.
opacity: [(x, a), ...] (a in [0, 1], opacity per unit_distance) or "x:a,..."; color:
  [(x, r, g, b), ...] (in [0, 1]) or "x:r:g:b,..."; None: transparent, white. Nodes come
  in any order; one at the x of an earlier one replaces it (vtkPiecewiseFunction::AddPoint).
unit_distance: the opacity's unit distance in dataset units (> 0).
gradient_opacity: vtkVolumeProperty's gradient opacity, [(m, a), ...] or "m:a,...": the
  factor a (in [0, 1]) the step opacity is multiplied by at gradient magnitude m, in data
  units per average spacing as VTK measures it (docs/core.md, "Gradient opacity"); None or
  1 everywhere: none.
scalar_range: (min, max) the transfer-function tables span; None: the volume's finite range.
lights, radius_scale, f0, epsilon, spawn_epsilon, generations: NumberOfLights,
  DiscRadiusScale, F0, Epsilon, SpawnEpsilon, ReflectionGenerations of parameter_specs().
light_set: 'antipodal' or 'fibonacci'. field_scale: one of field_scales() (1, 0.5, 0.25).
precision: field storage, 'float32' or 'float16'.
sampling: what a cell records of each light's path through it (enum_specs()
  'FieldSampling'; default field_defaults()['sampling']): 'slab-entry' (the light entering
  the cell's slab; 1.4x too bright at opaque surfaces thinner than a cell, docs/core.md
  "The surface bias"), 'entry-exit-mean' (the mean of the light entering and leaving it),
  'cell-centre', 'slab-mean', 'visible-depth'.
threads: 0 for all cores. audit: fill Field.audit (energy bookkeeping).
progress: None or callable(fraction) returning None/True to go on, False to cancel (raises
  Cancelled); Ctrl-C cancels too (raises KeyboardInterrupt).
memory_limit_gib: refuse (ValueError) a precompute that would need more memory; 0 is the
  automatic limit (automatic_memory_limit_gib()). check_field_memory() makes the same check
  from a shape alone (the whole grid's need, a bound for any crop).
crop: cut the field's grid and the sweep to the cells the opacity makes non-transparent,
  padded by one cell (docs/core.md "The field's crop"); it equals the whole grid's field
  wherever render() reads it. Field.dims and origin are the crop's, Field.whole_dims the
  whole grid's. Ignored when radius_scale < 1. False: the whole grid.

A bad value raises ValueError naming the argument, the value and the limit; a wrong type,
or any argument but the volume given by position, raises TypeError.)doc";

void defineComputeField(py::module_& m)
{
  const AmbientFieldParams d;
  const VolumeView v;
  m.def("compute_field", &computeField, py::arg("volume"), py::kw_only(),
    py::arg("spacing") = tuple3(v.spacing), py::arg("origin") = tuple3(v.origin), py::arg("direction") = py::none(),
    py::arg("opacity") = py::none(), py::arg("color") = py::none(),
    py::arg("unit_distance") = TransferFunction{}.unitDistance, py::arg("scalar_range") = py::none(),
    py::arg("lights") = limits::NumberOfLightsDefault, py::arg("light_set") = lightSetName(d.lightSet),
    py::arg("radius_scale") = limits::DiscRadiusScaleDefault,
    py::arg("field_scale") = 1.0 / limits::FieldResolutionDivisorDefault,
    py::arg("precision") = precisionName(d.precision),
    py::arg("sampling") = fieldSamplingSpec().nameOf(static_cast<int>(d.sampling)), py::arg("f0") = limits::F0Default,
    py::arg("epsilon") = limits::EpsilonDefault, py::arg("spawn_epsilon") = limits::SpawnEpsilonDefault,
    py::arg("generations") = limits::ReflectionGenerationsDefault, py::arg("threads") = d.threads,
    py::arg("audit") = d.energyAudit, py::arg("progress") = py::none(),
    py::arg("memory_limit_gib") = limits::MemoryLimitGiBDefault, py::arg("gradient_opacity") = py::none(),
    py::arg("crop") = d.crop, ComputeFieldDoc);
}

const char* const RenderDoc = R"doc(Render a volume (Eqs 13-16); returns (image, stats).

backend: 'cpu', the core's CPU fusion ray caster; or the VTK mapper's fusion shader
  through the VTK-free headless GL host: 'egl', 'osmesa' or 'auto' (EGL, else OSMesa), no
  display needed; a missing library raises RuntimeError naming the Debian packages.
volume, spacing, origin, direction, opacity, color, unit_distance, scalar_range: as
  compute_field (a field of another direction matrix raises ValueError).
field: a Field from compute_field() on the same volume, opacity, unit distance and scalar
  range; modes 'fusion' and 'ambient' need one ('transmitted' and 'dvr' none). A field of
  another volume geometry raises ValueError, of another opacity warns (RuntimeWarning).
width, height: image size in pixels, each in [1, volume_limits()["image_size_max"]].
azimuth, elevation (degrees, finite), view_angle (degrees, in (0, 180)): the camera frames
  the volume like vtkRenderer::ResetCamera, then Azimuth and Elevation (camera_framing()).
camera: None, or a dict with any of position, focal_point, view_up, view_angle, parallel,
  parallel_scale, clipping_range, world_to_ndc (4x4 row-major), overriding that framing.
dim1, dim2, sample_distance, early_termination: Dim1, Dim2 (the weights of Eq 15),
  Exposure (exposure: the scale on the lit colour before the background; not in 'dvr'),
  SampleDistance (0: half the in-plane spacing), EarlyTerminationThreshold of
  parameter_specs().
mode: 'fusion', 'ambient', 'transmitted' or 'dvr' (render_defaults()).
interpolation: of the field, 'idw' (Eq 13), 'masked-trilinear' or 'trilinear'.
linear: trilinear scalar sampling (False: nearest). background: (r, g, b), each in [0, 1].
threads: 0 for all cores (cpu backend). timed_frames: GL backends: further draws to time,
  in [0, 1000].
key_lights: None or a list of at most 6 dicts, each a shadowed directional light
  (KeyLights.h): direction (x, y, z) in dataset coordinates towards the light, or
  headlight=True (its shadow is the ray's own 1 - A); intensity (default 1) and color
  (default (1, 1, 1)). Each light's shadow volume is swept on the field grid of
  shadow_scale (one of field_scales()); stats["shadow_seconds"] is their time.
shade: the key lights shade with two-sided Blinn-Phong on the scalar gradient (material:
  a dict of ambient, diffuse, specular, specular_power; vtkVolumeProperty's defaults).
transmitted: the reading of Eq 14, 'headlight' (1 - A), 'schlick' or 'lambert'.

image: float32 array (height, width, 4), rows top to bottom, RGB composited over the
background (rgb = C + (1 - A) bg) and A. stats: dict(seconds, samples (None on GL),
sample_distance, backend); the GL backends add gl_backend, egl_platform, gl_vendor,
gl_renderer, gl_version, upload_seconds, compile_seconds, first_draw_seconds,
draw_seconds (each draw + glFinish), readback_seconds and timed_frames, and seconds is the
median of the timed draws (the first draw when timed_frames is 0).

A bad value raises ValueError naming the argument, the value and the limit; a wrong type,
or any argument but the volume given by position, raises TypeError.)doc";

void defineRender(py::module_& m)
{
  const RenderParams d;
  const VolumeView v;
  m.def("render", &render, py::arg("volume"), py::kw_only(), py::arg("spacing") = tuple3(v.spacing),
    py::arg("origin") = tuple3(v.origin), py::arg("direction") = py::none(), py::arg("opacity") = py::none(),
    py::arg("color") = py::none(), py::arg("unit_distance") = TransferFunction{}.unitDistance,
    py::arg("scalar_range") = py::none(), py::arg("field") = py::none(), py::arg("width") = d.width,
    py::arg("height") = d.height, py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0,
    py::arg("view_angle") = Camera{}.viewAngle, py::arg("dim1") = limits::Dim1Default,
    py::arg("dim2") = limits::Dim2Default, py::arg("exposure") = limits::ExposureDefault, py::arg("mode") = std::string(shadingModeName(d.mode)),
    py::arg("interpolation") = std::string(interpolationName(d.interpolation)),
    py::arg("sample_distance") = limits::SampleDistanceDefault,
    py::arg("early_termination") = limits::EarlyTerminationThresholdDefault,
    py::arg("linear") = d.linearScalars, py::arg("background") = tuple3(d.background),
    py::arg("threads") = d.threads, py::arg("camera") = py::none(), py::arg("backend") = "cpu",
    py::arg("timed_frames") = 0, py::arg("key_lights") = py::none(), py::arg("shade") = d.shade,
    py::arg("material") = py::none(),
    py::arg("transmitted") = std::string(transmittedReadingName(d.transmitted)),
    py::arg("shadow_scale") = 1.0 / limits::FieldResolutionDivisorDefault, py::arg("gradient_opacity") = py::none(),
    RenderDoc);
}

const char* const RenderReferenceDoc = R"doc(Render the reference image (docs/reference.md); returns (image, stats).

The CPU fusion ray caster of render(backend='cpu') with no field: at every sample the
ambient term is V_ref / V_norm, V_ref the mean over `directions` spherical-Fibonacci
directions of the exact transmittance of a shadow ray from the sample to the volume's cell
box (post-classified, the field's classification), marched with `shadow_step`.
volume, spacing, origin, direction, opacity, color, unit_distance, scalar_range, width,
height, azimuth, elevation, view_angle, camera, dim1, dim2, exposure, mode,
sample_distance, early_termination, linear, background, threads: as render() (the
directions are fixed to the world through `direction`, as the field's lights).
directions: M, in [reference_defaults()["directions_min"], ["directions_max"]].
shadow_step: in dataset units, at most half the smallest spacing; 0 chooses that.
shadow_cutoff: a shadow ray stops once its transmittance is below it and counts as 0
  (Ahat is low by less than shadow_cutoff / 0.5); 0 never stops.
progress: None or callable(fraction of the rows done) returning None/True to go on, False
  to cancel (raises Cancelled); Ctrl-C cancels too (raises KeyboardInterrupt).

image: as render(). stats: dict(seconds, samples, sample_distance, backend='reference',
directions, shadow_step, shadow_cutoff, gathers (samples whose ambient term was gathered),
shadow_rays, shadow_samples).)doc";

void defineRenderReference(py::module_& m)
{
  const RenderParams d;
  const VolumeView v;
  const ReferenceParams r;
  m.def("render_reference", &renderReferenceArg, py::arg("volume"), py::kw_only(),
    py::arg("spacing") = tuple3(v.spacing), py::arg("origin") = tuple3(v.origin), py::arg("direction") = py::none(),
    py::arg("opacity") = py::none(), py::arg("color") = py::none(),
    py::arg("unit_distance") = TransferFunction{}.unitDistance, py::arg("scalar_range") = py::none(),
    py::arg("width") = d.width, py::arg("height") = d.height, py::arg("azimuth") = 0.0,
    py::arg("elevation") = 0.0, py::arg("view_angle") = Camera{}.viewAngle,
    py::arg("dim1") = limits::Dim1Default, py::arg("dim2") = limits::Dim2Default,
    py::arg("exposure") = limits::ExposureDefault, py::arg("mode") = std::string(shadingModeName(d.mode)),
    py::arg("sample_distance") = limits::SampleDistanceDefault,
    py::arg("early_termination") = limits::EarlyTerminationThresholdDefault,
    py::arg("linear") = d.linearScalars, py::arg("background") = tuple3(d.background),
    py::arg("threads") = d.threads, py::arg("camera") = py::none(),
    py::arg("directions") = r.directions, py::arg("shadow_step") = r.shadowStep,
    py::arg("shadow_cutoff") = r.shadowCutoff, py::arg("progress") = py::none(),
    py::arg("gradient_opacity") = py::none(), RenderReferenceDoc);
  m.def("reference_transmittance", &referenceTransmittanceArg, py::arg("volume"), py::arg("points"), py::kw_only(),
    py::arg("spacing") = tuple3(v.spacing), py::arg("origin") = tuple3(v.origin),
    py::arg("opacity") = py::none(), py::arg("color") = py::none(),
    py::arg("unit_distance") = TransferFunction{}.unitDistance, py::arg("scalar_range") = py::none(),
    py::arg("directions") = r.directions, py::arg("shadow_step") = r.shadowStep,
    py::arg("shadow_cutoff") = r.shadowCutoff, py::arg("direction") = py::none(),
    py::arg("gradient_opacity") = py::none(),
    "V_ref at points (n, 3) in dataset coordinates: the reference's mean transmittance over its M directions "
    "(docs/reference.md), comparable with Field.values read at the same points.");
  m.def("optical_depth_per_cell", &opticalDepthArg, py::arg("volume"), py::kw_only(), py::arg("cell_size") = 0.0,
    py::arg("field_scale") = 1.0 / limits::FieldResolutionDivisorDefault, py::arg("spacing") = tuple3(v.spacing),
    py::arg("origin") = tuple3(v.origin), py::arg("opacity") = py::none(),
    py::arg("unit_distance") = TransferFunction{}.unitDistance, py::arg("scalar_range") = py::none(),
    "The TF's optical depth per field cell as the volume sees it (ErrorBudget.h): the opacity-weighted mean "
    "of -ln(1 - a) over the volume's points, a the opacity of one cell-length step; the cell is cell_size, "
    "or the smallest in-plane spacing / field_scale when cell_size is 0.");
  m.def("predict_field_error",
    [](int lights, double fieldScale, const std::string& precision, const std::string& sampling, double tau) {
      const std::string fn = "predict_field_error";
      checkParameterArg(fn, "lights", "NumberOfLights", lights);
      const FieldSetting s{ lights, divisorArg(fn, fieldScale), choiceArg(fn, "precision", precision, Precisions) };
      if (!(tau >= 0.0 && std::isfinite(tau)))
      {
        valueError(fn + ": optical_depth must be a finite number >= 0, got " + num(tau));
      }
      return predictFieldError(s, choiceArg(fn, "sampling", sampling, Samplings), tau);
    },
    py::arg("lights"), py::arg("field_scale"), py::arg("precision"), py::arg("sampling"), py::arg("optical_depth"),
    "The error model's prediction (ErrorBudget.h) of the field's relative error at the visible points for a "
    "setting and the optical depth per cell at its cell size (optical_depth_per_cell).");
  m.def("choose_field_setting", &chooseFieldSettingArg, py::arg("volume"), py::arg("max_error"), py::kw_only(),
    py::arg("sampling") = fieldSamplingSpec().nameOf(static_cast<int>(AmbientFieldParams{}.sampling)),
    py::arg("spacing") = tuple3(v.spacing), py::arg("origin") = tuple3(v.origin), py::arg("opacity") = py::none(),
    py::arg("unit_distance") = TransferFunction{}.unitDistance, py::arg("scalar_range") = py::none(),
    "The error budget: the cheapest field setting predicted to keep the field's error at the visible points "
    "under max_error (a fraction, 0.01 = 1%); a dict of lights, field_scale, precision, predicted_field_error, "
    "optical_depth_per_cell, cost (lights x cells), bytes, met (False: none meets it, the most accurate "
    "setting is returned).");
  m.def("error_model",
    []() {
      const FieldErrorModel& e = errorModel();
      py::dict d;
      d["slab_entry_a"] = e.slabEntryA;
      d["entry_exit_mean_a"] = e.entryExitMeanA;
      d["p"] = e.p;
      d["b"] = e.b;
      d["q"] = e.q;
      d["float16"] = e.float16;
      py::list c;
      for (const FieldSetting& s : errorBudgetCandidates())
      {
        c.append(settingDict(s));
      }
      d["candidates"] = c;
      return d;
    },
    "The error model's coefficients and the budget's candidate settings (ErrorBudget.h).");
  m.def("reference_defaults",
    []()
    {
      py::dict d;
      d["directions"] = limits::ReferenceDirectionsDefault;
      d["directions_min"] = limits::ReferenceDirectionsMin;
      d["directions_max"] = limits::ReferenceDirectionsMax;
      d["shadow_cutoff"] = limits::ReferenceShadowCutoffDefault;
      d["shadow_cutoff_min"] = limits::ReferenceShadowCutoffMin;
      d["shadow_cutoff_max"] = limits::ReferenceShadowCutoffMax;
      d["shadow_step_fraction_max"] = limits::ReferenceShadowStepFractionMax;
      return d;
    },
    "The reference renderer's ranges and defaults (Limits.h): directions (M), shadow_cutoff, "
    "and shadow_step_fraction_max, the most the shadow step may be as a fraction of the "
    "smallest spacing.");
}
} // namespace

PYBIND11_MODULE(core, m)
{
  m.doc() = "Shadowless core: precomputed ambient light field and CPU fusion ray caster "
            "(Yuan et al. 2024) for numpy volumes indexed [z, y, x].";
  m.attr("__version__") = SHADOWLESS_VERSION;

  // KeyboardInterrupt-like: a generic `except Exception` does not swallow a cancel.
  py::register_exception<Cancelled>(m, "Cancelled", PyExc_KeyboardInterrupt);

  py::class_<FieldHandle>(m, "Field",
    "A precomputed ambient light field V (Eq 12) on its own grid; pass it to render().")
    .def_property_readonly("values", &fieldValues,
      "Read-only float32 array [z, y, x] of V (decoded when stored as float16).")
    .def_property_readonly("dims",
      [](const FieldHandle& h) {
        const auto& d = h.field.grid().dims;
        return py::make_tuple(d[0], d[1], d[2]);
      },
      "Cells per axis (x, y, z).")
    .def_property_readonly("whole_dims",
      [](const FieldHandle& h) {
        const auto& d = h.field.wholeGrid.dims;
        return py::make_tuple(d[0], d[1], d[2]);
      },
      "Cells per axis of the whole volume's grid, of which dims is a box (the crop); "
      "(0, 0, 0) for a field made with from_values.")
    .def_property_readonly("spacing",
      [](const FieldHandle& h) { return tuple3(h.field.grid().spacing); }, "Cell size (x, y, z).")
    .def_property_readonly("origin", [](const FieldHandle& h) { return tuple3(h.field.grid().origin); },
      "Min corner of the grid (not the first cell centre).")
    .def_property_readonly("first_cell_center",
      [](const FieldHandle& h) { return tuple3(h.field.grid().cellCenter(0, 0, 0)); },
      "Centre of cell (0, 0, 0): the origin of the field as point data (e.g. in a .vti).")
    .def_property_readonly("precision",
      [](const FieldHandle& h) { return precisionName(h.field.precision()); },
      "'float32' or 'float16' (storage).")
    .def_property_readonly("seconds", [](const FieldHandle& h) { return h.field.seconds; },
      "Precompute wall time in seconds.")
    .def_property_readonly("classify_seconds",
      [](const FieldHandle& h) { return h.field.classifySeconds; },
      "Part of seconds spent classifying the medium on the field grid.")
    .def_property_readonly("sweep_seconds", [](const FieldHandle& h) { return h.field.sweepSeconds; },
      "Part of seconds spent sweeping the lights (includes reflect_seconds).")
    .def_property_readonly("reflect_seconds",
      [](const FieldHandle& h) { return h.field.reflectSeconds; },
      "Part of seconds spent tracing reflected rays (f0 > 0).")
    .def_property_readonly("voxel_light_updates",
      [](const FieldHandle& h) { return h.field.voxelLightUpdates; }, "Cells x lights swept.")
    .def("at",
      [](const FieldHandle& h, py::object points, const std::string& interpolation) {
        const std::string fn = "Field.at";
        auto pts = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
        if (!pts || pts.ndim() != 2 || pts.shape(1) != 3)
        {
          throw py::value_error(fn + ": points must be an array of shape (n, 3)");
        }
        const AmbientInterpolation mode = choiceArg(fn, "interpolation", interpolation, Interpolations);
        py::array_t<double> out(pts.shape(0));
        const double* in = pts.data();
        double* o = out.mutable_data();
        for (py::ssize_t i = 0; i < pts.shape(0); ++i)
        {
          o[i] = interpolateField(h.field, glm::dvec3(in[3 * i], in[3 * i + 1], in[3 * i + 2]), mode);
        }
        return out;
      },
      py::arg("points"), py::arg("interpolation") = std::string(interpolationName(RenderParams{}.interpolation)),
      "V at points (n, 3) in dataset coordinates, interpolated as the CPU caster does (interpolation: "
      "'idw', 'masked-trilinear' or 'trilinear').")
    .def_property_readonly("bytes", [](const FieldHandle& h) { return h.field.bytes(); },
      "Bytes of field storage.")
    .def_property_readonly("peak_working_bytes",
      [](const FieldHandle& h) { return h.field.peakWorkingBytes; },
      "Memory the precompute held at its peak.")
    .def_property_readonly("lights", [](const FieldHandle& h) { return h.field.lights; },
      "Number of lights.")
    .def_property_readonly("field_scale",
      [](const FieldHandle& h) -> py::object {
        if (h.divisor <= 0)
          return py::none();
        return py::float_(1.0 / h.divisor);
      },
      "1, 0.5 or 0.25 of the Eq 7 grid; None for a field made with from_values.")
    .def_property_readonly("opacity_hash", [](const FieldHandle& h) { return h.opacityHash; },
      "Hash of the opacity table, unit distance and range the field depends on (0 if unknown).")
    .def_property_readonly("audit", &auditDict,
      "Energy audit dict (emitted, absorbed, exited, clipped, terminated, capped, "
      "reflected_rays, budget_dropped_rays, relative_closure_error) when computed with audit=True, else None.")
    .def_property_readonly("parameters", [](const FieldHandle& h) { return h.parameters.attr("copy")(); },
      "The compute_field arguments the field was made with.")
    .def_static("from_values", &fieldFromValues, py::arg("values"), py::arg("spacing"),
      py::arg("origin"), py::arg("precision") = "float32",
      py::arg("lights") = limits::NumberOfLightsDefault, py::arg("opacity_hash") = 0,
      py::arg("direction") = py::none(),
      "Make a Field from values [z, y, x] on a grid with the given cell spacing and min-corner "
      "origin (e.g. one read back from a .vti: origin = first cell centre - spacing / 2). "
      "opacity_hash: Field.opacity_hash of the field it copies (0: unknown, not checked). "
      "direction: the direction matrix of the volume it was computed for (compute_field's; "
      "None: unknown, not checked).")
    .def("dilated", [](const FieldHandle& h) {
        FieldHandle d = h;
        d.field = shadowless::dilateField(h.field);
        return d;
      },
      "The dilated render copy (algorithm.md 2.2.4): zero cells next to the field take the "
      "inverse-distance average of their non-zero neighbours, so plain trilinear sampling "
      "behaves like Eq 13 near surfaces.")
    .def("__repr__", [](const FieldHandle& h) {
      const auto& d = h.field.grid().dims;
      std::ostringstream s;
      s << "<shadowless.core.Field " << d[0] << "x" << d[1] << "x" << d[2] << " "
        << precisionName(h.field.precision()) << ", " << h.field.lights << " lights, "
        << h.field.seconds << " s>";
      return s.str();
    });

  defineComputeField(m);
  defineRender(m);
  defineRenderReference(m);

  m.def("presets", []() { return presetNames(); }, "Names of the transfer-function presets.");
  m.def("gl_backends",
    []()
    {
      py::list out;
#ifdef SHADOWLESS_WITH_GLHOST
      for (const gl::BackendStatus& st : gl::probeBackends())
      {
        py::dict d;
        d["backend"] = gl::backendName(st.backend);
        d["available"] = st.available;
        d["description"] = st.description;
        d["packages"] = gl::backendPackages(st.backend);
        out.append(d);
      }
#endif
      return out;
    },
    "The GL host's backends (egl, osmesa): list of dict(backend, available, description, "
    "packages); empty when the build has no GL host. Creates and destroys a context each.");
#ifdef SHADOWLESS_WITH_GLHOST
  m.def("gl_shader_sources",
    []()
    {
      const gl::ShaderSources src = gl::fusionShaderSources();
      py::dict d;
      d["vertex"] = src.vertex;
      d["fragment"] = src.fragment;
      return d;
    },
    "The GL host's fusion shaders as compiled (the mapper's shadowlessFusionFS.glsl after "
    "VTK 9.2's substitutions): dict(vertex, fragment). Needs no GL.");
#endif
  m.def("preset",
    [](const std::string& name, double dataMin, double dataMax) {
      const TransferFunction tf = preset(name, dataMin, dataMax);
      return py::make_tuple(opacityList(tf.opacity), colorList(tf.color));
    },
    py::arg("name"), py::arg("data_min") = 0.0, py::arg("data_max") = 1.0,
    "(opacity [(x, a)], color [(x, r, g, b)]) of a named preset; data_min/data_max are used "
    "by the relative presets (mr-default). Opacity is per unit distance 1.");
  m.def("key_light_direction",
    [](double azimuth, double elevation, py::object toEye, py::object up)
    {
      const std::string fn = "key_light_direction";
      if (!std::isfinite(azimuth) || !std::isfinite(elevation))
      {
        valueError(fn + ": azimuth and elevation must be finite");
      }
      const auto e = numbers(toEye, 3, fn + ": to_eye must be (x, y, z)");
      const auto u = numbers(up, 3, fn + ": up must be (x, y, z)");
      const glm::dvec3 d = directionFromAngles(azimuth, elevation, glm::dvec3(e[0], e[1], e[2]), glm::dvec3(u[0], u[1], u[2]));
      if (!std::isfinite(glm::length(d)))
      {
        valueError(fn + ": to_eye and up must be finite, non-zero and not parallel");
      }
      return py::make_tuple(d.x, d.y, d.z);
    },
    py::arg("azimuth"), py::arg("elevation"), py::arg("to_eye"), py::arg("up"),
    "The unit direction towards a key light at azimuth and elevation (degrees) in a view's "
    "frame: (0, 0) towards the eye, azimuth towards the view's right, elevation towards its up.");
  m.def("camera_framing", &cameraFraming, py::arg("bounds"), py::arg("azimuth") = 0.0,
    py::arg("elevation") = 0.0, py::arg("view_angle") = Camera{}.viewAngle,
    "The camera render() frames a box with (vtkRenderer::ResetCamera, then vtkCamera::Azimuth and "
    "Elevation with the view up turned along): position, focal_point, view_up, view_angle.");
  m.def("field_defaults",
    []()
    {
      const AmbientFieldParams p;
      py::dict d;
      d["sampling"] = fieldSamplingSpec().nameOf(static_cast<int>(p.sampling));
      return d;
    },
    "The core's defaults of compute_field's enumerated choices without a parameter_specs() "
    "entry: {'sampling': ...} (AmbientFieldParams).");
  m.def("render_defaults",
    []()
    {
      const RenderParams rp;
      py::dict d;
      d["interpolation"] = shadowless::interpolationName(rp.interpolation);
      d["mode"] = shadowless::shadingModeName(rp.mode);
      return d;
    },
    "Defaults of the render options that are not numeric parameters (interpolation, mode).");
  m.def("parameter_specs",
    []() {
      py::list l;
      for (const ParameterSpec& s : parameterSpecs())
      {
        py::dict d;
        d["name"] = s.name;
        d["min"] = s.min;
        d["max"] = s.max;
        d["default"] = s.defaultValue;
        d["integer"] = s.integer;
        d["invalidates_field"] = s.invalidatesField;
        d["doc"] = s.doc;
        d["enabled_by"] = s.enabledBy;
        l.append(d);
      }
      return l;
    },
    "Every user-facing parameter, from the one table in Limits.h: dicts of name, min, max, "
    "default, integer, invalidates_field, doc and enabled_by (the parameter that must be > 0 "
    "for this one to have an effect, or '').");
  m.def("check_parameter",
    [](const std::string& name, double value, const std::string& label)
    { checkParameter(name, value, label); },
    py::arg("name"), py::arg("value"), py::arg("label") = std::string(),
    "Raise ValueError with the standard message (\"LABEL is VALUE; it must be in [MIN, MAX] "
    "(NAME)\") when value is outside the range of parameter_specs()'s entry `name`.");
  m.def("quality_presets",
    []()
    {
      py::list l;
      for (const QualityPresetValues& q : qualityPresets())
      {
        py::dict d;
        d["name"] = qualityPresetSpec().nameOf(q.preset);
        d["value"] = q.preset;
        d["lights"] = q.numberOfLights;
        d["field_scale"] = q.fieldResolutionScale;
        d["precision"] = fieldPrecisionSpec().nameOf(q.fieldPrecision);
        d["interpolation"] = ambientInterpolationSpec().nameOf(q.ambientInterpolation);
        d["sample_distance"] = q.sampleDistance;
        l.append(d);
      }
      return l;
    },
    "The quality presets of Limits.h's qualityPresets(), in enum_specs()'s QualityPreset order: "
    "dicts of name, value, lights, field_scale, precision, interpolation, sample_distance (the "
    "compute_field() and render() keywords they set).");
  m.def("enum_specs", &enumSpecsList,
    "Every enumeration a user picks from (the one table per enum in Enums.h): dicts of name "
    "(the mapper's property, e.g. ShadingMode), what, invalidates_field, and entries: dicts of "
    "value, vtk_name (the mapper's constant) and name (the command line's and this module's "
    "spelling).");
  m.def("shading_reads_field",
    [](const std::string& mode, double dim1)
    { return shadingReadsField(choiceArg("shading_reads_field", "mode", mode, Modes), dim1); },
    py::arg("mode"), py::arg("dim1"),
    "Whether render() with this mode and dim1 reads the ambient field: the mode uses the "
    "ambient term (fusion, ambient) and dim1 > 0 (shadowless::shadingReadsField).");
  m.def("resolve_sample_distance", &resolveSampleDistanceArg, py::arg("dims"), py::arg("spacing"),
    py::arg("sample_distance") = limits::SampleDistanceDefault, py::arg("direction") = py::none(),
    "The ray-casting step render() and the mapper use for a volume of dims (x, y, z) points, "
    "spacing and direction (as compute_field's): sample_distance when > 0, else automatic "
    "(half the smaller spacing of the index axes nearest world x and y, at most the thinnest "
    "extent / limits' SamplesAcrossThinnestExtent).");
  m.def("check_spacing",
    [](py::object spacing) { checkSpacing(vec3Arg("check_spacing", "spacing", spacing)); },
    py::arg("spacing"),
    "Raise ValueError naming the axis, the value and the limit unless compute_field and render "
    "accept this (x, y, z) spacing (volume_limits()).");
  m.def("volume_limits",
    []()
    {
      py::dict d;
      d["spacing_min"] = limits::SpacingMin;
      d["spacing_max"] = limits::SpacingMax;
      d["spacing_ratio_max"] = limits::SpacingRatioMax;
      d["image_size_max"] = limits::ImageSizeMax;
      return d;
    },
    "The spacing compute_field and render accept (Limits.h): each axis in [spacing_min, "
    "spacing_max], the widest at most spacing_ratio_max times the thinnest; rendered images "
    "are at most image_size_max pixels on a side.");
  m.def("parse_opacity",
    [](const std::string& text) { return opacityList(TransferFunction::parseOpacity(text)); },
    py::arg("text"), "Parse \"x:a,x:a,...\" into [(x, a), ...].");
  m.def("parse_color",
    [](const std::string& text) { return colorList(TransferFunction::parseColor(text)); },
    py::arg("text"), "Parse \"x:r:g:b,...\" into [(x, r, g, b), ...].");
  m.def("finite_range",
    [](py::object volume) {
      VolumeArg v = volumeArg("finite_range", volume, py::make_tuple(1.0, 1.0, 1.0),
        py::make_tuple(0.0, 0.0, 0.0));
      std::array<double, 2> r;
      {
        py::gil_scoped_release release;
        r = v.view.finiteRange();
      }
      return py::make_tuple(r[0], r[1]);
    },
    py::arg("volume"), "(min, max) of the finite values of a volume; (0, 0) when there are none.");
  m.def("write_exr", &writeExr, py::arg("path"), py::arg("rgba"),
    "Write a float32 RGBA OpenEXR image from an array (height, width, 4), top row first.");
  m.def("read_exr", &readExr, py::arg("path"),
    "Read an OpenEXR image as float32 (height, width, 4), or (height, width, 3) without an A "
    "channel, top row first (write_exr's layout); OSError naming the file when it cannot.");
  m.def("field_scales",
    []() {
      py::list l;
      for (int d : allowedDivisors())
      {
        l.append(1.0 / d);
      }
      return l;
    },
    "The allowed field_scale values (1, 0.5, 0.25), from the divisor limits.");
  m.def("check_field_memory", &checkFieldMemory, py::arg("shape"), py::kw_only(),
    py::arg("spacing") = py::make_tuple(1.0, 1.0, 1.0), py::arg("direction") = py::none(), py::arg("dtype") = "float32",
    py::arg("lights") = limits::NumberOfLightsDefault,
    py::arg("field_scale") = 1.0 / limits::FieldResolutionDivisorDefault,
    py::arg("f0") = limits::F0Default, py::arg("memory_limit_gib") = limits::MemoryLimitGiBDefault,
    R"doc(The memory check compute_field makes first, for a volume of this shape (z, y, x),
spacing, direction (as compute_field's) and dtype that need not exist. Returns
{'need_bytes', 'limit_bytes'} when it fits;
raises ValueError with compute_field's message (the need, the limit, how to fit) when not.
memory_limit_gib 0 is the automatic limit (see automatic_memory_limit_gib()).)doc");
  m.def("automatic_memory_limit_gib",
    []() { return automaticMemoryLimitBytes() / (1024.0 * 1024.0 * 1024.0); },
    "The limit memory_limit_gib=0 stands for, as it is now (MemoryLimitGiB in parameter_specs()).");
  m.def("available_memory_gib",
    []()
    {
      const double b = availableMemoryBytes();
      return b < 0.0 ? b : b / (1024.0 * 1024.0 * 1024.0);
    },
    "Memory this process can still allocate (MemAvailable, within its cgroup's limit); -1 when unknown.");
}
