// Reflected (secondary) rays of Eqs 8 to 11 when F0 > 0 (algorithm.md 2.2.2, A6, A7, A12).

#include "Parallel.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <atomic>
#include <cmath>
#include <limits>

namespace shadowless
{
namespace detail
{
InterfaceField computeInterfaces(const VolumeView& volume, const FieldGrid& grid, int threads)
{
  InterfaceField f;
  const std::size_t n = grid.cellCount();
  f.nx.assign(n, 0.0f);
  f.ny.assign(n, 0.0f);
  f.nz.assign(n, 0.0f);
  f.g.assign(n, 0.0f);
  const auto range = volume.finiteRange();
  const double span = range[1] - range[0];
  if (!(span > 0.0))
  {
    return f; // a constant volume has no interfaces
  }
  // Interface weight thresholds: 0.5% and 2% of the data range per unit length.
  const double tau0 = 0.005 * span, tau1 = 0.02 * span;
  dispatchScalars(volume,
    [&](const auto* data)
    {
      const auto sample = makeSampler(volume, data);
      parallelFor(threads, static_cast<std::size_t>(grid.dims[2]) * grid.dims[1], 16,
        [&](std::size_t b, std::size_t e)
        {
          for (std::size_t row = b; row < e; ++row)
          {
            const int j = static_cast<int>(row % grid.dims[1]);
            const int k = static_cast<int>(row / grid.dims[1]);
            for (int i = 0; i < grid.dims[0]; ++i)
            {
              const glm::dvec3 c = grid.cellCenter(i, j, k);
              glm::dvec3 grad;
              for (int a = 0; a < 3; ++a)
              {
                glm::dvec3 o(0.0);
                o[a] = grid.spacing[a];
                grad[a] = (sample(c + o) - sample(c - o)) / (2.0 * grid.spacing[a]);
              }
              const double m = glm::length(grad);
              if (!std::isfinite(m) || m <= 0.0)
              {
                continue;
              }
              double x = (m - tau0) / (tau1 - tau0);
              x = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
              const std::size_t idx = row * grid.dims[0] + i;
              f.g[idx] = static_cast<float>(x * x * (3.0 - 2.0 * x));
              f.nx[idx] = static_cast<float>(grad.x / m);
              f.ny[idx] = static_cast<float>(grad.y / m);
              f.nz[idx] = static_cast<float>(grad.z / m);
            }
          }
        });
    });
  return f;
}

namespace
{
struct ChunkResult
{
  EnergyAudit audit;
  std::vector<ReflectedRay> children;
};

template <bool Atomic>
void splat(const FieldGrid& grid, std::int64_t* fluence, const glm::dvec3& p, double value)
{
  const glm::dvec3 g = grid.continuousIndex(p);
  int i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a)
  {
    const double fl = std::floor(g[a]);
    i0[a] = static_cast<int>(fl);
    f[a] = g[a] - fl;
  }
  for (int corner = 0; corner < 8; ++corner)
  {
    double w = 1.0;
    int idx[3];
    for (int a = 0; a < 3; ++a)
    {
      const int bit = (corner >> a) & 1;
      w *= bit ? f[a] : 1.0 - f[a];
      int ii = i0[a] + bit;
      ii = ii < 0 ? 0 : (ii >= grid.dims[a] ? grid.dims[a] - 1 : ii);
      idx[a] = ii;
    }
    if (w <= 0.0)
    {
      continue;
    }
    const std::size_t cell = (static_cast<std::size_t>(idx[2]) * grid.dims[1] + idx[1]) * grid.dims[0] + idx[0];
    // value >= 0: truncating x + 0.5 rounds to nearest without a libm call.
    const auto q = static_cast<std::int64_t>(w * value * FluenceFixedPointScale + 0.5);
    if (Atomic)
    {
      __atomic_fetch_add(&fluence[cell], q, __ATOMIC_RELAXED);
    }
    else
    {
      fluence[cell] += q;
    }
  }
}

// What every reflected ray of one precompute shares: the grid, the step, the flux
// thresholds and the 8^3-block occupancy used for empty-space skipping.
struct RayMarch
{
  static constexpr int B = 8; // block edge in cells
  const ClassifiedMedium& medium;
  const InterfaceField& interfaces;
  const AmbientFieldParams& params;
  const FieldGrid& grid;
  double dp, stopFlux, spawnFlux, cellVolume;
  Box box;
  glm::dvec3 invSpacing;
  int nb[3];
  std::vector<std::uint8_t> occupied;

  RayMarch(const ClassifiedMedium& m, const InterfaceField& f, const AmbientFieldParams& p)
    : medium(m)
    , interfaces(f)
    , params(p)
    , grid(m.grid)
  {
    const double h = std::min({ grid.spacing.x, grid.spacing.y, grid.spacing.z });
    this->dp = h;
    this->stopFlux = params.epsilon * h * h;
    this->spawnFlux = params.spawnEpsilon * h * h;
    this->cellVolume = grid.spacing.x * grid.spacing.y * grid.spacing.z;
    this->box = grid.box();
    this->invSpacing = 1.0 / grid.spacing;
    this->buildOccupancy();
  }

  // Blocks of 8^3 cells with no opacity are crossed in one jump (nothing interacts
  // there), which is most of a CT under a bone or skin TF.
  void buildOccupancy()
  {
    for (int a = 0; a < 3; ++a)
    {
      this->nb[a] = (grid.dims[a] + B - 1) / B;
    }
    this->occupied.assign(static_cast<std::size_t>(nb[0]) * nb[1] * nb[2], 0);
    for (int k = 0; k < grid.dims[2]; ++k)
      for (int j = 0; j < grid.dims[1]; ++j)
        for (int i = 0; i < grid.dims[0]; ++i)
        {
          if (medium.mask[(static_cast<std::size_t>(k) * grid.dims[1] + j) * grid.dims[0] + i])
          {
            occupied[(static_cast<std::size_t>(k / B) * nb[1] + j / B) * nb[0] + i / B] = 1;
          }
        }
  }

  bool outside(const glm::dvec3& p) const
  {
    return p.x < box.min.x || p.y < box.min.y || p.z < box.min.z || p.x > box.max.x || p.y > box.max.y ||
      p.z > box.max.z;
  }

  void cellOf(const glm::dvec3& p, int ijk[3]) const
  {
    for (int a = 0; a < 3; ++a)
    {
      int ii = static_cast<int>(std::floor((p[a] - grid.origin[a]) * invSpacing[a]));
      ijk[a] = ii < 0 ? 0 : (ii >= grid.dims[a] ? grid.dims[a] - 1 : ii);
    }
  }

  bool blockOccupied(const int ijk[3]) const
  {
    return occupied[(static_cast<std::size_t>(ijk[2] / B) * nb[1] + ijk[1] / B) * nb[0] + ijk[0] / B] != 0;
  }

  // Moves p to just past the exit face of the empty block holding cell ijk.
  void skipBlock(glm::dvec3& p, const glm::dvec3& d, const int ijk[3]) const
  {
    double tExit = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
    {
      const int b0 = (ijk[a] / B) * B;
      if (d[a] > 1e-12)
      {
        tExit = std::min(tExit, (grid.origin[a] + std::min(b0 + B, grid.dims[a]) * grid.spacing[a] - p[a]) / d[a]);
      }
      else if (d[a] < -1e-12)
      {
        tExit = std::min(tExit, (grid.origin[a] + b0 * grid.spacing[a] - p[a]) / d[a]);
      }
    }
    p += std::max(tExit, 0.0) * d;
  }

  // One step in an absorbing cell (l = log transmittance per unit length < 0): splat the
  // incident fluence (Eq 11), absorb, and reflect (Eq 9) into a child ray, the cap or
  // the cut-off. Returns the flux that goes on.
  double interact(const ReflectedRay& ray, const glm::dvec3& p, std::size_t cell, double l, double phi,
    std::int64_t* target, bool atomic, ChunkResult& res) const
  {
    const glm::dvec3& d = ray.direction;
    const double a = 1.0 - std::exp(l * dp);
    if (atomic)
    {
      splat<true>(grid, target, p, phi * dp / cellVolume);
    }
    else
    {
      splat<false>(grid, target, p, phi * dp / cellVolume);
    }
    const double f = cellReflectance(interfaces, cell, d, params.f0);
    const double reflected = a * f * phi;
    res.audit.absorbed += a * (1.0 - f) * phi;
    if (reflected >= spawnFlux && ray.generation < params.reflectionGenerations)
    {
      const glm::dvec3 n(interfaces.nx[cell], interfaces.ny[cell], interfaces.nz[cell]);
      res.children.push_back({ p, glm::normalize(d - 2.0 * glm::dot(d, n) * n), reflected, ray.generation + 1 });
    }
    else if (reflected >= spawnFlux)
    {
      res.audit.capped += reflected;
    }
    else
    {
      res.audit.terminated += reflected;
    }
    return phi * (1.0 - a);
  }

  // Marches one ray with step h until it leaves the box (exited) or its flux falls below
  // the cut-off (terminated), splatting and spawning on the way.
  void trace(const ReflectedRay& ray, std::int64_t* target, bool atomic, ChunkResult& res) const
  {
    glm::dvec3 p = ray.origin;
    const glm::dvec3 d = ray.direction;
    double phi = ray.flux;
    for (;;)
    {
      p += dp * d;
      if (this->outside(p))
      {
        res.audit.exited += phi;
        return;
      }
      int ijk[3];
      this->cellOf(p, ijk);
      if (!this->blockOccupied(ijk))
      {
        this->skipBlock(p, d, ijk);
        continue;
      }
      const std::size_t cell = (static_cast<std::size_t>(ijk[2]) * grid.dims[1] + ijk[1]) * grid.dims[0] + ijk[0];
      const double l = medium.logTransmittance[cell];
      if (l < 0.0)
      {
        phi = this->interact(ray, p, cell, l, phi, target, atomic, res);
      }
      if (phi < stopFlux)
      {
        res.audit.terminated += phi;
        return;
      }
    }
  }
};

// Traces one generation of rays in chunks over a team. Each thread splats into its own
// fixed-point grid (thread 0 into the result) when memory allows, else all share the
// result with atomic adds; integer sums do not depend on the order, so the field is the
// same either way.
std::vector<ChunkResult> traceGeneration(const RayMarch& march, const std::vector<ReflectedRay>& rays,
  std::vector<std::int64_t>& fluence, int threads)
{
  constexpr std::size_t ChunkSize = 256;
  const std::size_t chunks = (rays.size() + ChunkSize - 1) / ChunkSize;
  std::vector<ChunkResult> results(chunks);
  const int team = static_cast<int>(std::min<std::size_t>(std::max(threads, 1), chunks));
  const double privateBytes = static_cast<double>(team - 1) * fluence.size() * sizeof(std::int64_t);
  const bool privateGrids = team > 1 && privateBytes <= 0.25 * march.params.memoryLimitBytes;
  std::vector<std::vector<std::int64_t>> grids(privateGrids ? team - 1 : 0);
  std::atomic<std::size_t> nextChunk{ 0 };
  runTeam(team,
    [&](int thread, int)
    {
      std::int64_t* target = fluence.data();
      if (privateGrids && thread > 0)
      {
        grids[thread - 1].assign(fluence.size(), 0);
        target = grids[thread - 1].data();
      }
      const bool atomic = team > 1 && !privateGrids;
      for (std::size_t ch = nextChunk++; ch < chunks; ch = nextChunk++)
      {
        const std::size_t end = std::min(rays.size(), (ch + 1) * ChunkSize);
        for (std::size_t r = ch * ChunkSize; r < end; ++r)
        {
          march.trace(rays[r], target, atomic, results[ch]);
        }
      }
    });
  for (const auto& g : grids)
  {
    for (std::size_t i = 0; i < g.size(); ++i)
    {
      fluence[i] += g[i];
    }
  }
  return results;
}
} // namespace

void traceReflectedRays(std::vector<ReflectedRay> rays, const ClassifiedMedium& medium,
  const InterfaceField& interfaces, const AmbientFieldParams& params,
  std::vector<std::int64_t>& fluence, EnergyAudit& audit, int threads)
{
  const RayMarch march(medium, interfaces, params);
  while (!rays.empty())
  {
    const std::vector<ChunkResult> results = traceGeneration(march, rays, fluence, threads);
    audit.reflectedRays += rays.size();
    std::vector<ReflectedRay> next;
    for (const auto& res : results)
    {
      audit.absorbed += res.audit.absorbed;
      audit.exited += res.audit.exited;
      audit.terminated += res.audit.terminated;
      audit.capped += res.audit.capped;
      next.insert(next.end(), res.children.begin(), res.children.end());
    }
    rays.swap(next);
  }
}
} // namespace detail
} // namespace shadowless
