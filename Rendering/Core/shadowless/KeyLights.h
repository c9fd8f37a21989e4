// Shadowless: key lights with shadows, and the readings of the transmitted term that
// carry shape (issue 13; algorithm.md 2.5, the paper's section 6.5.1).
//
// A key light is a directional light (a vtkLight: direction, colour x intensity) whose
// shadow is a transmittance volume on the field grid, swept like the field for one
// collimated light (Sweep.cpp, the same sweep): T_l(x) is the light's transmittance
// from outside the volume to x. The fusion of Eq 15 becomes
//
//   rgb = c (dim1 Ahat + sum_l col_l T_l s_l + dim2 (1 - A) r) + sum_l col_l T_l spec_l
//
// with s_l = 1 and spec_l = 0 when Shade is off (isotropic), and with Shade on
// s_l = Ka + Kd |n.l| and spec_l = Ks |n.h|^p (two-sided Blinn-Phong on the unit scalar
// gradient n, vtkVolumeProperty's Ambient, Diffuse, Specular and SpecularPower); r is the
// transmitted reading (1, Schlick at F0 = 0, Lambert). A headlight (a light at the
// camera) needs no volume: its shadow along the view ray is the ray's own transmittance
// 1 - A, exactly. The CPU ray caster (FusionRayCaster.cpp) and the fusion shader apply
// these functions; the shader's copy is checked against them by the GPU = CPU tests.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"

#include <glm/vec3.hpp>

#include <string>
#include <vector>

namespace shadowless
{
/// The readings of Eq 14's transmitted term (Enums.h, transmittedReadingSpec()).
enum class TransmittedReading
{
  Headlight, ///< 1 - A: the paper's reading, no shape cue
  Schlick,   ///< (1 - A)(1 - g (1 - |n.v|)^5): Schlick at F0 = 0, g the interface weight
  Lambert    ///< (1 - A)|n.v|: a Lambert headlight on the scalar gradient
};
const char* transmittedReadingName(TransmittedReading r);
/// Throws std::invalid_argument naming the value and the known names.
TransmittedReading transmittedReadingFromName(const std::string& name);

/// The gradient of the scalars at a sample, reduced to what the shading reads.
struct SurfacePoint
{
  glm::dvec3 normal{ 0.0 }; ///< unit gradient (sign irrelevant: the shading is two-sided)
  bool hasNormal = false;   ///< false where the gradient is zero or not finite
  double weight = 0.0;      ///< the interface weight g (InterfaceWeight)
};
SurfacePoint surfacePoint(const glm::dvec3& gradient, const InterfaceWeight& interfaceWeight);

/// What the reading multiplies 1 - A by at a sample seen along toEye (unit, towards the
/// eye): 1; 1 - g (1 - |n.v|)^5; |n.v|. Where the sample has no normal, |n.v| counts as 1.
double transmittedFactor(TransmittedReading reading, const SurfacePoint& s, const glm::dvec3& toEye);

/// vtkVolumeProperty's lighting coefficients (its defaults).
struct Material
{
  double ambient = 0.1;
  double diffuse = 0.7;
  double specular = 0.2;
  double specularPower = 10.0;
  /// Throws std::invalid_argument unless the coefficients lie in [0, 1] and the power in
  /// [0, 128] (vtkVolumeProperty's clamps).
  void validate() const;
};

/// One key light's response at a sample: s_l (multiplies the albedo) and spec_l (added).
struct LightResponse
{
  double diffuse = 1.0;
  double specular = 0.0;
};
/// Shade off: isotropic (1, 0). Shade on: Ka + Kd |n.l| and Ks |n.h|^p, h the half vector
/// of toLight and toEye; a sample without a normal counts as facing the light (Ka + Kd, 0).
LightResponse keyLightResponse(bool shade, const Material& material, const SurfacePoint& s,
  const glm::dvec3& toLight, const glm::dvec3& toEye);

/// A key light's shadow: the transmittance T from outside the volume to each cell of the
/// field grid along the light, excluding the cell's own opacity (the sweep's incident
/// light, Eq 11, for one light of intensity 1 with a disc covering the grid): half a slab
/// of bias towards the light, so that a lit surface does not shadow itself.
struct ShadowVolume
{
  FieldGrid grid;
  glm::dvec3 omega{ 0.0, 0.0, 1.0 }; ///< unit, dataset coordinates, towards the light
  std::vector<float> transmittance;  ///< one value per cell, x fastest
  double seconds = 0.0;              ///< the sweep's wall time

  /// Trilinear on the cell centres, clamped to the grid (GL linear filtering with clamp
  /// to edge, what the shader's texture() returns).
  double at(const glm::dvec3& p) const;
};

/// The medium the shadows are swept through: the volume classified on the field grid of
/// `divisor` (1, 2 or 4), as the field's precompute classifies it. Recompute it when the
/// opacity or the data change, never when a light moves.
ClassifiedMedium classifyShadowMedium(
  const VolumeView& volume, const TransferTable& table, int divisor, int threads = 0);

/// One key light's shadow along omega (unit, towards the light; normalised here), by
/// the field's sweep (detail::sweepLights with a one-light rig). Throws
/// std::invalid_argument for a zero or non-finite direction.
ShadowVolume computeShadowVolume(const ClassifiedMedium& medium, const glm::dvec3& omega, int threads = 0);

/// A key light of a render (RenderParams::keyLights).
struct KeyLight
{
  glm::dvec3 direction{ 0.0, 0.0, 1.0 }; ///< unit, dataset coordinates, towards the light
  glm::dvec3 color{ 1.0 };               ///< the light's colour times its intensity
  /// A light at the camera: its direction is the ray's, towards the eye, and its shadow the
  /// ray's transmittance 1 - A (no volume). Otherwise `shadow` must be set.
  bool headlight = false;
  const ShadowVolume* shadow = nullptr; ///< borrowed
};

/// What a frame's lighting adds to the fusion, as a host (the VTK mapper) gathers it; the
/// CPU ray caster's RenderParams and the fusion pass's FusionPassScene take these fields.
struct KeyLightFrame
{
  std::vector<KeyLight> lights;
  /// Per light, a counter that changes whenever its shadow volume changes (texture uploads).
  std::vector<unsigned long> versions;
  bool shade = false;
  Material material;
  TransmittedReading transmitted = TransmittedReading::Headlight;
  InterfaceWeight interfaceWeight;
};

/// Throws std::invalid_argument naming the first bad key light: more than
/// limits::KeyLightsMax, a non-finite or negative colour, a zero direction, a missing
/// shadow volume, or one on a grid other than `grid` (when given).
void validateKeyLights(const std::vector<KeyLight>& lights, const FieldGrid* grid = nullptr);

/// A direction from azimuth and elevation in degrees, relative to a view (the command
/// line's --key-light): azimuth 0 and elevation 0 point towards the eye, positive
/// azimuth turns towards `right`, positive elevation towards `up` (vtkLight's
/// SetDirectionAngle convention, in that frame).
glm::dvec3 directionFromAngles(double azimuth, double elevation, const glm::dvec3& toEye, const glm::dvec3& up);
} // namespace shadowless
