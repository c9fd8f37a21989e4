// Shadowless: vtkVolumeProperty's gradient opacity, as VTK 9.2's GPU ray caster applies it
// (vtkVolumeShaderComposer.h, computeGradient and computeGradientOpacity; docs/core.md,
// "Gradient opacity").
//
// The one rule for the CPU ray caster, the field's classification, the reference renderer
// and the key lights' shadow media; the fusion shader's gradientOpacityAt mirrors it with
// the uniforms buildFusionPass takes from GradientStencil (tested equal through the CPU
// caster vs GPU images).
#pragma once

#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace shadowless
{
/**
 * Where and how VTK differentiates the scalars. VTK fetches the scalar texture at
 * p +- in_cellStep along each index axis, in_cellStep = 1 / (extent_a) in texture
 * coordinates: for point data N_a texels over N_a - 1 intervals, so the offset is
 * N_a / (N_a - 1) point spacings (not one); for cell data one cell. It takes the
 * difference of the two values in data units, divides by 2 spacing_a / avgSpacing
 * (avgSpacing the mean of the three spacings) and returns the length: the gradient in
 * data units per average spacing (not per dataset unit). An axis of one point has no
 * gradient (its two fetches clamp to the same texel).
 */
struct GradientStencil
{
  glm::dvec3 offset{ 0.0 }; ///< dataset units, per axis
  glm::dvec3 weight{ 0.0 }; ///< avgSpacing / (2 spacing_a); 0 on an axis of one point

  static GradientStencil forVolume(const VolumeView& volume);
};

/// The gradient magnitude at p by VTK's rule (GradientStencil), `sample` the scalar at a
/// dataset point as the renderer samples it (trilinear or nearest, clamped to the edges).
/// NaN where a neighbour is NaN; +inf where one is infinite.
template <typename Sample>
double gradientMagnitude(const Sample& sample, const glm::dvec3& p, const GradientStencil& stencil)
{
  glm::dvec3 d(0.0);
  for (int a = 0; a < 3; ++a)
  {
    if (stencil.weight[a] > 0.0)
    {
      glm::dvec3 o(0.0);
      o[a] = stencil.offset[a];
      d[a] = (sample(p + o) - sample(p - o)) * stencil.weight[a];
    }
  }
  return glm::length(d);
}

/// The gradient opacity factor at p: the table at gradientMagnitude (VTK multiplies the
/// sample's step-corrected opacity by it).
template <typename Sample>
float gradientOpacityAt(const Sample& sample, const glm::dvec3& p, const GradientStencil& stencil,
  const GradientOpacityTable& table, bool linear)
{
  return table.factor(gradientMagnitude(sample, p, stencil), linear);
}

/**
 * The gradient opacity factor at every point of the volume (x fastest), VTK's gradient
 * with trilinear fetches and the linear table lookup: what the field's classification,
 * the key lights' shadow media and the reference renderer interpolate at their
 * sub-samples (one float per point, computed once per precompute and only when the table
 * is enabled).
 */
std::vector<float> gradientOpacityVolume(const VolumeView& volume, const GradientOpacityTable& table, int threads);

/// Bytes gradientOpacityVolume() holds for a volume: one float per point.
double gradientOpacityVolumeBytes(const VolumeView& volume);

/**
 * ln(1 - alpha g) / unit, the log transmittance per unit length of an opacity alpha per
 * unit distance scaled by a gradient opacity factor g, given logAlpha = ln(1 - alpha) /
 * unit as the table holds it: exactly logAlpha where g >= 1 and 0 where g <= 0, so a
 * factor of 0 or 1 classifies as the scalar table alone would. The field and the
 * reference renderer's shadow rays read the gradient opacity through it.
 */
template <typename Real>
inline Real modulatedLogTransmittance(Real logAlpha, Real alpha, Real g, Real unit)
{
  if (!(g < Real(1)))
  {
    return logAlpha;
  }
  if (!(g > Real(0)) || !(alpha > Real(0)))
  {
    return Real(0);
  }
  const Real ag = alpha * g;
  return ag >= Real(1) ? Real(-1e30) : std::max(std::log1p(-ag) / unit, Real(-1e30));
}
} // namespace shadowless
