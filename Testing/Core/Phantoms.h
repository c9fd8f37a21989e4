// Synthetic volumes for the core tests (small, so the suite stays fast).
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"

#include <glm/geometric.hpp>

#include <cmath>
#include <vector>

namespace shadowless_test
{
/// A float volume with its own storage and a view of it.
struct Phantom
{
  std::vector<float> values;
  shadowless::VolumeView view;

  Phantom(int nx, int ny, int nz, glm::dvec3 spacing = glm::dvec3(1.0), glm::dvec3 origin = glm::dvec3(0.0))
    : values(static_cast<std::size_t>(nx) * ny * nz, 0.0f)
  {
    view.data = values.data();
    view.type = shadowless::ScalarType::Float32;
    view.dims = { nx, ny, nz };
    view.spacing = spacing;
    view.origin = origin;
  }
  Phantom(const Phantom& o)
    : values(o.values)
    , view(o.view)
  {
    view.data = values.data();
  }
  Phantom& operator=(const Phantom&) = delete;

  float& at(int i, int j, int k) { return values[(static_cast<std::size_t>(k) * view.dims[1] + j) * view.dims[0] + i]; }
  glm::dvec3 point(int i, int j, int k) const
  {
    return view.origin + glm::dvec3(i, j, k) * view.spacing;
  }
  template <typename F>
  void fill(F&& f)
  {
    for (int k = 0; k < view.dims[2]; ++k)
      for (int j = 0; j < view.dims[1]; ++j)
        for (int i = 0; i < view.dims[0]; ++i)
        {
          at(i, j, k) = static_cast<float>(f(point(i, j, k)));
        }
  }
};

/// A ball of value 1 with a smooth edge (about `edge` units wide) centred in an n^3
/// cube of unit spacing, value 0 outside.
inline Phantom ballPhantom(int n, double radius, double edge = 1.5)
{
  Phantom p(n, n, n);
  const glm::dvec3 c(0.5 * (n - 1));
  p.fill([&](const glm::dvec3& x)
    {
      const double r = glm::length(x - c);
      return 0.5 * (1.0 - std::tanh((r - radius) / edge));
    });
  return p;
}

/// The identity-like ramp TF used with phantoms: opacity per unit distance rises
/// linearly from 0 at scalar 0 to `maxAlpha` at 1; white.
inline shadowless::TransferTable rampTable(double maxAlpha, double r0 = 0.0, double r1 = 1.0)
{
  shadowless::TransferFunction tf;
  tf.opacity = { { 0.0, 0.0 }, { 1.0, maxAlpha } };
  tf.color = { { 0.0, 1.0, 1.0, 1.0 }, { 1.0, 1.0, 1.0, 1.0 } };
  return shadowless::TransferTable(tf, r0, r1);
}

/// A constant opacity per unit distance for every scalar value (including 0).
inline shadowless::TransferTable constantTable(double alpha, double r0 = 0.0, double r1 = 1.0)
{
  shadowless::TransferFunction tf;
  tf.opacity = { { 0.0, alpha }, { 1.0, alpha } };
  tf.color = { { 0.0, 1.0, 1.0, 1.0 } };
  return shadowless::TransferTable(tf, r0, r1);
}

/// A step TF: transparent below `threshold`, opacity `alpha` above (opaque surfaces).
inline shadowless::TransferTable stepTable(double threshold, double alpha, double width = 0.02)
{
  shadowless::TransferFunction tf;
  tf.opacity = { { 0.0, 0.0 }, { threshold - 0.5 * width, 0.0 }, { threshold + 0.5 * width, alpha }, { 1.0, alpha } };
  tf.color = { { 0.0, 1.0, 1.0, 1.0 } };
  return shadowless::TransferTable(tf, 0.0, 1.0);
}

/// The whole grid (crop off): the physics tests index the field as the volume's grid;
/// TestFieldCrop compares the crop with it.
inline shadowless::AmbientFieldParams fieldParams(int lights, int divisor = 1)
{
  shadowless::AmbientFieldParams p;
  p.numberOfLights = lights;
  p.resolutionDivisor = divisor;
  p.f0 = 0.0;
  p.crop = false;
  return p;
}

/// Every reflection parameter at its extreme (F0 = 1, the least cut-off and spawn
/// thresholds, the most generations), with the energy audit.
inline shadowless::AmbientFieldParams extremeReflectionParams(int lights)
{
  namespace limits = shadowless::limits;
  shadowless::AmbientFieldParams p = fieldParams(lights);
  p.f0 = 1.0;
  p.epsilon = limits::EpsilonMin;
  p.spawnEpsilon = limits::SpawnEpsilonMin;
  p.reflectionGenerations = limits::ReflectionGenerationsMax;
  p.energyAudit = true;
  return p;
}
} // namespace shadowless_test
