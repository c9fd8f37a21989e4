#include "shadowless/AmbientField.h"
#include "shadowless/Enums.h"
#include "shadowless/FieldCrop.h"
#include "shadowless/GradientOpacity.h"

#include "Parallel.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>
#include <glm/gtc/packing.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace shadowless
{
const char* precisionName(FieldPrecision p)
{
  return fieldPrecisionSpec().nameOf(static_cast<int>(p));
}

FieldPrecision precisionFromName(const std::string& name)
{
  return static_cast<FieldPrecision>(fieldPrecisionSpec().valueOf(name));
}

double EnergyAudit::relativeClosureError() const
{
  return this->emitted > 0.0 ? std::abs(this->emitted - this->accounted()) / this->emitted : 0.0;
}

FieldGrid FieldGrid::forVolume(const VolumeView& volume, int divisor)
{
  volume.validateGrid();
  if (divisor != 1 && divisor != 2 && divisor != 4)
  {
    std::ostringstream msg;
    msg << "field resolution divisor is " << divisor << "; it must be 1, 2 or 4 (FieldResolutionScale 1, 0.5, 0.25)";
    throw std::invalid_argument(msg.str());
  }
  // Eq 7: isotropic cells of the in-plane pixel spacing, times the divisor (the in-plane
  // axes are those nearest world x and y: the grid of a permuted file is the axial one's).
  const double ps = volume.inPlaneSpacing();
  const double h = ps * divisor;
  const Box box = volume.cellBox();
  FieldGrid g;
  g.origin = box.min;
  for (int a = 0; a < 3; ++a)
  {
    const double extent = box.max[a] - box.min[a];
    const double n = std::max(1.0, std::round(extent / h));
    if (n > 1 << 20)
    {
      std::ostringstream msg;
      msg << "field axis " << "xyz"[a] << " would have " << n << " cells; the limit is " << (1 << 20);
      throw std::invalid_argument(msg.str());
    }
    g.dims[a] = static_cast<int>(n);
    g.spacing[a] = extent / n;
  }
  return g;
}

void AmbientFieldParams::validate() const
{
  checkParameter("NumberOfLights", this->numberOfLights);
  checkParameter("DiscRadiusScale", this->discRadiusScale);
  checkParameter("F0", this->f0);
  checkParameter("Epsilon", this->epsilon);
  checkParameter("SpawnEpsilon", this->spawnEpsilon);
  checkParameter("ReflectionGenerations", this->reflectionGenerations);
  if (this->resolutionDivisor != 1 && this->resolutionDivisor != 2 && this->resolutionDivisor != 4)
  {
    std::ostringstream msg;
    msg << "field resolution divisor is " << this->resolutionDivisor
        << "; it must be 1, 2 or 4 (FieldResolutionScale 1, 0.5, 0.25)";
    throw std::invalid_argument(msg.str());
  }
  if (this->subsamples < 0 || this->subsamples > limits::FieldResolutionDivisorMax)
  {
    std::ostringstream msg;
    msg << "classification sub-samples per cell edge is " << this->subsamples << "; it must be in [0, "
        << limits::FieldResolutionDivisorMax << "] (0: the resolution divisor)";
    throw std::invalid_argument(msg.str());
  }
  if (!(this->memoryLimitBytes > 0.0))
  {
    std::ostringstream msg;
    msg << "memory limit is " << this->memoryLimitBytes << " bytes; it must be greater than 0";
    throw std::invalid_argument(msg.str());
  }
}

float AmbientField::at(std::size_t idx) const
{
  return this->Precision == FieldPrecision::Float32 ? this->F32[idx] : glm::unpackHalf1x16(this->F16[idx]);
}

std::vector<float> AmbientField::toFloat32() const
{
  if (this->Precision == FieldPrecision::Float32)
  {
    return this->F32;
  }
  std::vector<float> out(this->F16.size());
  for (std::size_t i = 0; i < out.size(); ++i)
  {
    out[i] = glm::unpackHalf1x16(this->F16[i]);
  }
  return out;
}

std::size_t AmbientField::bytes() const
{
  return this->F32.size() * sizeof(float) + this->F16.size() * sizeof(std::uint16_t);
}

AmbientField AmbientField::fromValues(const FieldGrid& grid, std::vector<float> values, FieldPrecision p)
{
  if (values.size() != grid.cellCount())
  {
    throw std::invalid_argument("field values do not match the grid size");
  }
  AmbientField f;
  f.Grid = grid;
  f.Precision = p;
  if (p == FieldPrecision::Float32)
  {
    f.F32 = std::move(values);
  }
  else
  {
    // Values live in [0, ~1]; half keeps 11 significant bits there and saturates at
    // 65504, far above any field value, so clamp only guards against overflow.
    f.F16.resize(values.size());
    for (std::size_t i = 0; i < values.size(); ++i)
    {
      const float v = std::min(values[i], 65504.0f);
      f.F16[i] = glm::packHalf1x16(v);
    }
  }
  return f;
}

double sampleScalar(const VolumeView& volume, const glm::dvec3& p)
{
  return dispatchScalars(volume, [&](const auto* d) { return detail::makeSampler(volume, d)(p); });
}

int sweepAxis(const FieldGrid& grid, const glm::dvec3& omega)
{
  return dominantAxis(omega / grid.spacing);
}

double slabStep(const FieldGrid& grid, const glm::dvec3& omega)
{
  const int a = sweepAxis(grid, omega);
  return grid.spacing[a] / std::abs(omega[a]);
}

std::vector<float> logTransmittanceTable(const TransferTable& table)
{
  // ln(1 - a) is monotone in a, so a > 0 exactly where l < 0.
  const std::vector<float>& alpha = table.opacityTable();
  const int w = table.width();
  std::vector<float> logTable(w);
  for (int i = 0; i < w; ++i)
  {
    const double a = alpha[i];
    // Fully opaque entries get a huge finite value instead of -inf, so interpolation
    // never forms -inf * 0 (NaN) and e^(l t) still underflows to exactly 0.
    logTable[i] = a <= 0.0 ? 0.0f
      : (a >= 1.0 ? -1e30f : static_cast<float>(std::max(std::log1p(-a) / table.unitDistance(), -1e30)));
  }
  return logTable;
}

namespace
{
/// One row along x of the gradient opacity factors, blended bilinearly from four rows of
/// the per-point volume with the scalars' (y, z) weights.
void blendFactorRow(const float* factors, int vx, int vy, int y0, int y1, int z0, int z1, float fy, float fz,
  float* out)
{
  const float* r00 = factors + (static_cast<std::size_t>(z0) * vy + y0) * vx;
  const float* r10 = factors + (static_cast<std::size_t>(z0) * vy + y1) * vx;
  const float* r01 = factors + (static_cast<std::size_t>(z1) * vy + y0) * vx;
  const float* r11 = factors + (static_cast<std::size_t>(z1) * vy + y1) * vx;
  for (int x = 0; x < vx; ++x)
  {
    const float a = r00[x] + fy * (r10[x] - r00[x]);
    const float c = r01[x] + fy * (r11[x] - r01[x]);
    out[x] = a + fz * (c - a);
  }
}
} // namespace

ClassifiedMedium classifyMedium(const VolumeView& volume, const TransferTable& table,
  const FieldGrid& grid, int divisor, int threads, const CutRegion* cut)
{
  // The sub-samples a cut removes are empty (LightCutFaces): their light passes unabsorbed.
  const bool cutting = cut && !cut->empty();
  ClassifiedMedium m;
  m.grid = grid;
  const std::size_t n = grid.cellCount();
  m.logTransmittance.assign(n, 0.0f);
  m.mask.assign(n, 0);
  const int k = std::max(1, divisor);
  const std::vector<float> logTable = logTransmittanceTable(table);
  // The gradient opacity (only when set): its factor per point, interpolated like the
  // scalars, scales each sub-sample's opacity (modulatedLogTransmittance).
  const bool gradient = table.gradientOpacity().enabled();
  const std::vector<float> factors =
    gradient ? gradientOpacityVolume(volume, table.gradientOpacity(), threads) : std::vector<float>();
  const std::vector<float>& alphaTable = table.opacityTable();
  const float unitF = static_cast<float>(table.unitDistance());
  const int w = table.width();
  const double r0 = table.rangeMin();
  const double scale = w / (table.rangeMax() - table.rangeMin());
  const float invSamples = 1.0f / static_cast<float>(k * k * k);
  // Trilinear sampling factored per field row: the (y, z) weights are shared by a row,
  // so each sub-sample row first blends four image rows (clamp-to-edge, as VTK samples)
  // into one line along x, then every cell interpolates along x only.
  const int vx = volume.dims[0], vy = volume.dims[1];
  auto axisWeights = [&](double p, int a, int& i0, int& i1, float& f)
  {
    const int n = volume.dims[a];
    double c = (p - volume.origin[a]) / volume.spacing[a];
    c = c < 0.0 ? 0.0 : (c > n - 1 ? n - 1 : c);
    i0 = static_cast<int>(c);
    i0 = i0 > n - 2 ? (n >= 2 ? n - 2 : 0) : i0;
    i1 = n >= 2 ? i0 + 1 : 0;
    f = n >= 2 ? static_cast<float>(c - i0) : 0.0f;
  };
  // Per cell and x sub-sample: image x index and weight (shared by every row).
  std::vector<int> xi0(static_cast<std::size_t>(grid.dims[0]) * k), xi1(xi0.size());
  std::vector<float> xf(xi0.size());
  std::vector<double> xpos(xi0.size());
  for (int ix = 0; ix < grid.dims[0]; ++ix)
    for (int sx = 0; sx < k; ++sx)
    {
      const double px = grid.origin.x + (ix + (sx + 0.5) / k) * grid.spacing.x;
      const std::size_t q = static_cast<std::size_t>(ix) * k + sx;
      axisWeights(px, 0, xi0[q], xi1[q], xf[q]);
      xpos[q] = px;
    }
  dispatchScalars(volume,
    [&](const auto* data)
    {
      // float keeps the row blend fast; double data keep double (huge ranges).
      using Value = std::decay_t<decltype(*data)>;
      using Sample = std::conditional_t<std::is_same_v<Value, double>, double, float>;
      constexpr bool floatingData = std::is_floating_point_v<Value>;
      detail::parallelFor(detail::resolveThreads(threads), static_cast<std::size_t>(grid.dims[2]) * grid.dims[1], 8,
        [&](std::size_t b, std::size_t e)
        {
          std::vector<Sample> line(vx);
          std::vector<float> factorLine(gradient ? vx : 0);
          std::vector<float> sums(grid.dims[0]);
          for (std::size_t row = b; row < e; ++row)
          {
            const int jy = static_cast<int>(row % grid.dims[1]);
            const int kz = static_cast<int>(row / grid.dims[1]);
            std::fill(sums.begin(), sums.end(), 0.0f);
            for (int sz = 0; sz < k; ++sz)
              for (int sy = 0; sy < k; ++sy)
              {
                int y0, y1, z0, z1;
                float fy, fz;
                const double py = grid.origin.y + (jy + (sy + 0.5) / k) * grid.spacing.y;
                const double pz = grid.origin.z + (kz + (sz + 0.5) / k) * grid.spacing.z;
                axisWeights(py, 1, y0, y1, fy);
                axisWeights(pz, 2, z0, z1, fz);
                const auto* r00 = data + (static_cast<std::size_t>(z0) * vy + y0) * vx;
                const auto* r10 = data + (static_cast<std::size_t>(z0) * vy + y1) * vx;
                const auto* r01 = data + (static_cast<std::size_t>(z1) * vy + y0) * vx;
                const auto* r11 = data + (static_cast<std::size_t>(z1) * vy + y1) * vx;
                for (int x = 0; x < vx; ++x)
                {
                  const Sample a = static_cast<Sample>(r00[x]) + fy * (static_cast<Sample>(r10[x]) - static_cast<Sample>(r00[x]));
                  const Sample c = static_cast<Sample>(r01[x]) + fy * (static_cast<Sample>(r11[x]) - static_cast<Sample>(r01[x]));
                  line[x] = a + fz * (c - a);
                }
                if (gradient)
                {
                  blendFactorRow(factors.data(), vx, vy, y0, y1, z0, z1, fy, fz, factorLine.data());
                }
                for (int ix = 0; ix < grid.dims[0]; ++ix)
                {
                  float acc = 0.0f;
                  for (int sx = 0; sx < k; ++sx)
                  {
                    const std::size_t q = static_cast<std::size_t>(ix) * k + sx;
                    if (cutting && !cut->keeps(glm::dvec3(xpos[q], py, pz)))
                    {
                      continue; // clipped or cropped away
                    }
                    const Sample sv = line[xi0[q]] + xf[q] * (line[xi1[q]] - line[xi0[q]]);
                    if (floatingData && !std::isfinite(sv))
                    {
                      continue; // NaN and Inf scalars are transparent
                    }
                    float x = static_cast<float>((sv - r0) * scale) - 0.5f;
                    x = x < 0.0f ? 0.0f : (x > w - 1 ? static_cast<float>(w - 1) : x);
                    const int i0 = static_cast<int>(x);
                    const int i1 = i0 + 1 < w ? i0 + 1 : w - 1;
                    const float f = x - static_cast<float>(i0);
                    float l = logTable[i0] + f * (logTable[i1] - logTable[i0]);
                    if (gradient)
                    {
                      const float g = factorLine[xi0[q]] + xf[q] * (factorLine[xi1[q]] - factorLine[xi0[q]]);
                      const float a = alphaTable[i0] + f * (alphaTable[i1] - alphaTable[i0]);
                      l = modulatedLogTransmittance(l, a, g, unitF);
                    }
                    acc += l;
                  }
                  sums[ix] += acc;
                }
              }
            for (int ix = 0; ix < grid.dims[0]; ++ix)
            {
              const std::size_t idx = row * grid.dims[0] + ix;
              m.logTransmittance[idx] = sums[ix] * invSamples;
              m.mask[idx] = sums[ix] < 0.0f ? 1 : 0;
            }
          }
        });
    });
  return m;
}

namespace detail
{
double privateFluenceBytes(const FieldGrid& grid, const AmbientFieldParams& params)
{
  const double bytes = (resolveThreads(params.threads) - 1.0) * grid.cellCount() * sizeof(std::int64_t);
  return bytes <= 0.25 * params.memoryLimitBytes ? bytes : 0.0;
}

double fieldWorkingBytes(const FieldGrid& g, const AmbientFieldParams& params)
{
  const double cells = static_cast<double>(g.cellCount());
  // Accumulator, medium (log transmittance + mask) and their transposed copies for the
  // x-dominant lights, the stored field, plus slice buffers.
  double bytes = cells * (4.0 + 5.0) * 2.0 + cells * 4.0;
  if (params.f0 > 0.0)
  {
    // Interfaces, fixed-point fluence, the tracer's per-thread fluence.
    bytes += cells * (16.0 + 8.0) + privateFluenceBytes(g, params);
  }
  const double slice = static_cast<double>(std::max({ g.dims[0], g.dims[1], g.dims[2] }));
  bytes += 2.0 * params.numberOfLights * (slice + 4.0) * (slice + 4.0) * 4.0 / 3.0;
  return bytes;
}
} // namespace detail

namespace
{
/// The precompute's bytes on grid `g` of `volume`, its ray budget sized by `budgetCells`
/// (0: g's).
double gridPrecomputeBytes(
  const VolumeView& volume, const FieldGrid& g, const AmbientFieldParams& params, std::size_t budgetCells)
{
  double bytes = detail::fieldWorkingBytes(g, params);
  if (params.gradientOpacity)
  {
    bytes += gradientOpacityVolumeBytes(volume); // the classification's factor per point
  }
  if (params.f0 > 0.0)
  {
    bytes += detail::reflectedRayBytes(
      detail::reflectedRayBudget(g, params, budgetCells), params.reflectionGenerations);
  }
  return bytes;
}

/// The medium the sweep runs on: classified on the whole grid, or with `crop` on the
/// cells possiblyOpaqueCells bounds and then cut to fieldCrop of its mask. `need` gets
/// the estimate of that precompute (the larger of the two grids).
ClassifiedMedium classifyDomain(const VolumeView& volume, const TransferTable& table,
  const AmbientFieldParams& params, const FieldGrid& whole, bool crop, int threads, double& need)
{
  // Classification sub-samples per cell edge (AmbientFieldParams::subsamples).
  const int d = params.subsamples > 0 ? params.subsamples : params.resolutionDivisor;
  if (!crop)
  {
    need = gridPrecomputeBytes(volume, whole, params, 0);
    return classifyMedium(volume, table, whole, d, threads, &params.cut);
  }
  const CellRange bound = possiblyOpaqueCells(volume, table, whole, threads);
  ClassifiedMedium bounded;
  CellRange mask;
  if (!bound.empty())
  {
    bounded = classifyMedium(volume, table, subGrid(whole, bound), d, threads, &params.cut);
    mask = maskBounds(bounded.mask, bounded.grid.dims);
    for (int a = 0; mask.hi[0] > mask.lo[0] && a < 3; ++a)
    {
      mask.lo[a] += bound.lo[a];
      mask.hi[a] += bound.lo[a];
    }
  }
  ClassifiedMedium out = cropMedium(bounded, bound, whole, fieldCrop(mask, whole, params.f0 > 0.0));
  out.budgetCells = whole.cellCount();
  const FieldGrid& larger = bounded.grid.cellCount() > out.grid.cellCount() ? bounded.grid : out.grid;
  need = gridPrecomputeBytes(volume, larger, params, out.budgetCells);
  return out;
}
} // namespace

double estimatePrecomputeBytes(const VolumeView& volume, const AmbientFieldParams& params)
{
  return gridPrecomputeBytes(volume, FieldGrid::forVolume(volume, params.resolutionDivisor), params, 0);
}


namespace
{
/// No reflection off an interface in the region a cut removed (its medium is empty too).
void removeCutInterfaces(const FieldGrid& grid, const CutRegion& cut, detail::InterfaceField& f)
{
  if (cut.empty())
  {
    return;
  }
  for (int k = 0; k < grid.dims[2]; ++k)
    for (int j = 0; j < grid.dims[1]; ++j)
      for (int i = 0; i < grid.dims[0]; ++i)
      {
        if (!cut.keeps(grid.cellCenter(i, j, k)))
        {
          f.g[(static_cast<std::size_t>(k) * grid.dims[1] + j) * grid.dims[0] + i] = 0.0f;
        }
      }
}
} // namespace

AmbientField computeAmbientField(const VolumeView& volume, const TransferTable& table,
  const AmbientFieldParams& params)
{
  const auto start = std::chrono::steady_clock::now();
  volume.validate();
  params.validate();
  if (table.width() < 2)
  {
    throw std::invalid_argument("transfer table is empty");
  }
  AmbientFieldParams checked = params;
  checked.gradientOpacity = table.gradientOpacity().enabled();
  checkPrecomputeMemory(volume, checked); // the whole grid's need: a bound for any crop
  const int threads = detail::resolveThreads(params.threads);
  const FieldGrid whole = FieldGrid::forVolume(volume, params.resolutionDivisor);
  // The discs sit on the sphere around the whole volume, whatever the crop, fixed to the
  // world through the direction matrix.
  const LightRig rig(params.numberOfLights, params.lightSet, params.discRadiusScale, whole.box(), volume.direction);
  const bool rim = detail::discsHaveRim(rig);
  double need = 0.0;
  const ClassifiedMedium medium = classifyDomain(volume, table, checked, whole, checked.crop && !rim, threads, need);
  const FieldGrid& grid = medium.grid;
  const auto classified = std::chrono::steady_clock::now();

  detail::InterfaceField interfaces;
  std::vector<std::int64_t> fluence;
  const bool reflect = params.f0 > 0.0;
  if (reflect)
  {
    interfaces = detail::computeInterfaces(volume, grid, threads);
    removeCutInterfaces(grid, params.cut, interfaces);
    fluence.assign(grid.cellCount(), 0);
  }
  std::vector<float> incident(grid.cellCount(), 0.0f);
  EnergyAudit audit;
  double reflectSeconds = 0.0;
  const auto sweepStart = std::chrono::steady_clock::now();
  if (!detail::sweepLights(medium, rig, params, reflect ? &interfaces : nullptr, incident,
        reflect ? &fluence : nullptr, audit, threads, &reflectSeconds))
  {
    throw Cancelled();
  }
  const auto swept = std::chrono::steady_clock::now();
  // Eq 12 with the mask of 2.2.4: mean over lights, zero where the opacity is zero.
  const float invN = 1.0f / static_cast<float>(rig.count());
  for (std::size_t i = 0; i < incident.size(); ++i)
  {
    float v = incident[i];
    if (reflect)
    {
      v += static_cast<float>(static_cast<double>(fluence[i]) / detail::FluenceFixedPointScale);
    }
    incident[i] = medium.mask[i] ? v * invN : 0.0f;
  }
  AmbientField field = AmbientField::fromValues(grid, std::move(incident), params.precision);
  field.lights = rig.count();
  field.voxelLightUpdates = static_cast<std::uint64_t>(grid.cellCount()) * rig.count();
  field.audit = audit;
  field.peakWorkingBytes = need;
  field.wholeGrid = whole;
  field.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  field.classifySeconds = std::chrono::duration<double>(classified - start).count();
  field.sweepSeconds = std::chrono::duration<double>(swept - sweepStart).count();
  field.reflectSeconds = reflectSeconds;
  return field;
}
} // namespace shadowless
