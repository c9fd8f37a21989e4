// The reference renderer: the fusion ray caster with the ambient term gathered from
// shadow rays at every sample instead of looked up in a field (ReferenceRenderer.h,
// docs/reference.md).
//
// A shadow ray from p along w runs to the exit of the volume's cell box (the field's
// domain; scalars clamp to the edge beyond the point box, as the field classifies them),
// split into n = ceil(L / step) equal segments and sampled at their midpoints. Each
// sample adds l(s) = ln(1 - alpha_tf(s)) / unitDistance from logTransmittanceTable (the
// field's classification); T = exp(sum l dt). Two exact or bounded short cuts:
// - empty-space skipping: a sample in an empty cell of the occupancy grid (one whose
//   every trilinear sample reads only zero-opacity table entries) adds exactly 0, so the
//   ray jumps to its first sample past the cell, or past the empty block of cells around
//   it (EmptySpace); the samples taken and their sum are those of the full march;
// - early termination: once T < shadowCutoff the ray stops and counts as 0, so each
//   direction's T is low by less than the cut-off, and Ahat by less than
//   cutoff / V_norm.

#include "shadowless/ReferenceRenderer.h"
#include "shadowless/GradientOpacity.h"
#include "shadowless/Occupancy.h"

#include "AmbientSource.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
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

/**
 * Empty space for shadow rays, two levels over the data's cells (cell i along an axis
 * spans points i and i + 1, where a sample at continuous point index q in [i, i + 1)
 * reads): a cell is empty where computeOccupancy at block size 1 says so (the one rule
 * of what is empty), a block of about 8 of the finest spacing per axis (8 x 8 x 1 cells
 * for the chest CT's 0.57 x 0.57 x 5 mm voxels) where all its cells are, so rays cross
 * empty regions a block at a time and soft tissue between bones a cell at a time. The
 * blocks take a byte each (small enough to stay in cache), the cells a bit.
 */
struct EmptySpace
{
  std::array<int, 3> dims{ 1, 1, 1 };       ///< cells per axis
  std::array<int, 3> blockCells{ 1, 1, 1 }; ///< cells per block edge
  std::array<int, 3> blockDims{ 1, 1, 1 };  ///< blocks per axis
  std::vector<std::uint8_t> blocks;         ///< 1: occupied, x fastest
  std::vector<std::uint64_t> cells;         ///< bit set: occupied, x fastest
  std::array<std::vector<int>, 3> blockOf;  ///< per axis: the block of each cell

  EmptySpace() = default;
  EmptySpace(const VolumeView& volume, const TransferTable& table)
  {
    const OccupancyGrid grid = computeOccupancy(volume, table, 1);
    this->dims = grid.dims;
    const double finest = std::min({ volume.spacing.x, volume.spacing.y, volume.spacing.z });
    for (int a = 0; a < 3; ++a)
    {
      this->blockCells[a] = std::max(1, static_cast<int>(std::lround(8.0 * finest / volume.spacing[a])));
      this->blockDims[a] = (this->dims[a] + this->blockCells[a] - 1) / this->blockCells[a];
      this->blockOf[a].resize(this->dims[a]);
      for (int i = 0; i < this->dims[a]; ++i)
      {
        this->blockOf[a][i] = i / this->blockCells[a];
      }
    }
    this->blocks.assign(static_cast<std::size_t>(this->blockDims[0]) * this->blockDims[1] * this->blockDims[2], 0);
    this->cells.assign((grid.occupied.size() + 63) / 64, 0);
    std::size_t c = 0;
    for (int k = 0; k < this->dims[2]; ++k)
      for (int j = 0; j < this->dims[1]; ++j)
        for (int i = 0; i < this->dims[0]; ++i, ++c)
        {
          if (grid.occupied[c])
          {
            this->cells[c / 64] |= std::uint64_t(1) << (c % 64);
            const int b[3] = { i / this->blockCells[0], j / this->blockCells[1], k / this->blockCells[2] };
            this->blocks[this->blockIndex(b)] = 1;
          }
        }
  }
  std::size_t blockIndex(const int b[3]) const
  {
    return (static_cast<std::size_t>(b[2]) * this->blockDims[1] + b[1]) * this->blockDims[0] + b[0];
  }
  bool cellOccupied(const int c[3]) const
  {
    const std::size_t i = (static_cast<std::size_t>(c[2]) * this->dims[1] + c[1]) * this->dims[0] + c[0];
    return (this->cells[i / 64] >> (i % 64)) & 1;
  }
};

/// A shadow ray in continuous point-index space: q(t) = q0 + t dq.
struct IndexRay
{
  glm::dvec3 q0, dq, invDq;
};

/// What a shadow ray marches through: the scalars, their classification and the empty
/// space, for scalars of type T.
template <typename T>
class Gather final : public detail::ReferenceGatherBase
{
public:
  Gather(const VolumeView& volume, const T* data, const TransferTable& table, const ReferenceParams& params)
    : Sampler(detail::makeSampler(volume, data))
    , Domain(volume.cellBox())
    , Origin(volume.origin)
    , InvSpacing(1.0 / volume.spacing)
    , LogTable(logTransmittanceTable(table))
    , R0(table.rangeMin())
    , InvRange(1.0 / (table.rangeMax() - table.rangeMin()))
    , Width(table.width())
    , LogCut(params.shadowCutoff > 0.0 ? std::log(params.shadowCutoff) : -Infinity)
    , Skip(params.emptySpaceSkipping)
    , Alpha(table.opacityTable())
    , UnitDistance(table.unitDistance())
    , Factors(table.gradientOpacity().enabled()
          ? gradientOpacityVolume(volume, table.gradientOpacity(), 0)
          : std::vector<float>())
    , FactorSampler(detail::makeSampler(volume, this->Factors.data()))
  {
    this->step = resolveShadowStep(volume, params.shadowStep);
    // Generated in the world, as the field's light rig: the reference belongs to the anatomy too.
    this->directions = worldToDataset(referenceDirections(params.directions), volume.direction);
    if (this->Skip)
    {
      this->Empty = EmptySpace(volume, table);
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

  /// l(s) at continuous index q with the gradient opacity, when set: its factor per point
  /// interpolated at q (the field's classification, classifyMedium).
  double logTransmittance(double s, const glm::dvec3& q) const
  {
    const double l = this->logTransmittance(s);
    if (this->Factors.empty())
    {
      return l;
    }
    const double x = texelCoordinate((s - this->R0) * this->InvRange, this->Width);
    const int i = static_cast<int>(x);
    const int j = i + 1 < this->Width ? i + 1 : this->Width - 1;
    const double a = this->Alpha[i] + (x - i) * (this->Alpha[j] - this->Alpha[i]);
    return modulatedLogTransmittance(l, a, this->FactorSampler.atIndex(q), this->UnitDistance);
  }

  /// Where the ray leaves the box of cells [lo, lo + size) along every axis (index
  /// space), a box on the grid's faces reaching to infinity there as the sampler clamps.
  static double exitOf(const IndexRay& r, const int lo[3], const int size[3], const int dims[3], const int b[3])
  {
    double exit = Infinity;
    for (int a = 0; a < 3; ++a)
    {
      if (r.dq[a] > 0.0 && b[a] < dims[a] - 1)
      {
        exit = std::min(exit, (lo[a] + size[a] - r.q0[a]) * r.invDq[a]);
      }
      else if (r.dq[a] < 0.0 && b[a] > 0)
      {
        exit = std::min(exit, (lo[a] - r.q0[a]) * r.invDq[a]);
      }
    }
    return exit;
  }

  /// Whether the sample at index q lies in empty space; if so, the distance along the ray
  /// at which it leaves the empty block or cell holding it.
  bool empty(const IndexRay& r, const glm::dvec3& q, double& exit) const
  {
    const EmptySpace& e = this->Empty;
    int c[3], b[3];
    for (int a = 0; a < 3; ++a)
    {
      const double f = std::floor(q[a]);
      c[a] = f < 0.0 ? 0 : (f > e.dims[a] - 1 ? e.dims[a] - 1 : static_cast<int>(f));
      b[a] = e.blockOf[a][c[a]];
    }
    if (!e.blocks[e.blockIndex(b)])
    {
      const int lo[3] = { b[0] * e.blockCells[0], b[1] * e.blockCells[1], b[2] * e.blockCells[2] };
      exit = exitOf(r, lo, e.blockCells.data(), e.blockDims.data(), b);
      return true;
    }
    if (!e.cellOccupied(c))
    {
      const int one[3] = { 1, 1, 1 };
      exit = exitOf(r, c, one, e.dims.data(), c);
      return true;
    }
    return false;
  }

  /// T(p, w): midpoint rule over n = ceil(L / step) segments of the ray's path in the
  /// domain, skipping empty space, stopping below the cut-off.
  double march(const glm::dvec3& p, const glm::dvec3& w, std::uint64_t& samples) const
  {
    double t0, t1;
    if (!clipRayToBox(this->Domain, p, w, t0, t1) || t1 <= 0.0)
    {
      return 1.0;
    }
    const double start = std::max(t0, 0.0);
    const double length = t1 - start;
    const long n = std::max(1L, static_cast<long>(std::ceil(length / this->step)));
    const double dt = length / static_cast<double>(n);
    const double cut = this->LogCut / dt; // sum l < cut <=> T < cutoff
    IndexRay r;
    r.q0 = (p - this->Origin) * this->InvSpacing;
    r.dq = w * this->InvSpacing;
    r.invDq = 1.0 / r.dq;
    double sum = 0.0;
    for (long m = 0; m < n; ++m)
    {
      const double t = start + (static_cast<double>(m) + 0.5) * dt;
      const glm::dvec3 q = r.q0 + t * r.dq;
      double exit;
      if (this->Skip && this->empty(r, q, exit))
      {
        // The first sample past the empty block or cell: (m' + 0.5) dt >= exit - start.
        const double next = std::ceil((std::min(exit, t1) - start) / dt - 0.5);
        m = std::max(m, static_cast<long>(next) - 1);
        continue;
      }
      const double s = this->Sampler.atIndex(q);
      ++samples;
      if (!std::isfinite(s))
      {
        continue; // NaN and Inf scalars are transparent
      }
      sum += this->logTransmittance(s, q);
      if (sum < cut)
      {
        return 0.0;
      }
    }
    return std::exp(sum * dt);
  }

  detail::ScalarSampler<T> Sampler;
  Box Domain;
  glm::dvec3 Origin, InvSpacing;
  std::vector<float> LogTable;
  double R0, InvRange;
  int Width;
  double LogCut;
  bool Skip;
  EmptySpace Empty;
  std::vector<float> Alpha; ///< the opacity table, for the gradient opacity
  double UnitDistance;
  std::vector<float> Factors; ///< gradientOpacityVolume; empty without a gradient opacity
  detail::ScalarSampler<float> FactorSampler;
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

double resolveShadowStep(const VolumeView& volume, double requested, const std::string& label)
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
    msg << label << " is " << requested << "; it must be in (0, " << most << "] ("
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
