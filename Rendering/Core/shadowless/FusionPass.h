// Shadowless: the inputs of the GPU fusion pass (Rendering/VolumeOpenGL2/glsl/
// shadowlessFusionFS.glsl), described without GL or VTK.
//
// The fusion shader reads about thirty uniforms and five textures. Both of its hosts,
// the VTK mapper (vtkOpenGLAmbientFieldVolumeMapper) and the VTK-free GL host
// (Rendering/GLHost), describe a frame as a FusionPassScene, call buildFusionPass() once
// and apply the resulting FusionPassInputs through a thin adapter (vtkShaderProgram and
// vtkTextureObject there, glUniform* and glTexImage* here). So every uniform's value is
// computed in one place: adding a uniform touches the shader and buildFusionPass() only.
// The shader's compile-time constants (the shading modes and ambient interpolations by
// name) come from the core's enum tables through fusionShaderConstants().
// Testing/Core/TestFusionPass checks both against the shader's declarations.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/Occupancy.h"
#include "shadowless/Volume.h"

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace shadowless
{
/// Clipping planes the shader takes (its in_clipPlanes array, MAX_CLIP_PLANES there).
constexpr int MaxClipPlanes = 6;

/// What both hosts have for one frame of the fusion pass. Pointers are borrowed: they
/// must outlive the FusionPassInputs built from the scene.
struct FusionPassScene
{
  /// The volume, float32 scalars (the values of its R32F texture), x fastest.
  VolumeView volume;
  bool linear = true; ///< linear scalar and table lookups (vtkVolumeProperty InterpolationType)

  /// The transfer table at this frame's sample distance: tableWidth colours (rgb) and
  /// step-corrected opacities (TransferTable::correctedOpacityTable) over [rangeMin, rangeMax].
  int tableWidth = 0;
  const float* colour = nullptr;
  const float* stepOpacity = nullptr;
  double rangeMin = 0.0;
  double rangeMax = 1.0;
  /// vtkVolumeProperty's gradient opacity (GradientOpacity.h): gradientTableWidth factors
  /// over the magnitudes [0, gradientMaxMagnitude]; nullptr when there is none (or it is
  /// 1 everywhere). The stencil follows from `volume` (its cellCentred too).
  const float* gradientOpacity = nullptr;
  int gradientTableWidth = 0;
  double gradientMaxMagnitude = 0.25;

  /// The ambient field as float32 (x fastest) on fieldGrid; nullptr when there is none
  /// (the shader reads it only where shadingReadsField(mode, dim1) holds).
  const float* field = nullptr;
  FieldGrid fieldGrid;
  FieldPrecision fieldPrecision = FieldPrecision::Float32;

  /// Empty-space skipping (computeOccupancy): 1 where a block of blockSize^3 points may
  /// hold opacity, x fastest.
  std::array<int, 3> blockDims{ 1, 1, 1 };
  int blockSize = DefaultOccupancyBlockSize;
  const std::uint8_t* occupied = nullptr;

  /// The view: the rays' NDC -> dataset matrix (ndcToDataMatrix) and the viewport, in
  /// window pixels.
  glm::dmat4 ndcToData{ 1.0 };
  std::array<int, 2> viewportOrigin{ 0, 0 };
  std::array<int, 2> viewportSize{ 1, 1 };
  /// Window depth of the opaque geometry, one value per viewport pixel (rows bottom to
  /// top); nullptr when the host fills the depth texture itself (VTK copies its
  /// framebuffer's depth).
  const float* depth = nullptr;

  double sampleDistance = 0.0; ///< resolved (resolveSampleDistance), dataset units
  double dim1 = limits::Dim1Default;
  double dim2 = limits::Dim2Default;
  double exposure = limits::ExposureDefault; ///< as RenderParams::exposure
  double earlyTermination = limits::EarlyTerminationThresholdDefault;
  ShadingMode mode = ShadingMode::Fusion;
  AmbientInterpolation interpolation = AmbientInterpolation::MaskedTrilinear;
  std::vector<glm::dvec4> clipPlanes; ///< dataset coordinates, at most MaxClipPlanes
  /// Clamp each pixel's colour to its opacity (valid premultiplied alpha) for hosts that
  /// composite 8-bit premultiplied images (ParaView under MPI, docs/distributed.md).
  bool clampColorToOpacity = false;
  CropRegion crop;                    ///< vtkVolumeMapper's cropping, dataset coordinates

  /// Key lights (KeyLights.h): at most limits::KeyLightsMax, each shadow on its own grid;
  /// each one's shadow volume is the texture in_shadow<k> (a 1-texel volume of 1 for a
  /// headlight and an unused slot), re-uploaded when shadowVersions[k] changes.
  std::vector<KeyLight> keyLights;
  std::array<unsigned long, limits::KeyLightsMax> shadowVersions{};
  bool shade = false; ///< vtkVolumeProperty Shade
  Material material;
  TransmittedReading transmitted = TransmittedReading::Headlight;
  /// The interface weight of the Schlick reading: InterfaceWeight::forRange of the
  /// volume's finite range (the host knows it; the pass does not scan the data).
  InterfaceWeight interfaceWeight;

  /// Change counters of the texels, for a host that keeps textures between frames (the
  /// VTK mapper re-uploads a texture only when its counter, size, format or filter
  /// changed); a host that uploads every frame leaves them at 0.
  unsigned long scalarsVersion = 0;
  unsigned long tableVersion = 0;
  unsigned long fieldVersion = 0;
  unsigned long occupancyVersion = 0;
};

/// The GLSL type of a uniform (samplers are FusionTextures).
enum class UniformType
{
  Int,
  Float,
  Vec2,
  Vec3,
  Vec4,
  Mat4
};
/// "int", "float", "vec2", "vec3", "vec4", "mat4".
const char* glslTypeName(UniformType t);
/// Floats per element: 1, 1, 2, 3, 4, 16.
int componentCount(UniformType t);

/// One uniform of the shader, as its host sets it.
struct FusionUniform
{
  std::string name; ///< as declared in the shader
  UniformType type = UniformType::Float;
  int arraySize = 0;         ///< the declared array length; 0 for a plain uniform
  int intValue = 0;          ///< UniformType::Int
  std::vector<float> values; ///< float types: componentCount() per element, mat4 column-major

  /// Elements to set: 1 for a plain uniform; for an array, those given (0: leave it unset).
  int elementCount() const;
};

/// Texel formats of the fusion textures (OpenGL internal formats of the same name).
enum class TexelFormat
{
  R32F,    ///< float data
  R16F,    ///< float data, stored as half floats
  RG32F,   ///< float data, 2 per texel
  RG16F,   ///< float data, 2 per texel, stored as half floats
  RGBA32F, ///< float data, 4 per texel
  R8,      ///< bytes, normalised (255 reads as 1)
  Depth    ///< window depth: float data, or filled by the host (data == nullptr)
};

/// One texture of the shader: filtered as `linear` says, clamped to its edges, one level.
struct FusionTexture
{
  std::string sampler;  ///< the sampler uniform
  int unit = 0;         ///< its texture unit (the GL host binds here; VTK assigns its own)
  int dimensions = 3;   ///< 2 or 3
  std::array<int, 3> size{ 1, 1, 1 }; ///< texels per axis (1 on the third axis of a 2D one)
  TexelFormat format = TexelFormat::R32F;
  bool linear = false;
  const void* data = nullptr; ///< x fastest; nullptr only for a Depth filled by the host
  unsigned long version = 0;  ///< changes whenever the texels change (FusionPassScene)
  /// `data` holds one float V per texel of an RG texture whose texels are (V m, m),
  /// m = V > DefaultZeroThreshold: the host uploads uploadTexels() (the field of masked
  /// trilinear interpolation, which the linear filter then computes in one fetch).
  bool maskedPairs = false;
};

/// Channels per texel of a format (1, 2 or 4; a Depth texel is 1).
int texelComponents(TexelFormat f);

/**
 * The ambient field's texels for masked trilinear interpolation in one filtered fetch:
 * (V m, m) per cell, m = 1 where V > zeroThreshold (the corners Interpolation.h counts as
 * valid), else 0 with V m = 0. Linear filtering gives sum w V m and sum w m, whose ratio
 * is interpolateMaskedTrilinear (docs/mapper.md, "The fusion pass").
 */
std::vector<float> maskedFieldTexels(const float* values, std::size_t count, float zeroThreshold);

/// What a host passes to glTexImage for `t`: t.data, or for maskedPairs the texels of
/// maskedFieldTexels, made in `scratch` (free it after the upload).
const void* uploadTexels(const FusionTexture& t, std::vector<float>& scratch);

/// Everything the fusion pass sets for one frame. Owns the texels it converted (the
/// interleaved table, the occupancy bytes), so it moves but does not copy.
struct FusionPassInputs
{
  std::vector<FusionUniform> uniforms;
  std::vector<FusionTexture> textures;

  FusionPassInputs() = default;
  FusionPassInputs(FusionPassInputs&&) = default;
  FusionPassInputs& operator=(FusionPassInputs&&) = default;
  FusionPassInputs(const FusionPassInputs&) = delete;
  FusionPassInputs& operator=(const FusionPassInputs&) = delete;

  /// The uniform or texture of that name; nullptr when there is none.
  const FusionUniform* uniform(const std::string& name) const;
  const FusionTexture* texture(const std::string& sampler) const;

  std::vector<float> tableTexels;         ///< RGBA: colour and step opacity per entry
  std::vector<std::uint8_t> occupancyTexels; ///< 255 where occupied, else 0
};

/**
 * The fusion pass's uniforms and textures for a scene, each value computed here once
 * for both hosts. Throws std::invalid_argument naming the input, the value and the limit
 * for a scene the shader cannot draw (non-float32 scalars, a missing table, field or
 * occupancy grid, a sample distance <= 0, an empty viewport, more than MaxClipPlanes).
 */
FusionPassInputs buildFusionPass(const FusionPassScene& scene);

/**
 * Empty when the 3D textures of a volume of volumeDims points (and of a field of
 * fieldDims cells, when given) fit maxSize texels per axis (GL_MAX_3D_TEXTURE_SIZE),
 * else "the volume is 600x1x1; this GL's 3D textures are limited to 512 per axis". The
 * occupancy grid is always smaller than the volume. A host checks before it converts
 * or uploads anything.
 */
std::string oversizedTextureError(
  const std::array<int, 3>& volumeDims, const std::array<int, 3>* fieldDims, int maxSize);

/// A compile-time constant of the shader: a #define with a core enum's value.
struct FusionShaderConstant
{
  std::string name;
  int value;
};
/// The shader's constants: every entry of shadingModeSpec() and ambientInterpolationSpec()
/// (Enums.h) as SHADING_<the mapper's name> and AMBIENT_<the mapper's name> with its
/// value (SHADING_PLAIN_DVR 3, AMBIENT_TRILINEAR 2), every entry of
/// transmittedReadingSpec() as TRANSMITTED_<the mapper's name> (TRANSMITTED_LAMBERT 2), MAX_CLIP_PLANES
/// and MAX_KEY_LIGHTS.
const std::vector<FusionShaderConstant>& fusionShaderConstants();

/// The line of the shader that fusionShaderSource() replaces with the constants.
constexpr const char* FusionConstantsMarker = "//SHADOWLESS::Constants::Dec";

/**
 * The fusion shader text both hosts compile: `glsl` (shadowlessFusionFS.glsl) with its
 * FusionConstantsMarker line replaced by one #define per constant. Throws
 * std::logic_error when the text has no marker.
 */
std::string fusionShaderSource(const std::string& glsl);
} // namespace shadowless
