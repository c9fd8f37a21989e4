#include "vtkAmbientFieldVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkMath.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkRenderer.h"
#include "vtkWeakPointer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include "shadowless/AmbientField.h"
#include "shadowless/Enums.h"
#include "shadowless/FusionPass.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/Limits.h"
#include "shadowless/Occupancy.h"
#include "shadowless/TransferFunction.h"

#include <glm/gtc/type_ptr.hpp>
#include <glm/mat4x4.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>

vtkAbstractObjectFactoryNewMacro(vtkAmbientFieldVolumeMapper);

namespace lim = shadowless::limits;

// Setters clamp to the parameter's range in the core's table (shadowless/Limits.h), the
// one source of truth.
#define SHADOWLESS_CLAMPED_SETTER(Name, Type)                                                      \
  void vtkAmbientFieldVolumeMapper::Set##Name(Type value)                                          \
  {                                                                                                \
    const Type v = static_cast<Type>(shadowless::parameterSpec(#Name).clamp(value));               \
    if (this->Name != v)                                                                           \
    {                                                                                              \
      this->Name = v;                                                                              \
      this->Modified();                                                                            \
    }                                                                                              \
  }                                                                                                \
  Type vtkAmbientFieldVolumeMapper::Get##Name##MinValue()                                          \
  {                                                                                                \
    return static_cast<Type>(shadowless::parameterSpec(#Name).min);                                \
  }                                                                                                \
  Type vtkAmbientFieldVolumeMapper::Get##Name##MaxValue()                                          \
  {                                                                                                \
    return static_cast<Type>(shadowless::parameterSpec(#Name).max);                                \
  }

SHADOWLESS_CLAMPED_SETTER(NumberOfLights, int)
SHADOWLESS_CLAMPED_SETTER(DiscRadiusScale, double)
SHADOWLESS_CLAMPED_SETTER(F0, double)
SHADOWLESS_CLAMPED_SETTER(Epsilon, double)
SHADOWLESS_CLAMPED_SETTER(SpawnEpsilon, double)
SHADOWLESS_CLAMPED_SETTER(ReflectionGenerations, int)
SHADOWLESS_CLAMPED_SETTER(Dim1, double)
SHADOWLESS_CLAMPED_SETTER(Dim2, double)
SHADOWLESS_CLAMPED_SETTER(Exposure, double)
SHADOWLESS_CLAMPED_SETTER(SampleDistance, double)
SHADOWLESS_CLAMPED_SETTER(EarlyTerminationThreshold, double)

#undef SHADOWLESS_CLAMPED_SETTER

double vtkAmbientFieldVolumeMapper::GetFieldResolutionScaleMinValue()
{
  return 1.0 / lim::FieldResolutionDivisorMax;
}
double vtkAmbientFieldVolumeMapper::GetFieldResolutionScaleMaxValue()
{
  return 1.0 / lim::FieldResolutionDivisorMin;
}

void vtkAmbientFieldVolumeMapper::SetFieldResolutionScale(double value)
{
  // Snap to 1, 0.5 or 0.25 (the divisors 1, 2, 4), nearest on a log scale.
  double best = 1.0;
  for (int d = lim::FieldResolutionDivisorMin; d <= lim::FieldResolutionDivisorMax; d *= 2)
  {
    if (std::abs(std::log2(std::max(value, 1e-9) * d)) < std::abs(std::log2(std::max(value, 1e-9) / best)))
    {
      best = 1.0 / d;
    }
  }
  if (this->FieldResolutionScale != best)
  {
    this->FieldResolutionScale = best;
    this->Modified();
  }
}

double vtkAmbientFieldVolumeMapper::GetMemoryLimitGiBMinValue()
{
  return lim::MemoryLimitGiBMin;
}
double vtkAmbientFieldVolumeMapper::GetMemoryLimitGiBMaxValue()
{
  return lim::MemoryLimitGiBMax;
}

#define SHADOWLESS_ENUM_SETTER(Name, Lo, Hi)                                                       \
  void vtkAmbientFieldVolumeMapper::Set##Name(int value)                                           \
  {                                                                                                \
    const int v = value < (Lo) ? (Lo) : (value > (Hi) ? (Hi) : value);                             \
    if (this->Name != v)                                                                           \
    {                                                                                              \
      this->Name = v;                                                                              \
      this->Modified();                                                                            \
    }                                                                                              \
  }
SHADOWLESS_ENUM_SETTER(LightSet, ANTIPODAL, FIBONACCI)
SHADOWLESS_ENUM_SETTER(FieldPrecision, FLOAT32, FLOAT16)
SHADOWLESS_ENUM_SETTER(AmbientInterpolation, INVERSE_DISTANCE, TRILINEAR)
SHADOWLESS_ENUM_SETTER(ShadingMode, FUSION, PLAIN_DVR)
SHADOWLESS_ENUM_SETTER(RenderBackend, GPU, CPU)
#undef SHADOWLESS_ENUM_SETTER

void vtkAmbientFieldVolumeMapper::SetQualityPreset(int value)
{
  const int v = value < INTERACTIVE ? INTERACTIVE : (value > HIGH ? HIGH : value);
  const shadowless::QualityPresetValues& p = shadowless::qualityPreset(v);
  if (this->QualityPreset != v)
  {
    this->QualityPreset = v;
    this->Modified();
  }
  // Through the setters: each calls Modified() only when its value changes.
  this->SetNumberOfLights(p.numberOfLights);
  this->SetFieldResolutionScale(p.fieldResolutionScale);
  this->SetFieldPrecision(p.fieldPrecision);
  this->SetAmbientInterpolation(p.ambientInterpolation);
  this->SetSampleDistance(p.sampleDistance);
}

namespace
{
using ParameterGetter = double (*)(vtkAmbientFieldVolumeMapper*);

// A parameter the field depends on, read through the mapper's getter of that name.
double parameterValue(vtkAmbientFieldVolumeMapper* m, const std::string& name)
{
#define SHADOWLESS_GETTER(Name)                                                                    \
  {                                                                                                \
    #Name, [](vtkAmbientFieldVolumeMapper* mapper) -> double { return mapper->Get##Name(); }       \
  }
  static const std::map<std::string, ParameterGetter> getters = { SHADOWLESS_GETTER(NumberOfLights),
    SHADOWLESS_GETTER(LightSet), SHADOWLESS_GETTER(DiscRadiusScale), SHADOWLESS_GETTER(F0),
    SHADOWLESS_GETTER(Epsilon), SHADOWLESS_GETTER(SpawnEpsilon),
    SHADOWLESS_GETTER(ReflectionGenerations), SHADOWLESS_GETTER(FieldResolutionScale),
    SHADOWLESS_GETTER(FieldPrecision) };
#undef SHADOWLESS_GETTER
  const auto it = getters.find(name);
  if (it == getters.end())
  {
    throw std::logic_error("vtkAmbientFieldVolumeMapper: no getter for the field parameter '" + name + "'");
  }
  return it->second(m);
}

// The value of every parameter the field depends on: each entry of
// shadowless::parameterSpecs() and shadowless::enumSpecs() that invalidates the field
// (a number only while its enabling parameter, if it has one, is > 0).
std::map<std::string, double> fieldParameterValues(vtkAmbientFieldVolumeMapper* m)
{
  std::map<std::string, double> values;
  for (const shadowless::ParameterSpec& s : shadowless::parameterSpecs())
  {
    if (s.invalidatesField && (s.enabledBy.empty() || parameterValue(m, s.enabledBy) > 0.0))
    {
      values[s.name] = parameterValue(m, s.name);
    }
  }
  for (const shadowless::EnumSpec* e : shadowless::enumSpecs())
  {
    if (e->invalidatesField)
    {
      values[e->property] = parameterValue(m, e->property);
    }
  }
  return values;
}
} // namespace

// Everything the field depends on (architecture.md: "one explicit function"). Camera,
// colours, shading mode and window size are deliberately absent, and so are Dim1/Dim2,
// the sample distance and the early termination, whose ParameterSpec entries say that
// they do not invalidate the field.
struct vtkAmbientFieldVolumeMapper::FieldKey
{
  const void* image = nullptr;
  const void* array = nullptr;
  vtkMTimeType dataTime = 0;                // the later of the image's and the array's MTime
  std::uint64_t opacityHash = 0;            // opacity table, its range and unit distance
  std::map<std::string, double> parameters; // fieldParameterValues()

  bool operator==(const FieldKey& o) const
  {
    return std::tie(image, array, dataTime, opacityHash, parameters) ==
      std::tie(o.image, o.array, o.dataTime, o.opacityHash, o.parameters);
  }
  /// Whether a field made for `o` lies on the grid of this key over the same data (the
  /// grid follows from the data and FieldResolutionScale alone).
  bool sameDataAndGrid(const FieldKey& o) const
  {
    return image == o.image && array == o.array && dataTime == o.dataTime &&
      parameters.at("FieldResolutionScale") == o.parameters.at("FieldResolutionScale");
  }
};

// What ValidateInput() and SelectScalars() found: the values to render and their grid.
struct vtkAmbientFieldVolumeMapper::ScalarInput
{
  vtkImageData* image = nullptr;
  vtkDataArray* scalars = nullptr;
  int dims[3] = { 0, 0, 0 };
  double origin[3] = { 0, 0, 0 }; // of the first value (a cell centre for cell data)
  double spacing[3] = { 1, 1, 1 };
};

struct vtkAmbientFieldVolumeMapper::Internals
{
  // Scalars as float (what the textures and the core read).
  std::vector<float> scalars;
  const void* scalarsImage = nullptr;
  const void* scalarsArray = nullptr;
  vtkMTimeType scalarsTime = 0;
  unsigned long scalarsVersion = 0;
  shadowless::VolumeView view;

  // Transfer-function tables.
  shadowless::TransferTable table;
  vtkMTimeType tableTime = 0;
  const void* tableProperty = nullptr;
  double tableRange[2] = { 0, 0 };
  unsigned long tableVersion = 0;
  std::vector<float> stepOpacity;
  double stepOpacityDistance = -1.0; // the resolved sample distance it is corrected for
  unsigned long stepOpacityTableVersion = 0;

  // Empty-space skipping: per block of BlockSize^3 cells, whether any opacity is possible.
  std::vector<unsigned char> occupancy;
  int blockDims[3] = { 0, 0, 0 };
  unsigned long occupancyVersion = 0;
  unsigned long occupancyScalars = 0, occupancyTable = 0;

  // The field and what it was computed from.
  shadowless::AmbientField field;
  std::vector<float> fieldValues;
  bool hasField = false;
  FieldKey key;
  unsigned long fieldVersion = 0;

  std::string lastError;

  // Asynchronous precompute: at most one job; a newer key cancels it (the latest wins).
  struct Job
  {
    FieldKey key;
    std::vector<float> scalars; // the job's own copy: the render may replace in.scalars
    shadowless::VolumeView view;
    shadowless::TransferTable table;
    std::atomic<double> progress{ 0.0 };
    std::atomic<bool> cancel{ false };
    std::future<shadowless::AmbientField> result;
  };
  std::unique_ptr<Job> job;
  FieldKey storeKey; // the key of the field StoreComputedField() takes
  // A precompute that was aborted or failed is not restarted for the same state (no
  // retry loop, and an abort stays an abort): the next change of its inputs retries.
  FieldKey failedKey;
  bool hasFailedKey = false;
  std::string failedError;
  /// Remembers that the precompute for `k` was aborted or failed with `error`.
  void fail(const FieldKey& k, std::string error)
  {
    failedKey = k;
    hasFailedKey = true;
    failedError = std::move(error);
  }
  vtkWeakPointer<vtkRenderWindowInteractor> interactor;
  bool interactorGiven = false; // SetPrecomputeInteractor() was called: Render() keeps out
  vtkWeakPointer<vtkRenderWindowInteractor> timerInteractor;
  int timerId = -1;
  unsigned long timerObserver = 0;
};

vtkAmbientFieldVolumeMapper::vtkAmbientFieldVolumeMapper()
  : NumberOfLights(lim::NumberOfLightsDefault)
  , LightSet(ANTIPODAL)
  , DiscRadiusScale(lim::DiscRadiusScaleDefault)
  , F0(lim::F0Default)
  , Epsilon(lim::EpsilonDefault)
  , SpawnEpsilon(lim::SpawnEpsilonDefault)
  , ReflectionGenerations(lim::ReflectionGenerationsDefault)
  , FieldResolutionScale(1.0 / lim::FieldResolutionDivisorDefault)
  , FieldPrecision(FLOAT32)
  , AmbientInterpolation(
      shadowless::RenderParams{}.interpolation == shadowless::AmbientInterpolation::MaskedTrilinear
        ? MASKED_TRILINEAR
        : INVERSE_DISTANCE)
  , Dim1(lim::Dim1Default)
  , Dim2(lim::Dim2Default)
  , Exposure(lim::ExposureDefault)
  , QualityPreset(BALANCED)
  , SampleDistance(lim::SampleDistanceDefault)
  , EarlyTerminationThreshold(lim::EarlyTerminationThresholdDefault)
  , ShadingMode(FUSION)
  , RenderBackend(GPU)
  , NumberOfThreads(0)
  , AsynchronousPrecompute(0)
  , MemoryLimitGiB(lim::MemoryLimitGiBDefault)
  , LastPrecomputeSeconds(0.0)
  , FieldMemoryBytes(0)
  , PrecomputeCount(0)
  , Internal(new Internals)
{
  this->FieldDimensions[0] = this->FieldDimensions[1] = this->FieldDimensions[2] = 0;
  this->FieldSpacing[0] = this->FieldSpacing[1] = this->FieldSpacing[2] = 0.0;
}

vtkAmbientFieldVolumeMapper::~vtkAmbientFieldVolumeMapper()
{
  this->CancelPrecompute(); // joins the worker: it reads the job's own copies only
  this->StopPrecomputeTimer();
}

const char* vtkAmbientFieldVolumeMapper::GetLastErrorText()
{
  return this->Internal->lastError.c_str();
}

void vtkAmbientFieldVolumeMapper::SetLastError(const std::string& text)
{
  this->Internal->lastError = text;
  if (!text.empty())
  {
    vtkErrorMacro(<< text);
  }
}

namespace
{
const char* const AbortedText = "vtkAmbientFieldVolumeMapper: the field precompute was cancelled "
                                "(it is not restarted until something the field depends on changes)";

shadowless::AmbientFieldParams fieldParams(vtkAmbientFieldVolumeMapper* m)
{
  shadowless::AmbientFieldParams p;
  p.numberOfLights = m->GetNumberOfLights();
  // The mapper's constants are the core enums' values (Enums.h, Testing/Python/test_rules.py).
  p.lightSet = static_cast<shadowless::LightSet>(m->GetLightSet());
  p.discRadiusScale = m->GetDiscRadiusScale();
  p.f0 = m->GetF0();
  p.epsilon = m->GetEpsilon();
  p.spawnEpsilon = m->GetSpawnEpsilon();
  p.reflectionGenerations = m->GetReflectionGenerations();
  p.resolutionDivisor = static_cast<int>(std::lround(1.0 / m->GetFieldResolutionScale()));
  p.precision = static_cast<shadowless::FieldPrecision>(m->GetFieldPrecision());
  p.threads = m->GetNumberOfThreads();
  p.memoryLimitBytes = shadowless::memoryLimitBytes(m->GetMemoryLimitGiB()); // 0: automatic, now
  return p;
}

int tableWidth(vtkPiecewiseFunction* op, vtkColorTransferFunction* ctf, double r0, double r1)
{
  // VTK's rule (vtkOpenGLVolumeLookupTable): max(1024, next power of two of the TF's own
  // resolution), capped.
  int ideal = 0;
  if (op)
  {
    ideal = std::max(ideal, op->EstimateMinNumberOfSamples(r0, r1));
  }
  if (ctf)
  {
    ideal = std::max(ideal, ctf->EstimateMinNumberOfSamples(r0, r1));
  }
  return shadowless::transferTableWidth(ideal);
}

// The property's opacity and colour (or gray) functions sampled over the finite data
// range, as vtkGPUVolumeRayCastMapper does. Throws (the core's message) on a bad table.
shadowless::TransferTable sampleTransferFunctions(vtkVolumeProperty* prop, vtkPiecewiseFunction* opacity,
  vtkColorTransferFunction* color, vtkPiecewiseFunction* gray, const double range[2])
{
  const double r0 = range[0], r1 = shadowless::widenConstantRange(range[0], range[1]);
  const int w = tableWidth(opacity, color, r0, r1);
  std::vector<float> a(w), rgb(3 * static_cast<std::size_t>(w));
  opacity->GetTable(r0, r1, w, a.data());
  if (color)
  {
    color->GetTable(r0, r1, w, rgb.data());
  }
  else
  {
    std::vector<float> g(w);
    gray->GetTable(r0, r1, w, g.data());
    for (int i = 0; i < w; ++i)
    {
      rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g[i];
    }
  }
  return shadowless::TransferTable::fromTables(
    std::move(a), std::move(rgb), r0, r1, prop->GetScalarOpacityUnitDistance(0));
}

// The first n values of component 0 as float.
void scalarsToFloat(vtkDataArray* scalars, vtkIdType n, float* dst)
{
  if (scalars->HasStandardMemoryLayout())
  {
    switch (scalars->GetDataType())
    {
      vtkTemplateMacro(std::transform(static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)),
        static_cast<const VTK_TT*>(scalars->GetVoidPointer(0)) + n, dst,
        [](VTK_TT x) { return static_cast<float>(x); }));
      default:
        for (vtkIdType i = 0; i < n; ++i)
        {
          dst[i] = static_cast<float>(scalars->GetComponent(i, 0));
        }
    }
  }
  else
  {
    for (vtkIdType i = 0; i < n; ++i)
    {
      dst[i] = static_cast<float>(scalars->GetComponent(i, 0));
    }
  }
}
} // namespace

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::PrepareInput(vtkVolume* vol, PreparedView& out)
{
  this->Internal->lastError.clear();
  ScalarInput input;
  if (!this->PrepareFieldInputs(vol, input))
  {
    return false;
  }
  // The field, only when the shading reads it (no work a scene does not need).
  const bool usesField =
    shadowless::shadingReadsField(static_cast<shadowless::ShadingMode>(this->ShadingMode), this->Dim1);
  if (usesField && !this->RefreshField())
  {
    return false;
  }
  this->DescribeView(vol, usesField, out);
  this->DirectionMatrix(vol, input.image, out);
  this->ClipPlanesInData(out);
  this->UpdateOccupancy(out);
  return true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::PrepareFieldInputs(vtkVolume* vol, ScalarInput& input)
{
  return this->ValidateInput(vol, input) && this->ConvertScalars(input) &&
    this->UpdateTables(vol, input.scalars);
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::ValidateInput(vtkVolume* vol, ScalarInput& input)
{
  if (!vol)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper: no vtkVolume");
    return false;
  }
  if (this->GetInputAlgorithm())
  {
    this->GetInputAlgorithm()->UpdateInformation();
    this->GetInputAlgorithm()->Update();
  }
  vtkDataSet* ds = this->GetInput();
  vtkImageData* image = vtkImageData::SafeDownCast(ds);
  if (!image)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: the input is " << (ds ? ds->GetClassName() : "missing")
        << "; it must be vtkImageData";
    this->SetLastError(msg.str());
    return false;
  }
  if (this->BlendMode != vtkVolumeMapper::COMPOSITE_BLEND)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: blend mode " << this->BlendMode
        << " is not supported; only COMPOSITE_BLEND (0) is";
    this->SetLastError(msg.str());
    return false;
  }
  return this->SelectScalars(image, input);
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::SelectScalars(vtkImageData* image, ScalarInput& input)
{
  int extent[6];
  image->GetExtent(extent);
  int* dims = input.dims;
  for (int a = 0; a < 3; ++a)
  {
    dims[a] = extent[2 * a + 1] - extent[2 * a] + 1;
  }
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: the input's extent (" << extent[0] << ", " << extent[1] << ", "
        << extent[2] << ", " << extent[3] << ", " << extent[4] << ", " << extent[5] << ") is empty";
    this->SetLastError(msg.str());
    return false;
  }
  int cellFlag = 0;
  vtkDataArray* scalars = vtkAbstractMapper::GetScalars(image, this->ScalarMode, this->ArrayAccessMode,
    this->ArrayId, this->ArrayName, cellFlag);
  if (!scalars)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper: the input has no scalars to render (check the "
                       "scalar mode and the selected array)");
    return false;
  }
  if (scalars->GetNumberOfComponents() != 1)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: scalars '" << (scalars->GetName() ? scalars->GetName() : "")
        << "' have " << scalars->GetNumberOfComponents() << " components; only 1 is supported";
    this->SetLastError(msg.str());
    return false;
  }
  image->GetOrigin(input.origin);
  image->GetSpacing(input.spacing);
  for (int a = 0; a < 3; ++a)
  {
    input.origin[a] += extent[2 * a] * input.spacing[a];
    if (cellFlag)
    {
      // Cell data: values at cell centres, one fewer per axis.
      dims[a] = std::max(1, dims[a] - 1);
      input.origin[a] += 0.5 * input.spacing[a];
    }
  }
  const vtkIdType n = static_cast<vtkIdType>(dims[0]) * dims[1] * dims[2];
  if (scalars->GetNumberOfTuples() != n)
  {
    std::ostringstream msg;
    msg << "vtkAmbientFieldVolumeMapper: scalars have " << scalars->GetNumberOfTuples()
        << " tuples; the extent needs " << n;
    this->SetLastError(msg.str());
    return false;
  }
  input.image = image;
  input.scalars = scalars;
  return true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::ConvertScalars(const ScalarInput& input)
{
  // Scalars as float, refreshed when the array or the image changes.
  Internals& in = *this->Internal;
  const vtkIdType n = static_cast<vtkIdType>(input.dims[0]) * input.dims[1] * input.dims[2];
  const vtkMTimeType scalarsTime = std::max(input.scalars->GetMTime(), input.image->GetMTime());
  if (in.scalarsImage != input.image || in.scalarsArray != input.scalars || in.scalarsTime != scalarsTime ||
    in.scalars.size() != static_cast<std::size_t>(n))
  {
    in.scalars.resize(static_cast<std::size_t>(n));
    scalarsToFloat(input.scalars, n, in.scalars.data());
    in.scalarsImage = input.image;
    in.scalarsArray = input.scalars;
    in.scalarsTime = scalarsTime;
    ++in.scalarsVersion;
  }
  shadowless::VolumeView& view = in.view;
  view.data = in.scalars.data();
  view.type = shadowless::ScalarType::Float32;
  view.dims = { input.dims[0], input.dims[1], input.dims[2] };
  view.spacing = glm::dvec3(input.spacing[0], input.spacing[1], input.spacing[2]);
  view.origin = glm::dvec3(input.origin[0], input.origin[1], input.origin[2]);
  try
  {
    view.validate();
  }
  catch (const std::exception& e)
  {
    this->SetLastError(std::string("vtkAmbientFieldVolumeMapper: ") + e.what());
    return false;
  }
  return true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::UpdateTables(vtkVolume* vol, vtkDataArray* scalars)
{
  // Transfer-function tables over the finite data range, as vtkGPUVolumeRayCastMapper.
  Internals& in = *this->Internal;
  vtkVolumeProperty* prop = vol->GetProperty();
  if (!prop)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper: the volume has no vtkVolumeProperty");
    return false;
  }
  double range[2];
  scalars->GetFiniteRange(range, 0);
  if (!(std::isfinite(range[0]) && std::isfinite(range[1])) || range[0] > range[1])
  {
    range[0] = range[1] = 0.0; // no finite value: everything is transparent
  }
  vtkPiecewiseFunction* opacity = prop->GetScalarOpacity(0);
  vtkColorTransferFunction* color = prop->GetColorChannels(0) == 3 ? prop->GetRGBTransferFunction(0) : nullptr;
  vtkPiecewiseFunction* gray = color ? nullptr : prop->GetGrayTransferFunction(0);
  vtkMTimeType tableTime = std::max(prop->GetMTime(), opacity->GetMTime());
  tableTime = std::max(tableTime, color ? color->GetMTime() : gray->GetMTime());
  if (in.tableProperty != prop || in.tableTime != tableTime || in.tableRange[0] != range[0] ||
    in.tableRange[1] != range[1] || in.tableVersion == 0)
  {
    try
    {
      in.table = sampleTransferFunctions(prop, opacity, color, gray, range);
    }
    catch (const std::exception& e)
    {
      this->SetLastError(std::string("vtkAmbientFieldVolumeMapper: ") + e.what());
      return false;
    }
    in.tableProperty = prop;
    in.tableTime = tableTime;
    in.tableRange[0] = range[0];
    in.tableRange[1] = range[1];
    ++in.tableVersion;
  }
  const double sd = shadowless::resolveSampleDistance(in.view, this->SampleDistance);
  if (in.stepOpacityDistance != sd || in.stepOpacityTableVersion != in.tableVersion)
  {
    in.stepOpacity = in.table.correctedOpacityTable(sd);
    in.stepOpacityDistance = sd;
    in.stepOpacityTableVersion = in.tableVersion;
  }
  return true;
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::DescribeView(vtkVolume* vol, bool usesField, PreparedView& out)
{
  const Internals& in = *this->Internal;
  for (int a = 0; a < 3; ++a)
  {
    out.Dims[a] = in.view.dims[a];
    out.Origin[a] = in.view.origin[a];
    out.Spacing[a] = in.view.spacing[a];
  }
  out.Scalars = in.scalars.data();
  out.ScalarsVersion = in.scalarsVersion;
  const double sd = in.stepOpacityDistance;
  out.ScalarRange[0] = in.table.rangeMin();
  out.ScalarRange[1] = in.table.rangeMax();
  out.TableWidth = in.table.width();
  out.StepOpacity = in.stepOpacity.data();
  out.Color = in.table.colorTable().data();
  out.TableVersion = in.tableVersion * 1000003ul + static_cast<unsigned long>(sd * 1e6);
  out.LinearInterpolation = vol->GetProperty()->GetInterpolationType() == VTK_LINEAR_INTERPOLATION;
  // While an asynchronous precompute runs: the previous field if it belongs to the same
  // data and grid (stale light, same geometry), else no ambient term yet.
  out.UsesField = usesField && in.hasField && in.key.sameDataAndGrid(this->CurrentFieldKey());
  out.Field = out.UsesField ? in.fieldValues.data() : nullptr;
  out.FieldVersion = in.fieldVersion;
  const shadowless::FieldGrid& g = in.field.grid();
  for (int a = 0; a < 3; ++a)
  {
    out.FieldDims[a] = out.UsesField ? g.dims[a] : 1;
    out.FieldOrigin[a] = g.origin[a];
    out.FieldSpacing[a] = g.spacing[a];
  }
  out.SampleDistance = sd;
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::DirectionMatrix(vtkVolume* vol, vtkImageData* image, PreparedView& out)
{
  // Dataset (unrotated: origin + spacing * index) -> world: volume matrix x direction,
  // the direction rotating about the first value's position.
  const double* origin = out.Origin;
  const double* dir = image->GetDirectionMatrix()->GetData();
  vtkNew<vtkMatrix4x4> rot;
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      rot->SetElement(r, c, dir[3 * r + c]);
    }
    double t = origin[r];
    for (int c = 0; c < 3; ++c)
    {
      t -= dir[3 * r + c] * origin[c];
    }
    rot->SetElement(r, 3, t);
  }
  vtkNew<vtkMatrix4x4> d2w;
  vtkMatrix4x4::Multiply4x4(vol->GetMatrix(), rot, d2w);
  std::copy(d2w->GetData(), d2w->GetData() + 16, out.DataToWorld);
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::ClipPlanesInData(PreparedView& out)
{
  // Clipping planes, world -> dataset: plane_d = DataToWorld^T plane_w.
  // PreparedView (public header, no core include) holds the planes in a fixed array.
  static_assert(sizeof(out.ClipPlanes) / sizeof(out.ClipPlanes[0]) == shadowless::MaxClipPlanes,
    "PreparedView::ClipPlanes holds MaxClipPlanes planes");
  out.NumberOfClipPlanes = 0;
  vtkPlaneCollection* planes = this->GetClippingPlanes();
  if (!planes)
  {
    return;
  }
  vtkCollectionSimpleIterator it;
  planes->InitTraversal(it);
  while (vtkPlane* plane = planes->GetNextPlane(it))
  {
    if (out.NumberOfClipPlanes == shadowless::MaxClipPlanes)
    {
      this->SetLastError("vtkAmbientFieldVolumeMapper: more than " + std::to_string(shadowless::MaxClipPlanes) +
        " clipping planes; the rest are ignored");
      break;
    }
    double n[3], o[3];
    plane->GetNormal(n);
    plane->GetOrigin(o);
    const double pw[4] = { n[0], n[1], n[2], -(n[0] * o[0] + n[1] * o[1] + n[2] * o[2]) };
    double* pd = out.ClipPlanes[out.NumberOfClipPlanes++];
    for (int c = 0; c < 4; ++c)
    {
      pd[c] = 0.0;
      for (int r = 0; r < 4; ++r)
      {
        pd[c] += out.DataToWorld[4 * r + c] * pw[r];
      }
    }
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::UpdateOccupancy(PreparedView& out)
{
  // Occupancy of blocks (exact empty-space skipping): the core's, shared with the GL host.
  Internals& in = *this->Internal;
  constexpr int B = shadowless::DefaultOccupancyBlockSize;
  if (in.occupancyScalars != in.scalarsVersion || in.occupancyTable != in.tableVersion)
  {
    const shadowless::OccupancyGrid grid = shadowless::computeOccupancy(in.view, in.table, B);
    for (int a = 0; a < 3; ++a)
    {
      in.blockDims[a] = grid.dims[a];
    }
    in.occupancy.assign(grid.occupied.begin(), grid.occupied.end());
    in.occupancyScalars = in.scalarsVersion;
    in.occupancyTable = in.tableVersion;
    ++in.occupancyVersion;
  }
  out.BlockSize = B;
  for (int a = 0; a < 3; ++a)
  {
    out.BlockDims[a] = in.blockDims[a];
  }
  out.Occupancy = in.occupancy.data();
  out.OccupancyVersion = in.occupancyVersion;
}

//------------------------------------------------------------------------------
vtkAmbientFieldVolumeMapper::FieldKey vtkAmbientFieldVolumeMapper::CurrentFieldKey()
{
  const Internals& in = *this->Internal;
  FieldKey k;
  k.image = in.scalarsImage;
  k.array = in.scalarsArray;
  k.dataTime = in.scalarsTime;
  k.opacityHash = in.table.opacityHash();
  k.parameters = fieldParameterValues(this);
  return k;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::FieldNeedsUpdate(vtkVolume* vol)
{
  ScalarInput input;
  if (!this->PrepareFieldInputs(vol, input))
  {
    return true;
  }
  const Internals& in = *this->Internal;
  return !(in.hasField && this->CurrentFieldKey() == in.key);
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::PrepareForRender(vtkVolume* vol)
{
  PreparedView view;
  return this->PrepareInput(vol, view);
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::UpdateField(vtkVolume* vol)
{
  this->Internal->lastError.clear();
  ScalarInput input;
  return this->PrepareFieldInputs(vol, input) && this->RefreshField();
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::RefreshField()
{
  Internals& in = *this->Internal;
  const FieldKey key = this->CurrentFieldKey();
  if (in.hasField && key == in.key) // what FieldNeedsUpdate() says, without a second key
  {
    this->CancelPrecompute(); // a pending field for a state that is no longer wanted
    return true;
  }
  if (in.hasFailedKey && in.failedKey == key)
  {
    in.lastError = in.failedError; // aborted or failed for this very state (logged then)
    return false;
  }
  if (this->AsynchronousPrecompute && in.interactor)
  {
    this->StartPrecomputeJob(key);
    return true; // renders meanwhile with what there is
  }
  return this->ComputeFieldNow(key);
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::StartPrecomputeJob(const FieldKey& key)
{
  Internals& in = *this->Internal;
  if (in.job && in.job->key == key)
  {
    return; // already computing this field
  }
  this->CancelPrecompute(); // an older change's field: the latest wins
  this->AbortExecute = 0;   // an abort counts from the start of this precompute
  auto job = std::make_unique<Internals::Job>();
  job->key = key;
  job->scalars = in.scalars;
  job->view = in.view;
  job->view.data = job->scalars.data();
  job->table = in.table;
  Internals::Job* j = job.get();
  shadowless::AmbientFieldParams p = fieldParams(this);
  if (this->NumberOfThreads == 0)
  {
    // Leave one core to the thread that keeps drawing (and to a software rasteriser).
    const unsigned hw = std::thread::hardware_concurrency();
    p.threads = hw > 1 ? static_cast<int>(hw) - 1 : 1;
  }
  p.progress = [j](double f)
  {
    j->progress = f;
    return !j->cancel.load();
  };
  job->result =
    std::async(std::launch::async, [j, p]() { return shadowless::computeAmbientField(j->view, j->table, p); });
  in.job = std::move(job);
  this->InvokeEvent(vtkCommand::StartEvent, nullptr);
  if (!in.timerInteractor)
  {
    // The event loop's thread polls the worker (every 100 ms) and re-renders.
    vtkRenderWindowInteractor* iren = in.interactor;
    in.timerObserver =
      iren->AddObserver(vtkCommand::TimerEvent, this, &vtkAmbientFieldVolumeMapper::OnPrecomputeTimer);
    in.timerId = iren->CreateRepeatingTimer(100);
    in.timerInteractor = iren;
  }
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::ComputeFieldNow(const FieldKey& key)
{
  Internals& in = *this->Internal;
  shadowless::AmbientFieldParams p = fieldParams(this);
  this->AbortExecute = 0;
  p.progress = [this](double f)
  {
    this->UpdateProgress(f); // observers may SetAbortExecute(1)
    return !this->AbortExecute;
  };
  std::string error;
  try
  {
    this->InvokeEvent(vtkCommand::StartEvent, nullptr);
    in.field = shadowless::computeAmbientField(in.view, in.table, p);
  }
  catch (const shadowless::Cancelled&)
  {
    this->AbortExecute = 0;
    error = AbortedText;
  }
  catch (const std::exception& e)
  {
    error = std::string("vtkAmbientFieldVolumeMapper: ") + e.what();
  }
  if (!error.empty())
  {
    in.hasField = false;
    in.fail(key, error);
    this->SetLastError(error);
    return false;
  }
  in.hasFailedKey = false;
  in.storeKey = key;
  this->StoreComputedField();
  this->InvokeEvent(vtkCommand::EndEvent, nullptr); // after the count and times are updated
  return true;
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::StoreComputedField()
{
  Internals& in = *this->Internal;
  in.fieldValues = in.field.toFloat32();
  for (int a = 0; a < 3; ++a)
  {
    this->FieldDimensions[a] = in.field.grid().dims[a];
    this->FieldSpacing[a] = in.field.grid().spacing[a];
  }
  in.hasField = true;
  in.key = in.storeKey;
  ++in.fieldVersion;
  ++this->PrecomputeCount;
  this->LastPrecomputeSeconds = in.field.seconds;
  this->FieldMemoryBytes = static_cast<vtkIdType>(in.field.bytes());
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::SetMemoryLimitGiB(double value)
{
  const double v = std::min(std::max(value, lim::MemoryLimitGiBMin), lim::MemoryLimitGiBMax);
  if (this->MemoryLimitGiB != v)
  {
    this->MemoryLimitGiB = v;
    this->Internal->hasFailedKey = false; // a precompute refused under the old limit may fit now
    this->Modified();
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::SetPrecomputeInteractor(vtkRenderWindowInteractor* interactor)
{
  this->Internal->interactor = interactor;
  this->Internal->interactorGiven = true;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::IsPrecomputePending()
{
  return this->Internal->job != nullptr;
}

//------------------------------------------------------------------------------
double vtkAmbientFieldVolumeMapper::GetPrecomputeProgress()
{
  return this->Internal->job ? this->Internal->job->progress.load() : 1.0;
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::PollPrecompute()
{
  Internals& in = *this->Internal;
  if (!in.job ||
    in.job->result.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
  {
    return false;
  }
  return this->WaitForPrecompute();
}

//------------------------------------------------------------------------------
bool vtkAmbientFieldVolumeMapper::WaitForPrecompute()
{
  Internals& in = *this->Internal;
  if (!in.job)
  {
    return true;
  }
  std::unique_ptr<Internals::Job> job = std::move(in.job);
  try
  {
    in.field = job->result.get();
  }
  catch (const shadowless::Cancelled&)
  {
    // Only an abort cancels a job that is then taken (OnPrecomputeTimer); CancelPrecompute()
    // drops its job. An abort stays one for this state, as in the synchronous path.
    this->AbortExecute = 0;
    in.fail(job->key, AbortedText);
    this->SetLastError(in.failedError);
    return false;
  }
  catch (const std::exception& e)
  {
    in.fail(job->key, std::string("vtkAmbientFieldVolumeMapper: ") + e.what());
    this->SetLastError(in.failedError);
    return false;
  }
  in.hasFailedKey = false;
  in.storeKey = job->key;
  this->StoreComputedField();
  this->InvokeEvent(vtkCommand::EndEvent, nullptr);
  return true;
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::CancelPrecompute()
{
  Internals& in = *this->Internal;
  if (!in.job)
  {
    return;
  }
  in.job->cancel = true;
  in.job->result.wait(); // one slice of the sweep at most
  in.job.reset();
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::WatchPrecompute(vtkRenderer* ren)
{
  Internals& in = *this->Internal;
  vtkRenderWindow* window = ren ? ren->GetRenderWindow() : nullptr;
  if (!in.interactorGiven && window && window->GetInteractor())
  {
    in.interactor = window->GetInteractor();
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::OnPrecomputeTimer(vtkObject*, unsigned long, void* data)
{
  Internals& in = *this->Internal;
  if (!data || *static_cast<int*>(data) != in.timerId)
  {
    return; // another timer of this interactor
  }
  if (!in.job)
  {
    this->StopPrecomputeTimer();
    return;
  }
  this->UpdateProgress(in.job->progress.load()); // on the event loop's thread
  if (this->AbortExecute && in.job) // the observer may have cancelled the job itself
  {
    in.job->cancel = true; // an observer aborted it: the worker stops at its next slice
  }
  if (this->PollPrecompute() || !in.job)
  {
    vtkRenderWindowInteractor* iren = in.timerInteractor;
    this->StopPrecomputeTimer();
    if (iren)
    {
      iren->Render(); // RenderEvent too: ParaView renders its view through it
    }
  }
}

//------------------------------------------------------------------------------
void vtkAmbientFieldVolumeMapper::StopPrecomputeTimer()
{
  Internals& in = *this->Internal;
  if (in.timerInteractor)
  {
    if (in.timerId >= 0)
    {
      in.timerInteractor->DestroyTimer(in.timerId);
    }
    in.timerInteractor->RemoveObserver(in.timerObserver);
  }
  in.timerInteractor = nullptr;
  in.timerId = -1;
  in.timerObserver = 0;
}

bool vtkAmbientFieldVolumeMapper::RenderCPU(
  vtkRenderer* ren, vtkVolume* vol, float* rgba, int width, int height, const float* depth)
{
  PreparedView v;
  if (!ren || !rgba || width < 1 || height < 1)
  {
    this->SetLastError("vtkAmbientFieldVolumeMapper::RenderCPU: needs a renderer and an image buffer");
    return false;
  }
  if (!this->PrepareInput(vol, v))
  {
    return false;
  }
  Internals& in = *this->Internal;
  shadowless::Camera cam;
  vtkMatrix4x4* w2n =
    ren->GetActiveCamera()->GetCompositeProjectionTransformMatrix(static_cast<double>(width) / height, -1, 1);
  cam.useWorldToNdc = true;
  cam.worldToNdc = shadowless::matrixFromRowMajor(w2n->GetData());
  shadowless::RenderParams rp;
  rp.width = width;
  rp.height = height;
  rp.dim1 = this->Dim1;
  rp.dim2 = this->Dim2;
  rp.exposure = this->Exposure;
  rp.sampleDistance = v.SampleDistance;
  rp.earlyTermination = this->EarlyTerminationThreshold;
  rp.mode = static_cast<shadowless::ShadingMode>(this->ShadingMode);
  rp.interpolation = static_cast<shadowless::AmbientInterpolation>(this->AmbientInterpolation);
  rp.linearScalars = v.LinearInterpolation;
  rp.threads = this->NumberOfThreads;
  rp.worldToData = glm::inverse(shadowless::matrixFromRowMajor(v.DataToWorld));
  if (depth)
  {
    rp.depth.assign(depth, depth + static_cast<std::size_t>(width) * height);
  }
  for (int i = 0; i < v.NumberOfClipPlanes; ++i)
  {
    rp.clipPlanes.emplace_back(v.ClipPlanes[i][0], v.ClipPlanes[i][1], v.ClipPlanes[i][2], v.ClipPlanes[i][3]);
  }
  try
  {
    const shadowless::Image img =
      shadowless::renderFusion(in.view, in.table, v.UsesField ? &in.field : nullptr, cam, rp);
    std::copy(img.rgba.begin(), img.rgba.end(), rgba);
  }
  catch (const std::exception& e)
  {
    this->SetLastError(std::string("vtkAmbientFieldVolumeMapper: ") + e.what());
    return false;
  }
  return true;
}

double* vtkAmbientFieldVolumeMapper::GetBounds()
{
  this->Superclass::GetBounds(); // the input's point bounds, into this->Bounds
  vtkImageData* image = vtkImageData::SafeDownCast(this->GetDataSetInput());
  if (!image || !vtkMath::AreBoundsInitialized(this->Bounds))
  {
    return this->Bounds;
  }
  int extent[6];
  image->GetExtent(extent);
  const double* spacing = image->GetSpacing();
  const double* dir = image->GetDirectionMatrix()->GetData();
  for (int a = 0; a < 3; ++a)
  {
    if (extent[2 * a] != extent[2 * a + 1])
    {
      continue;
    }
    // Half a spacing either side along the image's axis a, in world axes.
    for (int r = 0; r < 3; ++r)
    {
      const double pad = 0.5 * std::abs(spacing[a] * dir[3 * r + a]);
      this->Bounds[2 * r] -= pad;
      this->Bounds[2 * r + 1] += pad;
    }
  }
  return this->Bounds;
}

void vtkAmbientFieldVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfLights: " << this->NumberOfLights << "\n";
  os << indent << "LightSet: " << (this->LightSet == ANTIPODAL ? "Antipodal" : "Fibonacci") << "\n";
  os << indent << "DiscRadiusScale: " << this->DiscRadiusScale << "\n";
  os << indent << "F0: " << this->F0 << "\n";
  os << indent << "Epsilon: " << this->Epsilon << "\n";
  os << indent << "SpawnEpsilon: " << this->SpawnEpsilon << "\n";
  os << indent << "ReflectionGenerations: " << this->ReflectionGenerations << "\n";
  os << indent << "FieldResolutionScale: " << this->FieldResolutionScale << "\n";
  os << indent << "FieldPrecision: " << (this->FieldPrecision == FLOAT32 ? "Float32" : "Float16") << "\n";
  os << indent << "AmbientInterpolation: " << this->AmbientInterpolation << "\n";
  os << indent << "Dim1: " << this->Dim1 << "\n";
  os << indent << "Dim2: " << this->Dim2 << "\n";
  os << indent << "Exposure: " << this->Exposure << "\n";
  os << indent << "QualityPreset: " << this->QualityPreset << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "EarlyTerminationThreshold: " << this->EarlyTerminationThreshold << "\n";
  os << indent << "ShadingMode: " << this->ShadingMode << "\n";
  os << indent << "AsynchronousPrecompute: " << this->AsynchronousPrecompute
     << (this->Internal->job ? " (a precompute is pending)" : "") << "\n";
  os << indent << "RenderBackend: " << (this->RenderBackend == GPU ? "GPU" : "CPU") << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "MemoryLimitGiB: " << this->MemoryLimitGiB << (this->MemoryLimitGiB > 0 ? "" : " (automatic)")
     << "\n";
  os << indent << "LastPrecomputeSeconds: " << this->LastPrecomputeSeconds << "\n";
  os << indent << "FieldMemoryBytes: " << this->FieldMemoryBytes << "\n";
  os << indent << "PrecomputeCount: " << this->PrecomputeCount << "\n";
}
