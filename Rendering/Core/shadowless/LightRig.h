// Shadowless: the shadowless-lamp light rig (Eq 6, algorithm.md 2.1).
#pragma once

#include "shadowless/Volume.h"

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace shadowless
{
enum class LightSet
{
  /// N/2 golden-angle points on the upper hemisphere, relaxed by Coulomb repulsion
  /// with their antipodes, plus the antipodes: every open hemisphere holds N/2 lights,
  /// so every exposed flat surface sees the same number ("shadowless"). Odd N adds one
  /// light at +z to the (N-1)/2 pairs.
  Antipodal,
  /// The plain Fibonacci sphere z_i = 1 - (2i + 1)/N.
  Fibonacci
};

const char* lightSetName(LightSet set);
/// "antipodal" or "fibonacci"; throws std::invalid_argument otherwise.
LightSet lightSetFromName(const std::string& name);

/// The axis of v's largest component in magnitude (0, 1 or 2; ties go to the lower
/// axis): the axis along which the sweep orders a light's slices (algorithm.md 2.2.2).
inline int dominantAxis(const glm::dvec3& v)
{
  int a = 0;
  for (int k = 1; k < 3; ++k)
  {
    if (std::abs(v[k]) > std::abs(v[a]))
    {
      a = k;
    }
  }
  return a;
}

/// Unit vectors omega_j from the centre towards each light, deterministic.
std::vector<glm::dvec3> sphereDirections(int n, LightSet set);

/**
 * Directions given in the world (the physical frame, VolumeView::direction) taken into
 * the dataset frame the sweep works in: D^-1 w, normalised. The light rig and the
 * reference's gather directions are generated in the world and brought in here, so that
 * the ambient field belongs to the anatomy and not to the order a file stores its axes
 * in: a flipped, permuted or oblique file gets the same lights in the world as the axial
 * one (a mirroring D gives the mirrored set in the dataset frame). The identity returns
 * `world` unchanged, to the bit.
 */
std::vector<glm::dvec3> worldToDataset(const std::vector<glm::dvec3>& world, const glm::dmat3& direction);

struct DiscLight
{
  glm::dvec3 omega;     ///< unit vector from the centre to the light
  glm::dvec3 direction; ///< propagation direction, -omega
  glm::dvec3 position;  ///< P_j = R_center + R_radius omega_j (Eq 6)
  glm::dvec3 u, v;      ///< orthonormal basis of the disc plane
};

/**
 * N collimated disc lights on the circumscribed sphere of a box, each of radius
 * discRadiusScale * R_radius in the tangent plane, emitting intensity 1 along -omega
 * (algorithm.md A3).
 */
class LightRig
{
public:
  /// The set's `count` directions fixed to the world: worldToDataset(sphereDirections(count,
  /// set), direction), with `direction` the volume's (VolumeView::direction).
  LightRig(int count, LightSet set, double discRadiusScale, const Box& box, const glm::dmat3& direction);
  /// Lights along given unit directions omega in the dataset frame (the key lights' shadow
  /// sweeps, KeyLights.h: the host gives their directions in that frame).
  LightRig(const std::vector<glm::dvec3>& omegas, double discRadiusScale, const Box& box);

  int count() const { return static_cast<int>(this->Lights.size()); }
  const DiscLight& light(int j) const { return this->Lights[j]; }
  const std::vector<DiscLight>& lights() const { return this->Lights; }
  glm::dvec3 center() const { return this->Center; }
  double boundingRadius() const { return this->BoundingRadius; }
  double discRadius() const { return this->DiscRadius; }
  LightSet set() const { return this->Set; }
  /// Whether point p (dataset coordinates) lies in the beam of light j.
  bool covers(int j, const glm::dvec3& p) const;

private:
  std::vector<DiscLight> Lights;
  glm::dvec3 Center{ 0.0 };
  double BoundingRadius = 0.0;
  double DiscRadius = 0.0;
  LightSet Set = LightSet::Antipodal;
};
} // namespace shadowless
