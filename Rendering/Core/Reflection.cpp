// Reflected (secondary) rays of Eqs 8 to 11 when F0 > 0 (algorithm.md 2.2.2, A6, A7, A12).

#include "Parallel.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <cmath>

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

void splat(const FieldGrid& grid, std::vector<std::int64_t>& fluence, const glm::dvec3& p, double value)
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
    const auto q = static_cast<std::int64_t>(std::llround(w * value * FluenceFixedPointScale));
    __atomic_fetch_add(&fluence[cell], q, __ATOMIC_RELAXED);
  }
}
} // namespace

void traceReflectedRays(std::vector<ReflectedRay> rays, const ClassifiedMedium& medium,
  const InterfaceField& interfaces, const AmbientFieldParams& params,
  std::vector<std::int64_t>& fluence, EnergyAudit& audit, int threads)
{
  const FieldGrid& grid = medium.grid;
  const double h = std::min({ grid.spacing.x, grid.spacing.y, grid.spacing.z });
  const double dp = h;
  const double stopFlux = params.epsilon * h * h;
  const double spawnFlux = params.spawnEpsilon * h * h;
  const double cellVolume = grid.spacing.x * grid.spacing.y * grid.spacing.z;
  const Box box = grid.box();
  constexpr std::size_t ChunkSize = 256;

  while (!rays.empty())
  {
    const std::size_t chunks = (rays.size() + ChunkSize - 1) / ChunkSize;
    std::vector<ChunkResult> results(chunks);
    parallelFor(threads, chunks, 1,
      [&](std::size_t cb, std::size_t ce)
      {
        for (std::size_t ch = cb; ch < ce; ++ch)
        {
          ChunkResult& res = results[ch];
          const std::size_t end = std::min(rays.size(), (ch + 1) * ChunkSize);
          for (std::size_t r = ch * ChunkSize; r < end; ++r)
          {
            const ReflectedRay& ray = rays[r];
            glm::dvec3 p = ray.origin;
            const glm::dvec3 d = ray.direction;
            double phi = ray.flux;
            bool exited = false;
            for (;;)
            {
              p += dp * d;
              if (p.x < box.min.x || p.y < box.min.y || p.z < box.min.z || p.x > box.max.x ||
                p.y > box.max.y || p.z > box.max.z)
              {
                exited = true;
                break;
              }
              int ijk[3];
              for (int a = 0; a < 3; ++a)
              {
                int ii = static_cast<int>(std::floor((p[a] - grid.origin[a]) / grid.spacing[a]));
                ijk[a] = ii < 0 ? 0 : (ii >= grid.dims[a] ? grid.dims[a] - 1 : ii);
              }
              const std::size_t cell =
                (static_cast<std::size_t>(ijk[2]) * grid.dims[1] + ijk[1]) * grid.dims[0] + ijk[0];
              const double l = medium.logTransmittance[cell];
              if (l < 0.0)
              {
                const double a = 1.0 - std::exp(l * dp);
                // Fluence of the incident flux over this step (intensity units, Eq 11).
                splat(grid, fluence, p, phi * dp / cellVolume);
                const double f = cellReflectance(interfaces, cell, d, params.f0);
                const double reflected = a * f * phi;
                res.audit.absorbed += a * (1.0 - f) * phi;
                phi *= 1.0 - a;
                if (reflected >= spawnFlux && ray.generation < params.reflectionGenerations)
                {
                  const glm::dvec3 n(interfaces.nx[cell], interfaces.ny[cell], interfaces.nz[cell]);
                  res.children.push_back({ p, glm::normalize(d - 2.0 * glm::dot(d, n) * n), reflected,
                    ray.generation + 1 });
                }
                else if (reflected >= spawnFlux)
                {
                  res.audit.capped += reflected;
                }
                else
                {
                  res.audit.terminated += reflected;
                }
              }
              if (phi < stopFlux)
              {
                break;
              }
            }
            if (exited)
            {
              res.audit.exited += phi;
            }
            else
            {
              res.audit.terminated += phi;
            }
          }
        }
      });
    audit.reflectedRays += rays.size();
    std::vector<ReflectedRay> next;
    for (auto& res : results)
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
