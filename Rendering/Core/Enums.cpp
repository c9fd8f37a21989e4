#include "shadowless/Enums.h"

#include <stdexcept>

namespace shadowless
{
const char* EnumSpec::nameOf(int value) const
{
  for (const EnumEntry& e : this->entries)
  {
    if (e.value == value)
    {
      return e.name;
    }
  }
  return "unknown";
}

int EnumSpec::valueOf(const std::string& name) const
{
  for (const EnumEntry& e : this->entries)
  {
    if (name == e.name)
    {
      return e.value;
    }
  }
  throw std::invalid_argument("unknown " + std::string(this->what) + " '" + name + "'; known: " + this->names());
}

std::string EnumSpec::names() const
{
  std::string out;
  for (const EnumEntry& e : this->entries)
  {
    out += (out.empty() ? "" : ", ") + std::string(e.name);
  }
  return out;
}

const EnumSpec& lightSetSpec()
{
  static const EnumSpec spec{ "LightSet", "light set",
    { { 0, "ANTIPODAL", "antipodal" }, { 1, "FIBONACCI", "fibonacci" } }, true };
  return spec;
}

const EnumSpec& fieldPrecisionSpec()
{
  static const EnumSpec spec{ "FieldPrecision", "field precision",
    { { 0, "FLOAT32", "float32" }, { 1, "FLOAT16", "float16" } }, true };
  return spec;
}

const EnumSpec& fieldSamplingSpec()
{
  static const EnumSpec spec{ "FieldSampling", "field sampling",
    { { 0, "SLAB_ENTRY", "slab-entry" }, { 1, "ENTRY_EXIT_MEAN", "entry-exit-mean" },
      { 2, "CELL_CENTRE", "cell-centre" }, { 3, "SLAB_MEAN", "slab-mean" }, { 4, "VISIBLE_DEPTH", "visible-depth" } },
    true };
  return spec;
}

const EnumSpec& ambientInterpolationSpec()
{
  static const EnumSpec spec{ "AmbientInterpolation", "ambient interpolation",
    { { 0, "INVERSE_DISTANCE", "idw" }, { 1, "MASKED_TRILINEAR", "masked-trilinear" },
      { 2, "TRILINEAR", "trilinear" } } };
  return spec;
}

const EnumSpec& shadingModeSpec()
{
  static const EnumSpec spec{ "ShadingMode", "shading mode",
    { { 0, "FUSION", "fusion" }, { 1, "AMBIENT_ONLY", "ambient" }, { 2, "TRANSMITTED_ONLY", "transmitted" },
      { 3, "PLAIN_DVR", "dvr" } } };
  return spec;
}

const EnumSpec& renderBackendSpec()
{
  static const EnumSpec spec{ "RenderBackend", "render backend",
    { { 0, "GPU", "gpu" }, { 1, "CPU", "cpu" } } };
  return spec;
}

const EnumSpec& transmittedReadingSpec()
{
  static const EnumSpec spec{ "TransmittedReading", "transmitted reading",
    { { 0, "HEADLIGHT", "headlight" }, { 1, "SCHLICK", "schlick" }, { 2, "LAMBERT", "lambert" } } };
  return spec;
}

const EnumSpec& qualityPresetSpec()
{
  static const EnumSpec spec{ "QualityPreset", "quality preset",
    { { 0, "INTERACTIVE", "interactive" }, { 1, "BALANCED", "balanced" },
      { 2, "HIGH", "high" } } };
  return spec;
}

std::vector<const EnumSpec*> enumSpecs()
{
  return { &lightSetSpec(), &fieldPrecisionSpec(), &fieldSamplingSpec(), &ambientInterpolationSpec(),
    &shadingModeSpec(), &renderBackendSpec(), &transmittedReadingSpec(), &qualityPresetSpec() };
}
} // namespace shadowless
