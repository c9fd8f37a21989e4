// The reference renderer: the fusion ray caster with the ambient term gathered from
// shadow rays at every sample instead of looked up in a field (ReferenceRenderer.h,
// docs/reference.md).
//
// A shadow ray from p along w runs to the exit of the volume's cell box (the field's
// domain; scalars clamp to the edge beyond the point box, as the field classifies them),
// split into n = ceil(L / step) equal segments and sampled at their midpoints. Each
// sample adds l(s) = ln(1 - alpha_tf(s)) / unitDistance from logTransmittanceTable (the
// field's classification); T = exp(sum l dt). Two exact or bounded short cuts:
// - empty-space skipping: a sample in an empty block of the occupancy grid (one whose
//   every trilinear sample reads only zero-opacity table entries) adds exactly 0, so the
//   ray jumps to its first sample past the block; the samples taken and their sum are
//   those of the full march;
// - early termination: once T < shadowCutoff the ray stops and counts as 0, so each
//   direction's T is low by less than the cut-off, and Ahat by less than
//   cutoff / V_norm.

#include "shadowless/ReferenceRenderer.h"
#include "shadowless/Occupancy.h"

#include "AmbientSource.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
namespace detail
{
/// The gather behind ReferenceAmbient, for any scalar type.
class ReferenceGatherBase : public AmbientSource
{
public:
  virtual double meanTransmittance(const glm::dvec3& p) const = 0;
  virtual double transmittance(const glm::dvec3& p, const glm::dvec3& w) const = 0;
  double ambient(const glm::dvec3& p) const override
  {
    return this->meanTransmittance(p) / limits::AmbientNormalisation;
  }
  double step = 0.0;
  std::vector<glm::dvec3> directions;
  mutable std::atomic<std::uint64_t> gathers{ 0 }, shadowRays{ 0 }, shadowSamples{ 0 };
};
} // namespace detail

namespace
{
constexpr double Infinity = std::numeric_limits<double>::infinity();

/// Entry and exit distances of the ray o + t d through box b; false on a miss.
bool clipToBox(const Box& b, const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1)
{
  t0 = -Infinity;
  t1 = Infinity;
  for (int a = 0; a < 3; ++a)
  {
    if (d[a] == 0.0)
    {
      if (o[a] < b.min[a] || o[a] > b.max[a])
      {
        return false;
      }
      continue;
    }
    double ta = (b.min[a] - o[a]) / d[a], tb = (b.max[a] - o[a]) / d[a];
    if (ta > tb)
    {
      std::swap(ta, tb);
    }
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0;
}

/// What a shadow ray marches through: the scalars, their classification and the
/// occupancy grid, for scalars of type T.
template <typename T>
class Gather final : public detail::ReferenceGatherBase
{
public:
  Gather(const VolumeView& volume, const T* data, const TransferTable& table, const ReferenceParams& params)
    : Sampler(detail::makeSampler(volume, data))
    , Domain(volume.cellBox())
    , Origin(volume.origin)
    , Spacing(volume.spacing)
    , LogTable(logTransmittanceTable(table))
    , R0(table.rangeMin())
    , InvRange(1.0 / (table.rangeMax() - table.rangeMin()))
    , Width(table.width())
    , LogCut(params.shadowCutoff > 0.0 ? std::log(params.shadowCutoff) : -Infinity)
  {
    this->step = resolveShadowStep(volume, params.shadowStep);
    this->directions = referenceDirections(params.directions);
    if (params.emptySpaceSkipping)
    {
      this->Occupancy = computeOccupancy(volume, table, DefaultOccupancyBlockSize);
    }
  }

  double meanTransmittance(const glm::dvec3& p) const override
  {
    double sum = 0.0;
    std::uint64_t samples = 0;
    for (const glm::dvec3& w : this->directions)
    {
      sum += this->march(p, w, samples);
    }
    ++this->gathers;
    this->shadowRays += this->directions.size();
    this->shadowSamples += samples;
    return sum / static_cast<double>(this->directions.size());
  }

  double transmittance(const glm::dvec3& p, const glm::dvec3& w) const override
  {
    std::uint64_t samples = 0;
    return this->march(p, w, samples);
  }

private:
  /// l(s): log transmittance per unit length, the table interpolated at texel centres.
  double logTransmittance(double s) const
  {
    const double x = texelCoordinate((s - this->R0) * this->InvRange, this->Width);
    const int i = static_cast<int>(x);
    const int j = i + 1 < this->Width ? i + 1 : this->Width - 1;
    const double f = x - i;
    return this->LogTable[i] + f * (this->LogTable[j] - this->LogTable[i]);
  }

  /// Whether the occupancy block holding x is empty; if so, the distance along w from p
  /// at which the ray leaves it (blocks on the grid's faces reach to infinity there, as
  /// the sampler clamps).
  bool emptyBlock(const glm::dvec3& p, const glm::dvec3& w, const glm::dvec3& x, double& exit) const
  {
    const OccupancyGrid& g = this->Occupancy;
    const double B = g.blockSize;
    int b[3];
    for (int a = 0; a < 3; ++a)
    {
      const double c = std::floor((x[a] - this->Origin[a]) / (this->Spacing[a] * B));
      b[a] = c < 0.0 ? 0 : (c > g.dims[a] - 1 ? g.dims[a] - 1 : static_cast<int>(c));
    }
    if (g.occupied[(static_cast<std::size_t>(b[2]) * g.dims[1] + b[1]) * g.dims[0] + b[0]])
    {
      return false;
    }
    exit = Infinity;
    for (int a = 0; a < 3; ++a)
    {
      const bool last = b[a] == g.dims[a] - 1, first = b[a] == 0;
      if (w[a] > 0.0 && !last)
      {
        exit = std::min(exit, (this->Origin[a] + (b[a] + 1) * B * this->Spacing[a] - p[a]) / w[a]);
      }
      else if (w[a] < 0.0 && !first)
      {
        exit = std::min(exit, (this->Origin[a] + b[a] * B * this->Spacing[a] - p[a]) / w[a]);
      }
    }
    return true;
  }

  /// T(p, w): midpoint rule over n = ceil(L / step) segments of the ray's path in the
  /// domain, skipping empty blocks, stopping below the cut-off.
  double march(const glm::dvec3& p, const glm::dvec3& w, std::uint64_t& samples) const
  {
    double t0, t1;
    if (!clipToBox(this->Domain, p, w, t0, t1) || t1 <= 0.0)
    {
      return 1.0;
    }
    const double start = std::max(t0, 0.0);
    const double length = t1 - start;
    const long n = std::max(1L, static_cast<long>(std::ceil(length / this->step)));
    const double dt = length / static_cast<double>(n);
    const double cut = this->LogCut / dt; // sum l < cut <=> T < cutoff
    const bool skip = !this->Occupancy.occupied.empty();
    double sum = 0.0;
    for (long m = 0; m < n; ++m)
    {
      const double t = start + (static_cast<double>(m) + 0.5) * dt;
      const glm::dvec3 x = p + t * w;
      double exit;
      if (skip && this->emptyBlock(p, w, x, exit))
      {
        // The first sample past the block: (m' + 0.5) dt >= exit - start.
        const double next = std::ceil((std::min(exit, t1) - start) / dt - 0.5);
        m = std::max(m, static_cast<long>(next) - 1);
        continue;
      }
      const double s = this->Sampler(x);
      ++samples;
      if (!std::isfinite(s))
      {
        continue; // NaN and Inf scalars are transparent
      }
      sum += this->logTransmittance(s);
      if (sum < cut)
      {
        return 0.0;
      }
    }
    return std::exp(sum * dt);
  }

  detail::ScalarSampler<T> Sampler;
  Box Domain;
  glm::dvec3 Origin, Spacing;
  std::vector<float> LogTable;
  double R0, InvRange;
  int Width;
  double LogCut;
  OccupancyGrid Occupancy; // empty when skipping is off
};
} // namespace

void ReferenceParams::validate() const
{
  checkRange("ReferenceDirections", this->directions, limits::ReferenceDirectionsMin, limits::ReferenceDirectionsMax);
  checkRange("ReferenceShadowCutoff", this->shadowCutoff, limits::ReferenceShadowCutoffMin,
    limits::ReferenceShadowCutoffMax);
  checkRange("ReferenceShadowStep", this->shadowStep, 0.0, limits::GridSpacingMax);
}

std::vector<glm::dvec3> referenceDirections(int directions)
{
  checkRange("ReferenceDirections", directions, limits::ReferenceDirectionsMin, limits::ReferenceDirectionsMax);
  return sphereDirections(directions, LightSet::Fibonacci);
}

double resolveShadowStep(const VolumeView& volume, double requested)
{
  const double most = limits::ReferenceShadowStepFractionMax *
    std::min({ volume.spacing.x, volume.spacing.y, volume.spacing.z });
  if (requested == 0.0)
  {
    return most;
  }
  if (!(requested > 0.0 && requested <= most))
  {
    std::ostringstream msg;
    msg.precision(10);
    msg << "ReferenceShadowStep is " << requested << "; it must be in (0, " << most << "] ("
        << limits::ReferenceShadowStepFractionMax << " x the smallest data spacing), or 0 for that";
    throw std::invalid_argument(msg.str());
  }
  return requested;
}

ReferenceAmbient::ReferenceAmbient(const VolumeView& volume, const TransferTable& table, const ReferenceParams& params)
{
  volume.validate();
  params.validate();
  if (table.width() < 2)
  {
    throw std::invalid_argument("transfer table is empty");
  }
  this->Impl = dispatchScalars(volume,
    [&](const auto* data) -> std::unique_ptr<detail::ReferenceGatherBase>
    {
      using T = std::decay_t<decltype(*data)>;
      return std::make_unique<Gather<T>>(volume, data, table, params);
    });
}

ReferenceAmbient::~ReferenceAmbient() = default;

double ReferenceAmbient::meanTransmittance(const glm::dvec3& p) const
{
  return this->Impl->meanTransmittance(p);
}

double ReferenceAmbient::transmittance(const glm::dvec3& p, const glm::dvec3& direction) const
{
  return this->Impl->transmittance(p, glm::normalize(direction));
}

double ReferenceAmbient::shadowStep() const
{
  return this->Impl->step;
}

int ReferenceAmbient::directions() const
{
  return static_cast<int>(this->Impl->directions.size());
}

const detail::AmbientSource& ReferenceAmbient::source() const
{
  return *this->Impl;
}

void ReferenceAmbient::counters(std::uint64_t& gathers, std::uint64_t& shadowRays, std::uint64_t& shadowSamples) const
{
  gathers = this->Impl->gathers;
  shadowRays = this->Impl->shadowRays;
  shadowSamples = this->Impl->shadowSamples;
}

Image renderReference(const VolumeView& volume, const TransferTable& table, const Camera& camera,
  const RenderParams& render, const ReferenceParams& reference, ReferenceStats* stats)
{
  const auto start = std::chrono::steady_clock::now();
  detail::checkRenderInputsButField(volume, table, render);
  reference.validate();
  const double step = resolveShadowStep(volume, reference.shadowStep);
  // Modes without an ambient term (or dim1 = 0) gather nothing, as they read no field.
  std::unique_ptr<ReferenceAmbient> gather;
  if (shadingReadsField(render.mode, render.dim1))
  {
    gather = std::make_unique<ReferenceAmbient>(volume, table, reference);
  }
  RenderStats rs;
  // One row at a time: a row of gathers takes long enough for progress and cancellation.
  Image img = detail::renderWithAmbient(
    volume, table, gather ? &gather->source() : nullptr, camera, render, &rs, 1, reference.progress);
  if (stats)
  {
    stats->render = rs;
    stats->render.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats->directions = reference.directions;
    stats->shadowStep = step;
    stats->shadowCutoff = reference.shadowCutoff;
    stats->gathers = stats->shadowRays = stats->shadowSamples = 0;
    if (gather)
    {
      gather->counters(stats->gathers, stats->shadowRays, stats->shadowSamples);
    }
  }
  return img;
}
} // namespace shadowless
