// Shadowless: a non-owning view of a scalar volume (point data on a regular grid).
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace shadowless
{
enum class ScalarType
{
  UInt8,
  Int16,
  UInt16,
  Int32,
  Float32,
  Float64
};

const char* scalarTypeName(ScalarType type);

/// An axis-aligned box in dataset coordinates.
struct Box
{
  glm::dvec3 min{ 0.0 };
  glm::dvec3 max{ 0.0 };
  glm::dvec3 center() const { return 0.5 * (min + max); }
  glm::dvec3 size() const { return max - min; }
  /// Radius of the circumscribed sphere (R_radius of Eq 6).
  double radius() const;
};

/// Entry and exit distances t0 < t1 of the ray o + t d through box b (t may be negative:
/// the caller clamps to its own start); false when the ray misses it.
bool clipRayToBox(const Box& b, const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1);

/**
 * A view of a single-component scalar volume: dims, anisotropic spacing and origin, as
 * vtkImageData point data (x fastest). The data are not copied and must outlive the view.
 *
 * Non-finite scalars (NaN, Inf) are allowed: every classification treats them as
 * transparent.
 */
struct VolumeView
{
  const void* data = nullptr;
  ScalarType type = ScalarType::Float32;
  std::array<int, 3> dims{ 0, 0, 0 };
  glm::dvec3 spacing{ 1.0 };
  glm::dvec3 origin{ 0.0 };
  /// The values are cell data (at cell centres, as the VTK mapper passes them): only
  /// the gradient's VTK stencil reads it (GradientOpacity.h).
  bool cellCentred = false;
  /// The image's direction matrix: column a is index axis a in the world, the physical
  /// frame (vtkImageData's DirectionMatrix, ITK's Direction; LPS for a medical file).
  /// Everything in the core works in the dataset frame, origin + spacing * index, without
  /// it; only what must not depend on the order a file stores its axes in reads it: the
  /// directions of the light rig and of the reference's gather (worldToDataset,
  /// LightRig.h) and the in-plane spacing (inPlaneSpacing). The identity by default;
  /// validateGrid() asks it to be finite and invertible.
  glm::dmat3 direction{ 1.0 };

  std::size_t pointCount() const
  {
    return static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  }
  /// Throws std::invalid_argument naming the field, the value and the limit.
  void validate() const;
  /// The part of validate() about the grid alone: dims, spacing, origin.
  void validateGrid() const;
  /// Value at a linear point index, as double.
  double value(std::size_t index) const;
  /// Range of the finite values; {0, 0} when there are none.
  std::array<double, 2> finiteRange() const;
  /// The box the point samples span (first to last point), the ray caster's domain.
  /// An axis with a single point gets a slab one spacing thick, centred on it.
  Box pointBox() const;
  /// The box of the voxels as cells centred on the points (Eq 7's domain, the field's).
  Box cellBox() const;
  /// For each index axis, the world axis nearest to it (the largest component of its
  /// direction column, the lower axis on a tie); the index axes themselves (0, 1, 2)
  /// where that is no permutation (an axis at 45 degrees between two world axes).
  std::array<int, 3> nearestWorldAxes() const;
  /// The in-plane pixel spacing Ps of Eq 7 and of the automatic sample distance: the
  /// smaller spacing of the index axes nearest to world x and y, so that a file stored on
  /// permuted axes (a sagittal series) gets the Ps of the same volume stored axially. With
  /// the identity direction, min(spacing.x, spacing.y).
  double inPlaneSpacing() const;
};

/**
 * The spacing the Python API and the file readers accept: every axis in
 * [limits::SpacingMin, limits::SpacingMax] and the widest axis at most
 * limits::SpacingRatioMax times the thinnest. Throws std::invalid_argument naming the
 * axis, the value and the limit. VolumeView::validate asks less (finite and > 0): the
 * mappers take whatever spacing a VTK image has.
 */
void checkSpacing(const glm::dvec3& spacing);

/// Call f(const T* ptr) with the view's data cast to its element type.
template <typename F>
decltype(auto) dispatchScalars(const VolumeView& v, F&& f)
{
  switch (v.type)
  {
    case ScalarType::UInt8:
      return f(static_cast<const std::uint8_t*>(v.data));
    case ScalarType::Int16:
      return f(static_cast<const std::int16_t*>(v.data));
    case ScalarType::UInt16:
      return f(static_cast<const std::uint16_t*>(v.data));
    case ScalarType::Int32:
      return f(static_cast<const std::int32_t*>(v.data));
    case ScalarType::Float32:
      return f(static_cast<const float*>(v.data));
    case ScalarType::Float64:
    default:
      return f(static_cast<const double*>(v.data));
  }
}
} // namespace shadowless
