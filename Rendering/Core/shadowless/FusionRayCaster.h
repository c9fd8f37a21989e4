// Shadowless: the CPU reference of the fusion ray caster (Eqs 13 to 16, algorithm.md 2.3).
//
// It follows VTK 9.2's vtkGPUVolumeRayCastMapper conventions (vtk-volume-conventions.md):
// rays through pixel centres, the first sample one step inside the box, a step of
// SampleDistance in dataset units, TF tables over the data range with texel-centre
// lookup, opacity corrected against the unit distance, premultiplied front-to-back
// compositing, early termination. It is the reference the GPU shader is checked against.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/CutRegion.h"
#include "shadowless/Interpolation.h"
#include "shadowless/KeyLights.h"
#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>
#include <glm/vec3.hpp>

#include <string>
#include <vector>

namespace shadowless
{
/// A 4x4 matrix given row-major (vtkMatrix4x4::GetData(), a Python list) as GLM's
/// column-major one. The one conversion for the mappers and the Python module.
glm::dmat4 matrixFromRowMajor(const double* rowMajor);

/// A VTK-style camera, in dataset coordinates.
struct Camera
{
  glm::dvec3 position{ 0.0, 0.0, 1.0 };
  glm::dvec3 focalPoint{ 0.0 };
  glm::dvec3 viewUp{ 0.0, 1.0, 0.0 };
  double viewAngle = 30.0; ///< vertical, degrees (perspective)
  bool parallel = false;
  double parallelScale = 1.0; ///< half the viewport height (orthographic)
  double nearPlane = 0.0;     ///< both 0: fitted to the box
  double farPlane = 0.0;
  /// When set, the world -> NDC matrix to use as is (e.g. VTK's composite projection
  /// transform, column-vector convention), instead of the one built from the fields above.
  bool useWorldToNdc = false;
  glm::dmat4 worldToNdc{ 1.0 };

  /// A camera looking at the box's centre like vtkRenderer::ResetCamera, then
  /// vtkCamera::Azimuth and Elevation (degrees) about the focal point.
  static Camera framing(const Box& box, double azimuth, double elevation, double viewAngle = 30.0);
  glm::dmat4 viewMatrix() const;
  glm::dmat4 projectionMatrix(double aspect, double nearZ, double farZ) const;
};

enum class ShadingMode
{
  Fusion,          ///< Eq 15: c (dim1 Ahat + dim2 L_I)
  AmbientOnly,     ///< dim2 treated as 0 (Fig 11 ablation)
  TransmittedOnly, ///< dim1 treated as 0 (Fig 11 ablation)
  PlainDVR         ///< emission-absorption: c alone (L_I held at 1, no ambient)
};
/// The mode's name in Enums.h's table ("fusion", "ambient", "transmitted", "dvr").
const char* shadingModeName(ShadingMode m);
/// Throws std::invalid_argument naming the value and the known names.
ShadingMode shadingModeFromName(const std::string& name);

/**
 * How the samples of a ray make a pixel: vtkVolumeMapper's blend modes, with VTK's values
 * (the mapper static_asserts them). Only Composite is lit by the field: the intensity
 * projections (maximum, minimum, average, additive) take no lighting at all, and the
 * VTK mapper draws them with VTK's own ray caster (docs/mapper.md, "Blend modes").
 */
enum class BlendMode
{
  Composite = 0,
  MaximumIntensity = 1,
  MinimumIntensity = 2,
  AverageIntensity = 3,
  Additive = 4,
  Isosurface = 5,
  Slice = 6
};

/**
 * Whether a render reads the ambient field: exactly when the samples are composited
 * (BlendMode::Composite), the mode uses the ambient term (Fusion, AmbientOnly) and its
 * weight dim1 (Eq 15) is above 0. The one rule for the CPU ray caster, the mapper, the GL
 * host and the Python module; TransmittedOnly, PlainDVR, dim1 = 0 and every other blend
 * mode render without a field.
 */
bool shadingReadsField(ShadingMode mode, double dim1, BlendMode blend = BlendMode::Composite);

/**
 * The scale the final colour of a pixel gets before it is composited over the
 * background: `exposure` in the lit modes, 1 in PlainDVR (the unlit image the lighting is
 * compared with). The one rule for the CPU ray caster and the shader's in_exposure.
 */
double effectiveExposure(ShadingMode mode, double exposure);

struct RenderParams
{
  int width = 256;
  int height = 256;
  double dim1 = limits::Dim1Default;
  double dim2 = limits::Dim2Default;
  double exposure = limits::ExposureDefault; ///< scale on C before the background (effectiveExposure)
  double sampleDistance = limits::SampleDistanceDefault; ///< 0: automatic (resolveSampleDistance)
  double earlyTermination = limits::EarlyTerminationThresholdDefault;
  ShadingMode mode = ShadingMode::Fusion;
  /// Masked trilinear by default: continuous, where Eq 13 (InverseDistance) shows ring
  /// artifacts on curved surfaces and a larger view-to-view spread (docs/core.md).
  AmbientInterpolation interpolation = AmbientInterpolation::MaskedTrilinear;
  bool linearScalars = true; ///< vtkVolumeProperty InterpolationType linear (else nearest)
  glm::dvec3 background{ 0.0 };
  int threads = 0;
  /// World to dataset transform (inverse of the vtkVolume matrix); identity by default.
  glm::dmat4 worldToData{ 1.0 };
  /// Optional per-pixel window depth in [0, 1] (rows bottom to top) of opaque geometry:
  /// rays stop there, as VTK's mapper stops at the depth buffer. Empty: no geometry.
  std::vector<float> depth;
  /// Clipping planes in dataset coordinates (a, b, c, d): samples with
  /// a x + b y + c z + d < 0 are cut away (VTK keeps the side the normal points to).
  std::vector<glm::dvec4> clipPlanes;
  /// vtkVolumeMapper's cropping in dataset coordinates: samples in a region it removes
  /// are skipped, as vtkOpenGLGPUVolumeRayCastMapper skips them. Off by default.
  CropRegion crop;

  /// Key lights (KeyLights.h): shadowed directional lights added to the fusion, each
  /// shadow volume on the field grid; empty: none (Eq 15 as the paper has it).
  std::vector<KeyLight> keyLights;
  /// vtkVolumeProperty Shade: the key lights shade with Blinn-Phong on the scalar
  /// gradient (material's coefficients) instead of isotropically.
  bool shade = false;
  Material material;
  /// The reading of the transmitted term (Eq 14); the paper's 1 - A by default.
  TransmittedReading transmitted = TransmittedReading::Headlight;

  void validate() const;
};

/// Float RGBA image, rows bottom to top (OpenGL order), composited over the
/// background: rgb = C + (1 - A) bg, a = A.
struct Image
{
  int width = 0;
  int height = 0;
  std::vector<float> rgba;
  float* pixel(int x, int y) { return &rgba[4 * (static_cast<std::size_t>(y) * width + x)]; }
  const float* pixel(int x, int y) const { return &rgba[4 * (static_cast<std::size_t>(y) * width + x)]; }
};

struct RenderStats
{
  double seconds = 0.0;
  std::uint64_t samples = 0;
  double sampleDistance = 0.0;
};

/**
 * The ray-casting step: `requested` when above 0, else automatic: half the smallest
 * in-plane spacing (Dr = h/2, algorithm.md 2.0), but at most the thinnest extent of the
 * volume's point box over limits::SamplesAcrossThinnestExtent, so that a slab thinner
 * than h/2 still gets samples. The one rule for the CPU ray caster, the mapper, the GL
 * host and the command line's statistics.
 */
double resolveSampleDistance(const VolumeView& volume, double requested);

/**
 * The NDC -> dataset matrix of the rays (column vectors): pixel centres unprojected at
 * NDC z = -1 and 1 give each ray's ends. Uses camera.worldToNdc as is when
 * camera.useWorldToNdc, else the camera's view and projection with the clipping range
 * fitted to `box` (the volume's point box) when nearPlane/farPlane are not both set;
 * params.width / height give the aspect, params.worldToData the volume's placement.
 * One implementation for the CPU ray caster and the GL host's shader uniforms.
 */
glm::dmat4 ndcToDataMatrix(const Box& box, const Camera& camera, const RenderParams& params);

/**
 * Throws std::invalid_argument naming the first input a fusion render cannot take: the
 * volume, the parameters, a missing field where shadingReadsField, an empty table, a
 * depth image of the wrong size. The CPU ray caster and the GL host check with it.
 */
void checkRenderInputs(
  const VolumeView& volume, const TransferTable& table, const AmbientField* field, const RenderParams& params);

/**
 * Render. field may be null where shadingReadsField(params.mode, params.dim1) is false.
 * Throws std::invalid_argument on bad inputs.
 */
Image renderFusion(const VolumeView& volume, const TransferTable& table, const AmbientField* field,
  const Camera& camera, const RenderParams& params, RenderStats* stats = nullptr);
} // namespace shadowless
