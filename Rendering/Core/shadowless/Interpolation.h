// Shadowless: ambient-field interpolation at render time (Eq 13, algorithm.md A14).
#pragma once

#include "shadowless/AmbientField.h"

#include <glm/vec3.hpp>

#include <string>

namespace shadowless
{
enum class AmbientInterpolation
{
  /// Eq 13: inverse-distance weights (p = 1) over the 8 corners of the cell-centre
  /// lattice cell containing P, zero-valued corners excluded from both sums.
  InverseDistance,
  /// Trilinear weights over the non-zero corners only, renormalised (continuous
  /// where Eq 13 is not; recommended for view consistency, algorithm.md 2.3).
  MaskedTrilinear,
  /// Plain trilinear (zeros included); only for comparisons (it darkens surfaces).
  Trilinear
};
const char* interpolationName(AmbientInterpolation m);
AmbientInterpolation interpolationFromName(const std::string& name);

/// The eight corner values around a continuous cell index g (cell centres at
/// integers), clamped to the grid, and g's fractional position in that lattice cell.
struct CornerValues
{
  float L[8];         ///< corner c = dx + 2 dy + 4 dz
  glm::dvec3 f;       ///< fractional position in [0, 1]^3
  glm::dvec3 h{ 1.0 }; ///< cell size, so that distances are in dataset units
};

/// Eq 13 on eight corners. zeroThreshold is eps_z (1e-3 * V_norm by default).
float interpolateInverseDistance(const CornerValues& c, float zeroThreshold, double power = 1.0);
float interpolateMaskedTrilinear(const CornerValues& c, float zeroThreshold);
float interpolateTrilinear(const CornerValues& c);

/// Default eps_z of Eq 13.
constexpr float DefaultZeroThreshold = 1e-3f * 0.5f;

/// Gather the corners of a field around dataset point p.
CornerValues gatherCorners(const AmbientField& field, const glm::dvec3& p);
/// Interpolate the field at dataset point p.
float interpolateField(const AmbientField& field, const glm::dvec3& p, AmbientInterpolation mode,
  float zeroThreshold = DefaultZeroThreshold);

/**
 * The dilated render copy V' (algorithm.md 2.2.4): every zero cell with a non-zero
 * 26-neighbour gets the inverse-distance average of its non-zero neighbours, so that a
 * single hardware trilinear fetch of V' behaves like Eq 13 near surfaces.
 */
AmbientField dilateField(const AmbientField& field, float zeroThreshold = DefaultZeroThreshold);
} // namespace shadowless
