#include "Reference.h"

#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <cmath>
#include <limits>

using namespace shadowless;

namespace shadowless_test
{
namespace
{
// Extinction per unit length of the continuous medium at p (0 outside the grid box).
double extinction(const VolumeView& volume, const TransferTable& table, const Box& box, const glm::dvec3& p)
{
  if (p.x < box.min.x || p.y < box.min.y || p.z < box.min.z || p.x > box.max.x || p.y > box.max.y ||
    p.z > box.max.z)
  {
    return 0.0;
  }
  const double a = table.opacity(sampleScalar(volume, p));
  if (a <= 0.0)
  {
    return 0.0;
  }
  if (a >= 1.0)
  {
    return std::numeric_limits<double>::infinity();
  }
  return -std::log1p(-a) / table.unitDistance();
}

// Optical depth of the continuous medium from `start` along w, over at most `maxLen`
// (clipped to the box), midpoint rule with steps of at most `step`.
double opticalDepth(const VolumeView& volume, const TransferTable& table, const Box& box, const glm::dvec3& start,
  const glm::dvec3& w, double maxLen, double step)
{
  double t0, t1;
  double tau = 0.0;
  if (clipRayToBox(box, start, w, t0, t1) && t1 > 0.0)
  {
    const double b = std::max(t0, 0.0);
    const double len = std::min(t1, maxLen) - b;
    if (len <= 0.0)
    {
      return 0.0;
    }
    const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
    const double dt = len / n;
    for (int m = 0; m < n && std::isfinite(tau); ++m)
    {
      tau += extinction(volume, table, box, start + (b + (m + 0.5) * dt) * w) * dt;
    }
  }
  return tau;
}
} // namespace

ReferenceResult gatherReference(const VolumeView& volume, const TransferTable& table,
  const AmbientFieldParams& params, double stepLength)
{
  const FieldGrid grid = FieldGrid::forVolume(volume, params.resolutionDivisor);
  const ClassifiedMedium medium = classifyMedium(volume, table, grid, params.resolutionDivisor, 0);
  const LightRig rig(params.numberOfLights, params.lightSet, params.discRadiusScale, grid.box(), volume.direction);
  const Box box = grid.box();
  const double h = std::min({ grid.spacing.x, grid.spacing.y, grid.spacing.z });
  ReferenceResult out;
  out.values.assign(grid.cellCount(), 0.0f);
  for (int k = 0; k < grid.dims[2]; ++k)
    for (int j = 0; j < grid.dims[1]; ++j)
      for (int i = 0; i < grid.dims[0]; ++i)
      {
        const std::size_t idx = (static_cast<std::size_t>(k) * grid.dims[1] + j) * grid.dims[0] + i;
        if (!medium.mask[idx])
        {
          continue;
        }
        const glm::dvec3 x = grid.cellCenter(i, j, k);
        double sum = 0.0;
        for (int l = 0; l < rig.count(); ++l)
        {
          if (!rig.covers(l, x))
          {
            continue;
          }
          const glm::dvec3 w = rig.light(l).omega;
          const double t = slabStep(grid, w);
          // The light entering the cell's slab (half a slab upstream of the centre) and
          // the slab's own optical depth, recorded by the field's rule.
          const double tau = opticalDepth(volume, table, box, x + 0.5 * t * w, w, 1e300, stepLength * h);
          const double tauCell = opticalDepth(volume, table, box, x - 0.5 * t * w, w, t, stepLength * h);
          const double mu = grid.spacing[sweepAxis(grid, w)] / t;
          double out = 0.0;
          sum += detail::recordLight(params.sampling, std::exp(-tau), std::isfinite(tauCell) ? -tauCell : -1e300,
            mu, out, [](double v) { return std::exp(v); });
        }
        out.values[idx] = static_cast<float>(sum / rig.count());
      }
  return out;
}

ReferenceResult shootingReference(const VolumeView& volume, const TransferTable& table,
  const AmbientFieldParams& params, double discSpacing, double stepLength)
{
  const FieldGrid grid = FieldGrid::forVolume(volume, params.resolutionDivisor);
  const ClassifiedMedium medium = classifyMedium(volume, table, grid, params.resolutionDivisor, 0);
  const LightRig rig(params.numberOfLights, params.lightSet, params.discRadiusScale, grid.box(), volume.direction);
  const Box box = grid.box();
  const double h = std::min({ grid.spacing.x, grid.spacing.y, grid.spacing.z });
  const double s = discSpacing * h;
  const double dp = stepLength * h;
  const bool reflect = params.f0 > 0.0;
  detail::InterfaceField interfaces;
  if (reflect)
  {
    interfaces = detail::computeInterfaces(volume, grid, 0);
  }
  const double spawnFlux = params.spawnEpsilon * h * h;
  const std::size_t n = grid.cellCount();
  std::vector<double> total(n, 0.0), S(n), W(n);
  std::vector<std::int64_t> fluence(reflect ? n : 0, 0);
  std::vector<detail::ReflectedRay> spawned;
  ReferenceResult out;
  EnergyAudit& audit = out.audit;

  auto deposit = [&](const glm::dvec3& p, double value)
  {
    const glm::dvec3 g = grid.continuousIndex(p);
    const glm::dvec3 f0 = glm::floor(g);
    const glm::dvec3 f = g - f0;
    for (int c = 0; c < 8; ++c)
    {
      int idx[3];
      double w = 1.0;
      bool inside = true;
      for (int a = 0; a < 3; ++a)
      {
        const int bit = (c >> a) & 1;
        idx[a] = static_cast<int>(f0[a]) + bit;
        w *= bit ? f[a] : 1.0 - f[a];
        inside = inside && idx[a] >= 0 && idx[a] < grid.dims[a];
      }
      if (!inside || w <= 0.0)
      {
        continue;
      }
      const std::size_t cell = (static_cast<std::size_t>(idx[2]) * grid.dims[1] + idx[1]) * grid.dims[0] + idx[0];
      S[cell] += w * value;
      W[cell] += w;
    }
  };

  const int m = static_cast<int>(std::ceil(rig.discRadius() / s));
  for (int l = 0; l < rig.count(); ++l)
  {
    const DiscLight& L = rig.light(l);
    std::fill(S.begin(), S.end(), 0.0);
    std::fill(W.begin(), W.end(), 0.0);
    for (int bu = -m; bu <= m; ++bu)
      for (int bv = -m; bv <= m; ++bv)
      {
        const double a = (bu + 0.5) * s, b = (bv + 0.5) * s;
        if (a * a + b * b > rig.discRadius() * rig.discRadius())
        {
          continue;
        }
        const glm::dvec3 q = L.position + a * L.u + b * L.v;
        double t0, t1;
        if (!clipRayToBox(box, q, L.direction, t0, t1))
        {
          continue; // misses the grid: emitted flux that never enters is not counted
        }
        const double flux0 = s * s; // I0 = 1
        audit.emitted += flux0;
        double phi = flux0;
        const int steps = static_cast<int>(std::ceil((t1 - t0) / dp));
        const double dt = (t1 - t0) / steps;
        for (int k = 0; k < steps; ++k)
        {
          const glm::dvec3 p = q + (t0 + (k + 0.5) * dt) * L.direction;
          const double at = table.opacity(sampleScalar(volume, p));
          const double alpha = at > 0.0 ? 1.0 - std::pow(1.0 - at, dt / table.unitDistance()) : 0.0;
          deposit(p, phi / flux0);
          if (alpha <= 0.0)
          {
            continue;
          }
          double f = 0.0;
          std::size_t cell = 0;
          if (reflect)
          {
            int ijk[3];
            for (int ax = 0; ax < 3; ++ax)
            {
              int ii = static_cast<int>(std::floor((p[ax] - grid.origin[ax]) / grid.spacing[ax]));
              ijk[ax] = ii < 0 ? 0 : (ii >= grid.dims[ax] ? grid.dims[ax] - 1 : ii);
            }
            cell = (static_cast<std::size_t>(ijk[2]) * grid.dims[1] + ijk[1]) * grid.dims[0] + ijk[0];
            f = detail::cellReflectance(interfaces, cell, L.direction, params.f0);
          }
          const double reflected = alpha * f * phi;
          audit.absorbed += alpha * (1.0 - f) * phi;
          if (reflected >= spawnFlux)
          {
            const glm::dvec3 nrm(interfaces.nx[cell], interfaces.ny[cell], interfaces.nz[cell]);
            spawned.push_back({ p, glm::normalize(L.direction - 2.0 * glm::dot(L.direction, nrm) * nrm), reflected, 1 });
          }
          else
          {
            audit.terminated += reflected;
          }
          phi *= 1.0 - alpha;
        }
        audit.exited += phi;
      }
    for (std::size_t c = 0; c < n; ++c)
    {
      if (W[c] > 0.0)
      {
        total[c] += S[c] / W[c];
      }
    }
  }
  if (reflect)
  {
    detail::RayParts rays(1);
    rays[0] = std::move(spawned);
    detail::traceReflectedRays(std::move(rays), medium, interfaces, params, fluence, audit, 0);
  }
  out.values.assign(n, 0.0f);
  for (std::size_t c = 0; c < n; ++c)
  {
    if (medium.mask[c])
    {
      double v = total[c];
      if (reflect)
      {
        v += static_cast<double>(fluence[c]) / detail::FluenceFixedPointScale;
      }
      out.values[c] = static_cast<float>(v / rig.count());
    }
  }
  return out;
}
} // namespace shadowless_test
