// The fusion pass's one description (shadowless::buildFusionPass) against the shader it
// feeds: every uniform glsl/shadowlessFusionFS.glsl declares is produced by the builder
// with its GLSL type and array size, and every uniform and texture the builder produces
// is declared; every named constant the shader uses is passed by the core, which passes
// its enum tables whole (SHADING_* for every ShadingMode, AMBIENT_* for every
// AmbientInterpolation, Enums.h) with their values; the values the builder computes; bad
// scenes refused by name.
//
//   TestFusionPass <path of shadowlessFusionFS.glsl>

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/Enums.h"
#include "shadowless/FusionPass.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
std::string Glsl; // the shader's text, read from argv[1]

/// A `uniform <type> <name>[<size>];` declaration.
struct Declared
{
  std::string type;
  int arraySize = 0;
};

int constantValue(const std::string& name)
{
  for (const FusionShaderConstant& c : fusionShaderConstants())
  {
    if (c.name == name)
    {
      return c.value;
    }
  }
  return -1;
}

/// The shader text without comments.
std::string codeOnly(const std::string& text)
{
  std::string out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
  {
    out += line.substr(0, line.find("//")) + "\n";
  }
  return out;
}

/// Every uniform declaration of the shader (each statement or block-delimited text that
/// starts with `uniform`),
/// by name; array sizes are numbers or constants.
std::map<std::string, Declared> declaredUniforms()
{
  std::map<std::string, Declared> out;
  std::string duplicates;
  std::string code = codeOnly(Glsl);
  std::replace(code.begin(), code.end(), '{', ';'); // a declaration may follow a block
  std::replace(code.begin(), code.end(), '}', ';');
  std::istringstream in(code);
  for (std::string statement; std::getline(in, statement, ';');)
  {
    std::replace(statement.begin(), statement.end(), '[', ' ');
    std::replace(statement.begin(), statement.end(), ']', ' ');
    std::istringstream words(statement);
    std::string keyword, type, name, size;
    if (!(words >> keyword >> type >> name) || keyword != "uniform")
    {
      continue;
    }
    Declared d;
    d.type = type;
    if (words >> size)
    {
      d.arraySize = std::isdigit(static_cast<unsigned char>(size[0])) ? std::stoi(size) : constantValue(size);
    }
    duplicates += out.count(name) ? " " + name : "";
    out[name] = d;
  }
  check(duplicates.empty(), "each uniform is declared once (twice:" + duplicates + ")");
  return out;
}

/// All-caps identifiers (two or more characters) of the shader's code.
std::set<std::string> capitalIdentifiers()
{
  std::set<std::string> out;
  const std::string code = codeOnly(Glsl);
  for (std::size_t i = 0; i < code.size();)
  {
    if (!(std::isalpha(static_cast<unsigned char>(code[i])) || code[i] == '_'))
    {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < code.size() && (std::isalnum(static_cast<unsigned char>(code[j])) || code[j] == '_'))
    {
      ++j;
    }
    const std::string word = code.substr(i, j - i);
    if (word.size() > 1 &&
      std::none_of(word.begin(), word.end(), [](unsigned char c) { return std::islower(c); }))
    {
      out.insert(word);
    }
    i = j;
  }
  return out;
}

/// A small scene with a field and two clipping planes; the vectors it points into.
struct SceneData
{
  Phantom phantom = ballPhantom(20, 7.0);
  TransferTable table = rampTable(0.4, 0.0, 1.0);
  std::vector<float> stepOpacity;
  AmbientField field;
  std::vector<float> fieldValues;
  OccupancyGrid occupancy;
  FusionPassScene scene;

  SceneData()
  {
    this->phantom.view.spacing = glm::dvec3(1.0, 1.25, 0.8);
    this->phantom.view.origin = glm::dvec3(-7.0, 3.0, 11.0);
    FusionPassScene& s = this->scene;
    s.volume = this->phantom.view;
    s.sampleDistance = resolveSampleDistance(s.volume, 0.0);
    this->stepOpacity = this->table.correctedOpacityTable(s.sampleDistance);
    s.tableWidth = this->table.width();
    s.colour = this->table.colorTable().data();
    s.stepOpacity = this->stepOpacity.data();
    s.rangeMin = this->table.rangeMin();
    s.rangeMax = this->table.rangeMax();
    this->field = computeAmbientField(s.volume, this->table, fieldParams(8, 2));
    this->fieldValues = this->field.toFloat32();
    s.field = this->fieldValues.data();
    s.fieldGrid = this->field.grid();
    s.fieldPrecision = FieldPrecision::Float16;
    this->occupancy = computeOccupancy(s.volume, this->table);
    s.blockDims = this->occupancy.dims;
    s.blockSize = this->occupancy.blockSize;
    s.occupied = this->occupancy.occupied.data();
    s.viewportOrigin = { 3, 4 };
    s.viewportSize = { 64, 48 };
    s.ndcToData[3] = glm::dvec4(1.5, -2.0, 0.25, 1.0); // a translation (column 3)
    s.mode = ShadingMode::AmbientOnly;
    s.interpolation = AmbientInterpolation::InverseDistance;
    s.clipPlanes = { glm::dvec4(1.0, 0.0, 0.0, 3.0), glm::dvec4(0.0, 0.5, -1.0, 2.0) };
  }
  SceneData(const SceneData&) = delete;
  SceneData& operator=(const SceneData&) = delete;
};

void everyDeclaredUniformIsBuilt()
{
  const SceneData d;
  const FusionPassInputs pass = buildFusionPass(d.scene);
  const std::map<std::string, Declared> declared = declaredUniforms();
  check(declared.size() >= 30, fmt("the shader declares %zu uniforms (parsed)", declared.size()));
  for (const auto& kv : declared)
  {
    const std::string& name = kv.first;
    const Declared& decl = kv.second;
    if (decl.type == "sampler2D" || decl.type == "sampler3D")
    {
      const FusionTexture* t = pass.texture(name);
      check(t && t->dimensions == (decl.type == "sampler2D" ? 2 : 3),
        "sampler " + decl.type + " " + name + " is a texture of the builder, of that dimension");
      continue;
    }
    const FusionUniform* u = pass.uniform(name);
    check(u && decl.type == glslTypeName(u->type) && decl.arraySize == u->arraySize,
      "uniform " + decl.type + " " + name + (decl.arraySize ? fmt("[%d]", decl.arraySize) : "") +
        " is the builder's, same type and size");
  }
  std::set<std::string> built;
  for (const FusionUniform& u : pass.uniforms)
  {
    check(declared.count(u.name) == 1, "the builder's uniform " + u.name + " is declared in the shader");
    check(built.insert(u.name).second, "the builder sets " + u.name + " once");
  }
  for (const FusionTexture& t : pass.textures)
  {
    check(declared.count(t.sampler) == 1, "the builder's texture " + t.sampler + " is declared in the shader");
    check(built.insert(t.sampler).second, "the builder binds " + t.sampler + " once");
  }
}

void constantsAreTheCoresEnums()
{
  // The enum tables whole, under the mapper's names, plus the clipping-plane and key-light counts.
  std::map<std::string, int> expected = { { "MAX_CLIP_PLANES", MaxClipPlanes },
    { "MAX_KEY_LIGHTS", limits::KeyLightsMax } };
  for (const EnumEntry& e : transmittedReadingSpec().entries)
  {
    expected[std::string("TRANSMITTED_") + e.vtkName] = e.value;
  }
  for (const auto& prefixed : { std::make_pair("SHADING_", &shadingModeSpec()),
         std::make_pair("AMBIENT_", &ambientInterpolationSpec()) })
  {
    for (const EnumEntry& e : prefixed.second->entries)
    {
      expected[prefixed.first + std::string(e.vtkName)] = e.value;
    }
  }
  check(expected.count("SHADING_PLAIN_DVR") && expected["SHADING_PLAIN_DVR"] == static_cast<int>(ShadingMode::PlainDVR) &&
      expected["AMBIENT_TRILINEAR"] == static_cast<int>(AmbientInterpolation::Trilinear),
    "the names carry the core enums' values (PLAIN_DVR, TRILINEAR)");
  check(fusionShaderConstants().size() == expected.size(), fmt("the core passes %zu constants", expected.size()));
  for (const FusionShaderConstant& c : fusionShaderConstants())
  {
    const auto it = expected.find(c.name);
    check(it != expected.end() && it->second == c.value, fmt("%s = %d, the table's value", c.name.c_str(), c.value));
  }
  // Every named constant the code uses is one of them (the code has no other capitals).
  const std::set<std::string> used = capitalIdentifiers();
  for (const std::string& word : used)
  {
    check(expected.count(word) == 1, "the shader's constant " + word + " is passed by the core");
  }
  check(used.count("AMBIENT_TRILINEAR") && used.count("SHADING_PLAIN_DVR") && used.count("MAX_CLIP_PLANES"),
    "the shader compares by name (the scan sees its constants)");
  const std::string source = fusionShaderSource(Glsl);
  check(source.find(FusionConstantsMarker) == std::string::npos &&
      source.find("\n#define AMBIENT_TRILINEAR 2\n") != std::string::npos &&
      source.rfind("//VTK::System::Dec\n#define SHADING_FUSION 0\n", 0) == 0,
    "fusionShaderSource puts the #defines on the marker's line, after VTK's #version line");
  bool refused = false;
  try
  {
    fusionShaderSource("void main() {}");
  }
  catch (const std::logic_error& e)
  {
    refused = std::string(e.what()).find(FusionConstantsMarker) != std::string::npos;
  }
  check(refused, "a shader without the marker is refused, naming it");
}

void builtValues()
{
  SceneData d;
  const FusionPassInputs pass = buildFusionPass(d.scene);
  auto value = [&](const char* name, std::size_t i = 0) { return pass.uniform(name)->values.at(i); };
  check(value("in_invRange") == static_cast<float>(1.0 / (d.scene.rangeMax - d.scene.rangeMin)), "in_invRange");
  check(value("in_dataDims", 1) == 20.0f && value("in_dataSpacing", 1) == 1.25f, "the volume's grid");
  check(value("in_viewportOrigin", 1) == 4.0f && value("in_viewportSize", 0) == 64.0f, "the viewport");
  check(value("in_ndcToData", 12) == 1.5f && value("in_ndcToData", 13) == -2.0f, "in_ndcToData is column-major");
  check(pass.uniform("in_mode")->intValue == static_cast<int>(ShadingMode::AmbientOnly) &&
      pass.uniform("in_interpolation")->intValue == static_cast<int>(AmbientInterpolation::InverseDistance),
    "mode and interpolation as the enums' values");
  const FusionUniform& planes = *pass.uniform("in_clipPlanes");
  check(planes.elementCount() == 2 && planes.values.at(7) == 2.0f && pass.uniform("in_numClipPlanes")->intValue == 2,
    "two clipping planes of MAX_CLIP_PLANES");
  check(pass.uniform("in_useField")->intValue == 1 && value("in_fieldDimsF", 0) == d.field.grid().dims[0],
    "with a field: in_useField 1 and its grid");
  const FusionTexture& field = *pass.texture("in_field");
  check(field.format == TexelFormat::R16F && field.size == d.field.grid().dims && field.data == d.scene.field,
    "the field texture: R16F for a half-float field, its grid, its values");
  d.scene.interpolation = AmbientInterpolation::MaskedTrilinear;
  const FusionPassInputs masked = buildFusionPass(d.scene);
  const FusionTexture& pairs = *masked.texture("in_field");
  std::vector<float> scratch;
  const float* up = static_cast<const float*>(uploadTexels(pairs, scratch));
  bool expanded = pairs.format == TexelFormat::RG16F && pairs.linear && pairs.maskedPairs &&
    texelComponents(pairs.format) == 2 && pairs.data == d.scene.field && up == scratch.data();
  int valid = 0, zero = 0;
  for (std::size_t i = 0; i < d.field.grid().cellCount(); ++i)
  {
    const float v = d.scene.field[i];
    const bool m = v > DefaultZeroThreshold;
    valid += m ? 1 : 0;
    zero += m ? 0 : 1;
    expanded = expanded && up[2 * i] == (m ? v : 0.0f) && up[2 * i + 1] == (m ? 1.0f : 0.0f);
  }
  check(expanded && valid > 0 && zero > 0,
    fmt("masked trilinear: a linear RG16F texture of (V m, m), m = V > eps_z (%d valid, %d zero cells): one fetch",
      valid, zero));
  d.scene.interpolation = AmbientInterpolation::InverseDistance;
  const FusionTexture& table = *pass.texture("in_table");
  const int w = d.table.width();
  const float* texels = static_cast<const float*>(table.data);
  check(table.format == TexelFormat::RGBA32F && table.size[0] == w && texels[4 * (w - 1) + 3] == d.stepOpacity[w - 1] &&
      texels[4 * (w - 1) + 1] == d.table.colorTable()[3 * (w - 1) + 1],
    "the table: colour and step opacity interleaved, W x 1");
  const FusionTexture& occ = *pass.texture("in_occupancy");
  const auto* bytes = static_cast<const std::uint8_t*>(occ.data);
  bool mapped = occ.format == TexelFormat::R8 && occ.size == d.occupancy.dims;
  for (std::size_t i = 0; i < d.occupancy.blockCount(); ++i)
  {
    mapped = mapped && bytes[i] == (d.occupancy.occupied[i] ? 255 : 0);
  }
  check(mapped, "the occupancy bytes: 255 where occupied (R8 reads 1), else 0");
  std::set<int> units;
  for (const FusionTexture& t : pass.textures)
  {
    units.insert(t.unit);
  }
  check(units.size() == pass.textures.size(), "each texture has its own unit");
  check(pass.texture("in_depth")->format == TexelFormat::Depth && !pass.texture("in_depth")->data,
    "no depth given: the host fills the depth texture");

  d.scene.mode = ShadingMode::TransmittedOnly;
  check(buildFusionPass(d.scene).uniform("in_useField")->intValue == 0,
    "a field the shading does not read (shadingReadsField): in_useField 0");
  d.scene.mode = ShadingMode::AmbientOnly;
  d.scene.field = nullptr;
  const FusionPassInputs none = buildFusionPass(d.scene);
  const FusionTexture& empty = *none.texture("in_field");
  check(none.uniform("in_useField")->intValue == 0 && empty.size == (std::array<int, 3>{ 1, 1, 1 }) &&
      *static_cast<const float*>(empty.data) == 0.0f && empty.version != field.version,
    "no field: in_useField 0 and one zero texel, with a version of its own");
}

void badScenes()
{
  SceneData d;
  FusionPassScene s = d.scene;
  s.clipPlanes.assign(7, glm::dvec4(1.0, 0.0, 0.0, 0.0));
  expectInvalid([&] { buildFusionPass(s); }, "7 clipping planes; the shader takes at most 6", "seven planes");
  s = d.scene;
  std::vector<std::uint16_t> u16(s.volume.pointCount(), 1);
  s.volume.data = u16.data();
  s.volume.type = ScalarType::UInt16;
  expectInvalid([&] { buildFusionPass(s); }, "must be float32", "uint16 scalars");
  s = d.scene;
  s.sampleDistance = 0.0;
  expectInvalid([&] { buildFusionPass(s); }, "sample distance is 0", "zero sample distance");
  s = d.scene;
  s.viewportSize = { 0, 48 };
  expectInvalid([&] { buildFusionPass(s); }, "viewport is 0x48", "empty viewport");
  s = d.scene;
  s.occupied = nullptr;
  expectInvalid([&] { buildFusionPass(s); }, "occupancy grid", "no occupancy grid");
  s = d.scene;
  s.rangeMax = s.rangeMin;
  expectInvalid([&] { buildFusionPass(s); }, "table range", "an empty table range");
  s = d.scene;
  s.tableWidth = 0;
  expectInvalid([&] { buildFusionPass(s); }, "table has 0 entries", "an empty table");
  const std::array<int, 3> big{ 600, 1, 1 };
  const std::array<int, 3> small{ 8, 8, 8 };
  check(oversizedTextureError(small, &small, 512).empty(), "textures within the limit pass");
  check(oversizedTextureError(big, nullptr, 512) == "the volume is 600x1x1; this GL's 3D textures are limited to 512 per axis",
    "an oversized volume is named with its size and the limit");
  check(oversizedTextureError(small, &big, 512).find("the ambient field is 600x1x1") == 0, "an oversized field");
}
} // namespace

int main(int argc, char** argv)
{
  if (argc != 2)
  {
    std::fprintf(stderr, "usage: TestFusionPass <shadowlessFusionFS.glsl>\n");
    return 2;
  }
  std::ifstream in(argv[1]);
  std::ostringstream text;
  text << in.rdbuf();
  Glsl = text.str();
  if (!in || Glsl.find("void main()") == std::string::npos)
  {
    std::fprintf(stderr, "TestFusionPass: cannot read the fusion shader '%s'\n", argv[1]);
    return 2;
  }
  return runTests("TestFusionPass",
    {
      { "every declared uniform is built, and vice versa", everyDeclaredUniformIsBuilt },
      { "the shader's constants are the core's enums", constantsAreTheCoresEnums },
      { "the values the builder computes", builtValues },
      { "bad scenes are refused by name", badScenes },
    });
}
