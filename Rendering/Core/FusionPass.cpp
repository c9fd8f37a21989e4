#include "shadowless/FusionPass.h"

#include "shadowless/Enums.h"
#include "shadowless/GradientOpacity.h"
#include "shadowless/Interpolation.h"
#include "shadowless/Limits.h"

#include <glm/gtc/type_ptr.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
namespace
{
/// The in_field texture when the shading reads no field: one zero texel, so that the
/// sampler still names a complete 3D texture.
const float NoFieldTexel = 0.0f;
/// Its version, never a host's counter value.
constexpr unsigned long NoFieldVersion = ~0ul;
/// The in_shadow<k> texture of a headlight or an unused slot: one texel, fully lit.
const float NoShadowTexel = 1.0f;
constexpr unsigned long NoShadowVersion = ~0ul - 1;
/// The in_gradientTable texture without a gradient opacity: one texel of 1 (never read).
const float NoGradientTexel = 1.0f;
/// The texture unit of in_gradientTable: after the five of addTextures and the shadows.
constexpr int GradientTableUnit = 5 + limits::KeyLightsMax;

std::string dimsText(const std::array<int, 3>& d)
{
  return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

void require(bool ok, const std::string& message)
{
  if (!ok)
  {
    throw std::invalid_argument(message);
  }
}

bool positive(const std::array<int, 3>& d)
{
  return d[0] >= 1 && d[1] >= 1 && d[2] >= 1;
}

/// Every input the shader reads, refused with a message naming the value and the limit.
void validate(const FusionPassScene& s)
{
  s.volume.validate();
  require(s.volume.type == ScalarType::Float32,
    std::string("the fusion pass's scalars are ") + scalarTypeName(s.volume.type) +
      "; they must be float32 (the R32F texture's values)");
  require(s.tableWidth >= 1 && s.colour && s.stepOpacity,
    "the fusion pass's transfer table has " + std::to_string(s.tableWidth) + " entries; it needs at least 1");
  require(std::isfinite(s.rangeMin) && std::isfinite(s.rangeMax) && s.rangeMax > s.rangeMin,
    "the fusion pass's table range [" + std::to_string(s.rangeMin) + ", " + std::to_string(s.rangeMax) +
      "] is empty or not finite");
  require(!s.field || positive(s.fieldGrid.dims),
    "the ambient field's grid is " + dimsText(s.fieldGrid.dims) + "; it needs at least one cell per axis");
  require(s.occupied && positive(s.blockDims) && s.blockSize >= 1,
    "the occupancy grid is " + dimsText(s.blockDims) + " blocks of " + std::to_string(s.blockSize) +
      " points; it needs at least one block of at least 1 point");
  require(s.viewportSize[0] >= 1 && s.viewportSize[1] >= 1,
    "the viewport is " + std::to_string(s.viewportSize[0]) + "x" + std::to_string(s.viewportSize[1]) +
      " pixels; it needs at least 1x1");
  require(std::isfinite(s.sampleDistance) && s.sampleDistance > 0.0,
    "the sample distance is " + std::to_string(s.sampleDistance) + "; it must be finite and greater than 0");
  checkParameter("Exposure", s.exposure);
  require(s.clipPlanes.size() <= static_cast<std::size_t>(MaxClipPlanes),
    "there are " + std::to_string(s.clipPlanes.size()) + " clipping planes; the shader takes at most " +
      std::to_string(MaxClipPlanes));
  validateKeyLights(s.keyLights);
  s.material.validate();
}

/// Whether the shader reads the ambient field: the shading asks for it and there is one.
bool readsField(const FusionPassScene& s)
{
  return s.field && shadingReadsField(s.mode, s.dim1);
}

/// Appends uniforms, converting to the float and int values GL receives.
class UniformList
{
public:
  explicit UniformList(std::vector<FusionUniform>& out)
    : Out(out)
  {
  }
  void integer(const char* name, int v) { this->add(name, UniformType::Int, {}).intValue = v; }
  void real(const char* name, double v) { this->add(name, UniformType::Float, { static_cast<float>(v) }); }
  void vec2(const char* name, const std::array<int, 2>& v)
  {
    this->add(name, UniformType::Vec2, { static_cast<float>(v[0]), static_cast<float>(v[1]) });
  }
  void vec3(const char* name, const glm::dvec3& v)
  {
    this->add(name, UniformType::Vec3, { static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z) });
  }
  /// Counts as floats (VTK has no ivec3 setter).
  void vec3(const char* name, const std::array<int, 3>& v) { this->vec3(name, glm::dvec3(v[0], v[1], v[2])); }
  void mat4(const char* name, const glm::dmat4& m)
  {
    const glm::mat4 f(m);
    this->add(name, UniformType::Mat4, std::vector<float>(glm::value_ptr(f), glm::value_ptr(f) + 16));
  }
  void vec4Array(const char* name, int arraySize, const std::vector<glm::dvec4>& v)
  {
    std::vector<float> values;
    for (const glm::dvec4& e : v)
    {
      for (int c = 0; c < 4; ++c)
      {
        values.push_back(static_cast<float>(e[c]));
      }
    }
    this->add(name, UniformType::Vec4, std::move(values)).arraySize = arraySize;
  }

private:
  FusionUniform& add(const char* name, UniformType type, std::vector<float> values)
  {
    FusionUniform u;
    u.name = name;
    u.type = type;
    u.values = std::move(values);
    this->Out.push_back(std::move(u));
    return this->Out.back();
  }
  std::vector<FusionUniform>& Out;
};

/// Entry and exit of the rays: the pixel's ray, the box, the clipping planes, the depth.
void addRayUniforms(const FusionPassScene& s, UniformList& u)
{
  const Box box = s.volume.pointBox();
  u.mat4("in_ndcToData", s.ndcToData);
  u.vec2("in_viewportOrigin", s.viewportOrigin);
  u.vec2("in_viewportSize", s.viewportSize);
  u.vec3("in_boxMin", box.min);
  u.vec3("in_boxMax", box.max);
  u.integer("in_numClipPlanes", static_cast<int>(s.clipPlanes.size()));
  u.vec4Array("in_clipPlanes", MaxClipPlanes, s.clipPlanes);
  u.real("in_sampleDistance", s.sampleDistance);
  u.real("in_threshold", s.earlyTermination);
  u.integer("in_clampToAlpha", s.clampColorToOpacity ? 1 : 0);
  u.integer("in_cropping", s.crop.enabled ? 1 : 0);
  u.vec3("in_cropLo", s.crop.lo);
  u.vec3("in_cropHi", s.crop.hi);
  u.integer("in_cropFlags", s.crop.flags);
}

bool hasGradientOpacity(const FusionPassScene& s)
{
  return s.gradientOpacity && s.gradientTableWidth >= 1;
}

/// The gradient opacity: VTK's stencil (GradientStencil) with the weights divided by the
/// table's maximum magnitude, so that the shader's length is the table coordinate.
void addGradientUniforms(const FusionPassScene& s, UniformList& u)
{
  const bool on = hasGradientOpacity(s);
  const GradientStencil stencil = GradientStencil::forVolume(s.volume);
  u.integer("in_gradientOpacity", on ? 1 : 0);
  u.vec3("in_gradientOffset", stencil.offset);
  u.vec3("in_gradientWeight", on ? stencil.weight / s.gradientMaxMagnitude : glm::dvec3(0.0));
}

/// The gradient opacity table on its unit (one texel of 1 without one).
void addGradientTexture(const FusionPassScene& s, FusionPassInputs& in)
{
  if (hasGradientOpacity(s))
  {
    in.textures.push_back({ "in_gradientTable", GradientTableUnit, 2, { s.gradientTableWidth, 1, 1 },
      TexelFormat::R32F, s.linear, s.gradientOpacity, s.tableVersion });
  }
  else
  {
    in.textures.push_back({ "in_gradientTable", GradientTableUnit, 2, { 1, 1, 1 }, TexelFormat::R32F, false,
      &NoGradientTexel, NoFieldVersion });
  }
}

/// Classification, empty-space skipping, the ambient field and the fusion weights.
void addSampleUniforms(const FusionPassScene& s, UniformList& u)
{
  u.vec3("in_dataOrigin", s.volume.origin);
  u.vec3("in_dataSpacing", s.volume.spacing);
  u.vec3("in_dataDims", s.volume.dims);
  u.real("in_r0", s.rangeMin);
  u.real("in_invRange", 1.0 / (s.rangeMax - s.rangeMin));
  u.vec3("in_blockDimsF", s.blockDims);
  u.real("in_blockSize", s.blockSize);
  // Without a field the grid is a unit cell at the origin (never read: in_useField is 0).
  const bool useField = readsField(s);
  const FieldGrid grid = useField ? s.fieldGrid : FieldGrid{ { 1, 1, 1 }, glm::dvec3(1.0), glm::dvec3(0.0) };
  u.integer("in_useField", useField ? 1 : 0);
  u.vec3("in_fieldOrigin", grid.origin);
  u.vec3("in_fieldSpacing", grid.spacing);
  u.vec3("in_fieldDimsF", grid.dims);
  u.integer("in_interpolation", static_cast<int>(s.interpolation));
  u.real("in_zeroThreshold", DefaultZeroThreshold);
  u.real("in_invNorm", 1.0 / limits::AmbientNormalisation);
  addGradientUniforms(s, u);
  u.integer("in_mode", static_cast<int>(s.mode));
  u.real("in_dim1", s.dim1);
  u.real("in_dim2", s.dim2);
  u.real("in_exposure", effectiveExposure(s.mode, s.exposure));
}

/// The key lights (KeyLights.h): per light its direction (w = 1 for a headlight, whose
/// direction is the ray's), colour and shadow grid, Shade and the material, the
/// transmitted reading and its interface weight.
void addKeyLightUniforms(const FusionPassScene& s, UniformList& u)
{
  std::vector<glm::dvec4> dirs, colours, origins, extents;
  for (const KeyLight& l : s.keyLights)
  {
    const glm::dvec3 d = l.headlight ? glm::dvec3(0.0) : glm::normalize(l.direction);
    dirs.emplace_back(d, l.headlight ? 1.0 : 0.0);
    colours.emplace_back(l.color, 0.0);
    // Each shadow on its own grid (camera lights may use a coarser one): texture
    // coordinates (p - origin) / extent.
    const FieldGrid g = l.shadow && !l.headlight ? l.shadow->grid : FieldGrid{ { 1, 1, 1 }, glm::dvec3(1.0), glm::dvec3(0.0) };
    origins.emplace_back(g.origin, 0.0);
    extents.emplace_back(g.spacing * glm::dvec3(g.dims[0], g.dims[1], g.dims[2]), 0.0);
  }
  u.integer("in_numKeyLights", static_cast<int>(s.keyLights.size()));
  u.vec4Array("in_keyLightDir", limits::KeyLightsMax, dirs);
  u.vec4Array("in_keyLightColor", limits::KeyLightsMax, colours);
  u.vec4Array("in_shadowOrigin", limits::KeyLightsMax, origins);
  u.vec4Array("in_shadowExtent", limits::KeyLightsMax, extents);
  u.integer("in_shade", s.shade ? 1 : 0);
  u.real("in_ambientK", s.material.ambient);
  u.real("in_diffuseK", s.material.diffuse);
  u.real("in_specularK", s.material.specular);
  u.real("in_specularPower", s.material.specularPower);
  u.integer("in_transmitted", static_cast<int>(s.transmitted));
  u.real("in_tau0", s.interfaceWeight.tau0);
  u.real("in_tau1", s.interfaceWeight.tau1);
}

/// The shadow volumes in_shadow0 ... on the units after the five of addTextures.
void addShadowTextures(const FusionPassScene& s, FusionPassInputs& in)
{
  static const char* const names[] = { "in_shadow0", "in_shadow1", "in_shadow2", "in_shadow3", "in_shadow4",
    "in_shadow5" };
  static_assert(sizeof(names) / sizeof(names[0]) == limits::KeyLightsMax, "one sampler per key light");
  for (int k = 0; k < limits::KeyLightsMax; ++k)
  {
    const ShadowVolume* v = k < static_cast<int>(s.keyLights.size()) ? s.keyLights[k].shadow : nullptr;
    if (v && !s.keyLights[k].headlight)
    {
      in.textures.push_back({ names[k], 5 + k, 3, v->grid.dims, TexelFormat::R32F, true, v->transmittance.data(),
        s.shadowVersions[k] });
    }
    else
    {
      in.textures.push_back({ names[k], 5 + k, 3, { 1, 1, 1 }, TexelFormat::R32F, false, &NoShadowTexel,
        NoShadowVersion });
    }
  }
}

/// The in_field texture: V (nearest, for the shader's texelFetch of 8 corners) for Eq 13
/// and plain trilinear; (V m, m) (linear: one filtered fetch) for masked trilinear.
FusionTexture fieldTexture(const FusionPassScene& s)
{
  const bool half = s.fieldPrecision == FieldPrecision::Float16;
  const bool masked = s.interpolation == AmbientInterpolation::MaskedTrilinear;
  const TexelFormat format = masked ? (half ? TexelFormat::RG16F : TexelFormat::RG32F)
                                    : (half ? TexelFormat::R16F : TexelFormat::R32F);
  FusionTexture t{ "in_field", 1, 3, s.fieldGrid.dims, format, masked, s.field, s.fieldVersion };
  t.maskedPairs = masked;
  return t;
}

/// The five textures, on units 0 to 4 in the order the GL host uploads them.
void addTextures(const FusionPassScene& s, FusionPassInputs& in)
{
  in.tableTexels.resize(4 * static_cast<std::size_t>(s.tableWidth));
  for (int i = 0; i < s.tableWidth; ++i)
  {
    in.tableTexels[4 * i + 0] = s.colour[3 * i + 0];
    in.tableTexels[4 * i + 1] = s.colour[3 * i + 1];
    in.tableTexels[4 * i + 2] = s.colour[3 * i + 2];
    in.tableTexels[4 * i + 3] = s.stepOpacity[i];
  }
  const std::size_t blocks = static_cast<std::size_t>(s.blockDims[0]) * s.blockDims[1] * s.blockDims[2];
  in.occupancyTexels.resize(blocks);
  for (std::size_t i = 0; i < blocks; ++i)
  {
    in.occupancyTexels[i] = s.occupied[i] ? 255 : 0; // R8 reads 255 as 1
  }
  std::vector<FusionTexture>& t = in.textures;
  // sampler, unit, dimensions, size, format, linear, data, version
  t.push_back({ "in_scalars", 0, 3, s.volume.dims, TexelFormat::R32F, s.linear, s.volume.data, s.scalarsVersion });
  if (readsField(s))
  {
    t.push_back(fieldTexture(s));
  }
  else
  {
    t.push_back({ "in_field", 1, 3, { 1, 1, 1 }, TexelFormat::R32F, false, &NoFieldTexel, NoFieldVersion });
  }
  t.push_back(
    { "in_table", 2, 2, { s.tableWidth, 1, 1 }, TexelFormat::RGBA32F, s.linear, in.tableTexels.data(), s.tableVersion });
  t.push_back(
    { "in_occupancy", 3, 3, s.blockDims, TexelFormat::R8, false, in.occupancyTexels.data(), s.occupancyVersion });
  t.push_back({ "in_depth", 4, 2, { s.viewportSize[0], s.viewportSize[1], 1 }, TexelFormat::Depth, false, s.depth, 0 });
}
} // namespace

const char* glslTypeName(UniformType t)
{
  switch (t)
  {
    case UniformType::Int:
      return "int";
    case UniformType::Float:
      return "float";
    case UniformType::Vec2:
      return "vec2";
    case UniformType::Vec3:
      return "vec3";
    case UniformType::Vec4:
      return "vec4";
    case UniformType::Mat4:
      return "mat4";
  }
  return "unknown";
}

int componentCount(UniformType t)
{
  switch (t)
  {
    case UniformType::Vec2:
      return 2;
    case UniformType::Vec3:
      return 3;
    case UniformType::Vec4:
      return 4;
    case UniformType::Mat4:
      return 16;
    default:
      return 1;
  }
}

int FusionUniform::elementCount() const
{
  return this->arraySize == 0 ? 1 : static_cast<int>(this->values.size()) / componentCount(this->type);
}

const FusionUniform* FusionPassInputs::uniform(const std::string& name) const
{
  for (const FusionUniform& u : this->uniforms)
  {
    if (u.name == name)
    {
      return &u;
    }
  }
  return nullptr;
}

const FusionTexture* FusionPassInputs::texture(const std::string& sampler) const
{
  for (const FusionTexture& t : this->textures)
  {
    if (t.sampler == sampler)
    {
      return &t;
    }
  }
  return nullptr;
}

int texelComponents(TexelFormat f)
{
  switch (f)
  {
    case TexelFormat::RG32F:
    case TexelFormat::RG16F:
      return 2;
    case TexelFormat::RGBA32F:
      return 4;
    default:
      return 1;
  }
}

std::vector<float> maskedFieldTexels(const float* values, std::size_t count, float zeroThreshold)
{
  std::vector<float> texels(2 * count);
  for (std::size_t i = 0; i < count; ++i)
  {
    const bool valid = values[i] > zeroThreshold; // as Interpolation.cpp: NaN is not valid
    texels[2 * i] = valid ? values[i] : 0.0f;
    texels[2 * i + 1] = valid ? 1.0f : 0.0f;
  }
  return texels;
}

const void* uploadTexels(const FusionTexture& t, std::vector<float>& scratch)
{
  if (!t.maskedPairs)
  {
    return t.data;
  }
  const std::size_t n = static_cast<std::size_t>(t.size[0]) * t.size[1] * t.size[2];
  scratch = maskedFieldTexels(static_cast<const float*>(t.data), n, DefaultZeroThreshold);
  return scratch.data();
}

FusionPassInputs buildFusionPass(const FusionPassScene& scene)
{
  validate(scene);
  FusionPassInputs in;
  UniformList u(in.uniforms);
  addRayUniforms(scene, u);
  addSampleUniforms(scene, u);
  addKeyLightUniforms(scene, u);
  addTextures(scene, in);
  addShadowTextures(scene, in);
  addGradientTexture(scene, in);
  return in;
}

std::string oversizedTextureError(
  const std::array<int, 3>& volumeDims, const std::array<int, 3>* fieldDims, int maxSize)
{
  auto over = [maxSize](const std::array<int, 3>& d) { return d[0] > maxSize || d[1] > maxSize || d[2] > maxSize; };
  const char* what = over(volumeDims) ? "volume" : (fieldDims && over(*fieldDims) ? "ambient field" : nullptr);
  if (!what)
  {
    return std::string();
  }
  std::ostringstream msg;
  msg << "the " << what << " is " << dimsText(over(volumeDims) ? volumeDims : *fieldDims)
      << "; this GL's 3D textures are limited to " << maxSize << " per axis";
  return msg.str();
}

const std::vector<FusionShaderConstant>& fusionShaderConstants()
{
  static const std::vector<FusionShaderConstant> constants = []()
  {
    std::vector<FusionShaderConstant> out;
    // The mapper's constant names, prefixed: SHADING_PLAIN_DVR, AMBIENT_TRILINEAR, ...
    for (const EnumEntry& e : shadingModeSpec().entries)
    {
      out.push_back({ std::string("SHADING_") + e.vtkName, e.value });
    }
    for (const EnumEntry& e : ambientInterpolationSpec().entries)
    {
      out.push_back({ std::string("AMBIENT_") + e.vtkName, e.value });
    }
    for (const EnumEntry& e : transmittedReadingSpec().entries)
    {
      out.push_back({ std::string("TRANSMITTED_") + e.vtkName, e.value });
    }
    out.push_back({ "MAX_CLIP_PLANES", MaxClipPlanes });
    out.push_back({ "MAX_KEY_LIGHTS", limits::KeyLightsMax });
    return out;
  }();
  return constants;
}

std::string fusionShaderSource(const std::string& glsl)
{
  const std::string marker = FusionConstantsMarker;
  const std::size_t at = glsl.find(marker);
  if (at == std::string::npos)
  {
    throw std::logic_error(std::string("the fusion shader has no ") + FusionConstantsMarker + " line");
  }
  std::ostringstream defines;
  const std::vector<FusionShaderConstant>& constants = fusionShaderConstants();
  for (std::size_t i = 0; i < constants.size(); ++i)
  {
    defines << (i ? "\n" : "") << "#define " << constants[i].name << " " << constants[i].value;
  }
  std::string out = glsl;
  out.replace(at, marker.size(), defines.str());
  return out;
}
} // namespace shadowless
