// Shadowless core fuzzing: the random case generator (docs/reliability.md, "Fuzzing").

#include "FuzzCase.h"

#include "shadowless/Limits.h"

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <type_traits>

using namespace shadowless;

namespace shadowless_fuzz
{
std::uint64_t Rng::next()
{
  std::uint64_t z = (this->State += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double Rng::uniform()
{
  return static_cast<double>(this->next() >> 11) * 0x1.0p-53;
}

double Rng::uniform(double lo, double hi)
{
  return lo + (hi - lo) * this->uniform();
}

double Rng::logUniform(double lo, double hi)
{
  return std::exp(this->uniform(std::log(lo), std::log(hi)));
}

int Rng::integer(int lo, int hi)
{
  const std::uint64_t span = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi) - lo) + 1;
  return static_cast<int>(lo + static_cast<std::int64_t>(this->next() % span));
}

const Profile& ciProfile()
{
  // Antipodal rigs above 32 lights take 1 ms to 0.7 s each to relax (LightRig.cpp), and
  // the reflection pass grows with lights x generations (docs/reliability.md).
  static const Profile p{ "ci", 4096.0, 65536.0, 32, 65536.0, 16, 2, 1e-3, 1e-4 };
  return p;
}

const Profile& fullProfile()
{
  static const Profile p{ "full", 32768.0, 16777216.0, limits::NumberOfLightsMax, 1048576.0,
    limits::NumberOfLightsMax, limits::ReflectionGenerationsMax, limits::SpawnEpsilonMin,
    limits::EpsilonMin };
  return p;
}

namespace
{
template <typename T>
T pick(Rng& rng, std::initializer_list<T> items)
{
  return items.begin()[rng.integer(0, static_cast<int>(items.size()) - 1)];
}

// ---- the volume --------------------------------------------------------------------

// A value in [0, 1] at the normalised point u of the named pattern.
double patternValue(const std::string& pattern, const glm::dvec3& u, const double shape[4], Rng& rng)
{
  if (pattern == "noise")
  {
    return rng.uniform();
  }
  if (pattern == "ball")
  {
    const double r = glm::length(u - glm::dvec3(0.5));
    return 0.5 * (1.0 - std::tanh((r - shape[0]) / (0.02 + shape[1] * 0.2)));
  }
  if (pattern == "slab")
  {
    return u[static_cast<int>(shape[2])] > shape[0] ? 1.0 : 0.0;
  }
  if (pattern == "ramp")
  {
    return u[static_cast<int>(shape[2])];
  }
  return shape[3]; // constant
}

// The value range the scalars span: all of an integer type, part of it, or a float range
// over many magnitudes.
template <typename T>
void valueRange(Rng& rng, double& lo, double& hi)
{
  if constexpr (std::is_integral_v<T>)
  {
    const double tmin = static_cast<double>(std::numeric_limits<T>::lowest());
    const double tmax = static_cast<double>(std::numeric_limits<T>::max());
    if (rng.chance(0.25))
    {
      lo = tmin;
      hi = tmax;
      return;
    }
    lo = std::floor(rng.uniform(tmin, tmax));
    hi = std::min(tmax, lo + std::floor(rng.logUniform(1.0, tmax - tmin + 1.0)));
  }
  else
  {
    const double m = rng.logUniform(1e-3, 1e6);
    lo = -m * rng.uniform();
    hi = m * rng.uniform();
  }
}

template <typename T>
void fillScalars(FuzzVolume& v, Rng& rng)
{
  const auto& d = v.view.dims;
  const std::size_t n = v.view.pointCount();
  v.storage.assign((n * sizeof(T) + 7) / 8, 0);
  T* out = reinterpret_cast<T*>(v.storage.data());
  double lo, hi;
  valueRange<T>(rng, lo, hi);
  v.pattern = pick<const char*>(rng, { "noise", "ball", "slab", "ramp", "constant" });
  const double shape[4] = { rng.uniform(0.05, 0.6), rng.uniform(), static_cast<double>(rng.integer(0, 2)),
    rng.uniform() };
  v.nonFiniteFraction = std::is_floating_point_v<T> ? pick(rng, { 0.0, 0.0, 0.0, 0.02, 0.3, 1.0 }) : 0.0;
  const T specials[3] = { std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(),
    -std::numeric_limits<T>::infinity() };
  std::size_t p = 0;
  for (int k = 0; k < d[2]; ++k)
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i, ++p)
      {
        auto coord = [](int x, int nx) { return nx > 1 ? static_cast<double>(x) / (nx - 1) : 0.5; };
        const glm::dvec3 u(coord(i, d[0]), coord(j, d[1]), coord(k, d[2]));
        const double x = lo + (hi - lo) * patternValue(v.pattern, u, shape, rng);
        out[p] = static_cast<T>(std::is_integral_v<T> ? std::round(std::clamp(x, lo, hi)) : x);
        if (v.nonFiniteFraction > 0.0 && rng.chance(v.nonFiniteFraction))
        {
          out[p] = specials[rng.integer(0, 2)];
        }
      }
  v.view.data = v.storage.data();
}

// Shrink the longest axis until the full-resolution field grid fits the profile: a spacing
// ratio of 1000 over 16 points would otherwise ask for 16,000 cells along one axis. The
// longest axis never sets the field cell size h while the grid exceeds 16^3 cells, and it
// stops at the thinnest spacing, so the spacing ratio never grows.
void capFieldCells(VolumeView& view, double maxCells)
{
  const double thinnest = std::min({ view.spacing.x, view.spacing.y, view.spacing.z });
  for (int guard = 0; guard < 64; ++guard)
  {
    if (static_cast<double>(FieldGrid::forVolume(view, 1).cellCount()) <= maxCells)
    {
      return;
    }
    int longest = 0;
    for (int a = 1; a < 3; ++a)
    {
      if (view.dims[a] * view.spacing[a] > view.dims[longest] * view.spacing[longest])
      {
        longest = a;
      }
    }
    view.spacing[longest] = std::max(thinnest, 0.5 * view.spacing[longest]);
  }
}

FuzzVolume makeVolume(Rng& rng, const Profile& profile)
{
  FuzzVolume v;
  v.view.type = static_cast<ScalarType>(rng.integer(0, 5));
  for (int a = 0; a < 3; ++a)
  {
    v.view.dims[a] = rng.chance(0.2) ? 1 : rng.integer(1, 16);
  }
  // Spacing ratios between axes up to the API's limit (1000), over three decades of
  // absolute scale (the opacity unit distance spans six more).
  const double base = rng.logUniform(1e-2, 10.0);
  const bool isotropic = rng.chance(0.3);
  for (int a = 0; a < 3; ++a)
  {
    v.view.spacing[a] = isotropic ? base : base * rng.logUniform(1.0, limits::SpacingRatioMax);
    v.view.origin[a] = rng.chance(0.5) ? 0.0 : rng.uniform(-1000.0, 1000.0);
  }
  capFieldCells(v.view, profile.maxFieldCells);
  dispatchScalars(v.view,
    [&](const auto* typed)
    {
      fillScalars<std::decay_t<decltype(*typed)>>(v, rng);
      return 0;
    });
  return v;
}

// ---- the transfer function -----------------------------------------------------------

// Opacity nodes over (and beyond) the data range [r0, r0 + span], including the
// degenerate functions: empty, one node, all zero, opaque everywhere, duplicate x.
std::vector<OpacityPoint> makeOpacity(Rng& rng, double r0, double span, std::string& kind)
{
  kind = pick<const char*>(rng, { "ramp", "ramp", "ramp", "one-point", "zero", "opaque", "duplicate-x", "empty" });
  auto x = [&] { return r0 + span * rng.uniform(-0.2, 1.2); };
  std::vector<OpacityPoint> pts;
  if (kind == "one-point")
  {
    pts.push_back({ x(), rng.uniform() });
  }
  else if (kind == "zero" || kind == "opaque")
  {
    const double a = kind == "zero" ? 0.0 : 1.0;
    for (int i = rng.integer(1, 3); i > 0; --i)
    {
      pts.push_back({ x(), a });
    }
  }
  else if (kind == "duplicate-x")
  {
    const double at = x();
    pts = { { x(), rng.uniform() }, { at, rng.uniform() }, { at, rng.uniform() }, { at, rng.uniform() } };
  }
  else if (kind == "ramp")
  {
    for (int i = rng.integer(2, 6); i > 0; --i)
    {
      pts.push_back({ x(), rng.chance(0.2) ? pick(rng, { 0.0, 1.0 }) : rng.uniform() });
    }
  }
  return pts;
}

void makeTransferFunction(Rng& rng, FuzzCase& c)
{
  const auto range = c.volume.view.finiteRange();
  const double span = range[1] > range[0] ? range[1] - range[0] : std::max(1.0, std::abs(range[0]));
  c.tf.opacity = makeOpacity(rng, range[0], span, c.tfKind);
  for (int i = rng.integer(0, 4); i > 0; --i)
  {
    c.tf.color.push_back({ range[0] + span * rng.uniform(-0.2, 1.2), rng.uniform(), rng.uniform(), rng.uniform() });
  }
  c.tf.unitDistance = rng.logUniform(1e-3, 1e3);
  // Mostly the data range (what the mapper uses); sometimes any range, either way round.
  c.tableRange[0] = range[0];
  c.tableRange[1] = range[1];
  if (rng.chance(0.2))
  {
    c.tableRange[0] = range[0] + span * rng.uniform(-1.0, 2.0);
    c.tableRange[1] = range[0] + span * rng.uniform(-1.0, 2.0);
  }
  c.tableWidth = rng.chance(0.7) ? 0 : rng.integer(2, 4096);
}

// ---- the field parameters ----------------------------------------------------------

void makeFieldParams(Rng& rng, const Profile& profile, FuzzCase& c)
{
  AmbientFieldParams& p = c.field;
  p.lightSet = rng.chance(0.5) ? LightSet::Antipodal : LightSet::Fibonacci;
  p.numberOfLights = static_cast<int>(std::lround(rng.logUniform(limits::NumberOfLightsMin, limits::NumberOfLightsMax)));
  p.discRadiusScale = rng.chance(0.3) ? limits::DiscRadiusScaleDefault
                                      : rng.logUniform(limits::DiscRadiusScaleMin, limits::DiscRadiusScaleMax);
  p.f0 = rng.chance(0.6) ? 0.0 : (rng.chance(0.1) ? limits::F0Max : rng.uniform(limits::F0Min, limits::F0Max));
  p.epsilon = rng.logUniform(limits::EpsilonMin, limits::EpsilonMax);
  p.spawnEpsilon = rng.logUniform(limits::SpawnEpsilonMin, limits::SpawnEpsilonMax);
  p.reflectionGenerations = rng.integer(limits::ReflectionGenerationsMin, limits::ReflectionGenerationsMax);
  p.resolutionDivisor = pick(rng, { 1, 2, 4 });
  p.precision = rng.chance(0.5) ? FieldPrecision::Float16 : FieldPrecision::Float32;
  p.energyAudit = true;

  // The profile's cost caps (docs/reliability.md, "Fuzzing").
  const double cells = static_cast<double>(FieldGrid::forVolume(c.volume.view, p.resolutionDivisor).cellCount());
  while (p.numberOfLights > 1 &&
    (p.numberOfLights * cells > profile.maxSweepWork ||
      (p.lightSet == LightSet::Antipodal && p.numberOfLights > profile.maxAntipodalLights)))
  {
    p.numberOfLights /= 2;
  }
  if (p.f0 > 0.0)
  {
    p.numberOfLights = std::min(p.numberOfLights, profile.reflectionLights);
    p.reflectionGenerations = std::min(p.reflectionGenerations, profile.reflectionGenerations);
    p.spawnEpsilon = std::max(p.spawnEpsilon, profile.reflectionSpawnEpsilonMin);
    p.epsilon = std::max(p.epsilon, profile.reflectionEpsilonMin);
  }
}

// ---- the render ----------------------------------------------------------------------

Camera makeCamera(Rng& rng, const Box& box)
{
  Camera cam = Camera::framing(box, rng.uniform(0.0, 360.0), rng.uniform(-90.0, 90.0), rng.uniform(1.0, 120.0));
  if (rng.chance(0.3))
  {
    cam.parallel = true;
    cam.parallelScale = box.radius() * rng.logUniform(0.1, 4.0);
  }
  if (rng.chance(0.1))
  {
    // Inside the volume, looking out.
    const glm::dvec3 offset(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
    cam.position = box.center() + 0.3 * box.size() * offset;
  }
  return cam;
}

void makeClipping(Rng& rng, const Box& box, RenderParams& r)
{
  if (rng.chance(0.2))
  {
    for (int i = rng.integer(1, 2); i > 0; --i)
    {
      glm::dvec3 n(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
      n = glm::length(n) > 1e-6 ? glm::normalize(n) : glm::dvec3(0, 0, 1);
      const glm::dvec3 at = box.min + box.size() * glm::dvec3(rng.uniform(), rng.uniform(), rng.uniform());
      r.clipPlanes.emplace_back(n, -glm::dot(n, at));
    }
  }
  if (rng.chance(0.15))
  {
    r.depth.resize(static_cast<std::size_t>(r.width) * r.height);
    for (float& d : r.depth)
    {
      d = rng.chance(0.5) ? 1.0f : static_cast<float>(rng.uniform());
    }
  }
  if (rng.chance(0.15))
  {
    const glm::dvec3 t(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
    r.worldToData = glm::scale(glm::translate(glm::dmat4(1.0), t * box.radius()), glm::dvec3(rng.logUniform(0.5, 2.0)));
  }
}

void makeRender(Rng& rng, const Profile& profile, FuzzCase& c)
{
  RenderParams& r = c.render;
  const Box box = c.volume.view.pointBox();
  r.width = rng.integer(1, 16);
  r.height = rng.integer(1, 16);
  r.mode = static_cast<ShadingMode>(rng.integer(0, 3));
  r.interpolation = static_cast<AmbientInterpolation>(rng.integer(0, 2));
  r.linearScalars = rng.chance(0.5);
  r.dim1 = rng.chance(0.3) ? limits::Dim1Default : rng.uniform(limits::DimMin, limits::DimMax);
  r.dim2 = rng.chance(0.3) ? limits::Dim2Default : rng.uniform(limits::DimMin, limits::DimMax);
  r.earlyTermination = rng.uniform(limits::EarlyTerminationThresholdMin, limits::EarlyTerminationThresholdMax);
  r.background = glm::dvec3(rng.uniform(), rng.uniform(), rng.uniform());
  const double diameter = 2.0 * box.radius();
  r.sampleDistance = rng.chance(0.5) ? 0.0 : std::min(limits::SampleDistanceMax, diameter * rng.logUniform(1e-3, 1.0));
  // Pixels x samples per ray within the profile's budget.
  const double samples = r.width * r.height * diameter / resolveSampleDistance(c.volume.view, r.sampleDistance);
  if (samples > profile.maxRenderSamples)
  {
    r.sampleDistance = std::min(limits::SampleDistanceMax, r.width * r.height * diameter / profile.maxRenderSamples);
  }
  c.camera = makeCamera(rng, box);
  makeClipping(rng, box, r);
}
} // namespace

FuzzCase generateCase(std::uint64_t seed, long index, const Profile& profile)
{
  // One independent stream per case: the case does not depend on the cases before it.
  Rng mix(seed ^ (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(index + 1)));
  Rng rng(mix.next());
  FuzzCase c;
  c.seed = seed;
  c.index = index;
  c.volume = makeVolume(rng, profile);
  makeTransferFunction(rng, c);
  makeFieldParams(rng, profile, c);
  makeRender(rng, profile, c);
  return c;
}

std::string FuzzCase::describe() const
{
  const VolumeView& v = this->volume.view;
  const AmbientFieldParams& p = this->field;
  const RenderParams& r = this->render;
  const FieldGrid g = FieldGrid::forVolume(v, p.resolutionDivisor);
  std::ostringstream s;
  s.precision(6);
  s << "volume " << scalarTypeName(v.type) << " " << v.dims[0] << "x" << v.dims[1] << "x" << v.dims[2]
    << " spacing (" << v.spacing.x << ", " << v.spacing.y << ", " << v.spacing.z << ") origin (" << v.origin.x
    << ", " << v.origin.y << ", " << v.origin.z << ") " << this->volume.pattern << " non-finite "
    << this->volume.nonFiniteFraction << "; tf " << this->tfKind << " (" << this->tf.opacity.size()
    << " opacity, " << this->tf.color.size() << " colour nodes) unit " << this->tf.unitDistance << " range ["
    << this->tableRange[0] << ", " << this->tableRange[1] << "] width " << this->tableWidth << "; field "
    << p.numberOfLights << " " << lightSetName(p.lightSet) << " lights, radius " << p.discRadiusScale << ", F0 "
    << p.f0 << ", epsilon " << p.epsilon << ", spawn " << p.spawnEpsilon << ", generations "
    << p.reflectionGenerations << ", divisor " << p.resolutionDivisor << " (grid " << g.dims[0] << "x" << g.dims[1]
    << "x" << g.dims[2] << " cells of " << g.spacing.x << " x " << g.spacing.y << " x " << g.spacing.z << "), "
    << precisionName(p.precision)
    << "; render " << r.width << "x" << r.height << " " << shadingModeName(r.mode) << " "
    << interpolationName(r.interpolation) << (this->camera.parallel ? " parallel" : " perspective")
    << ", dims " << r.dim1 << "/" << r.dim2 << ", sample distance " << r.sampleDistance << ", "
    << r.clipPlanes.size() << " clip planes" << (r.depth.empty() ? "" : ", depth");
  return s.str();
}
} // namespace shadowless_fuzz
