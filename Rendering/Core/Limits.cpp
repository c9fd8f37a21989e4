#include "shadowless/Limits.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
namespace
{
std::string memoryLimitDoc()
{
  std::ostringstream doc;
  doc << "Memory one precompute may take, in GiB; 0 chooses min("
      << limits::MemoryLimitGiBAutomaticMax << " GiB, "
      << limits::MemoryLimitAvailableFraction << " x the available memory).";
  return doc.str();
}
} // namespace

const std::vector<ParameterSpec>& parameterSpecs()
{
  using namespace limits;
  static const std::vector<ParameterSpec> specs = {
    { "NumberOfLights", NumberOfLightsMin, NumberOfLightsMax, NumberOfLightsDefault, true, true,
      "Number of disc lights on the sphere around the volume (Eq 6)." },
    { "DiscRadiusScale", DiscRadiusScaleMin, DiscRadiusScaleMax, DiscRadiusScaleDefault, false, true,
      "Disc radius relative to the bounding-sphere radius; below 1 leaves the rim unlit." },
    { "F0", F0Min, F0Max, F0Default, false, true,
      "Schlick reflectance at normal incidence; 0 disables reflected rays." },
    { "Epsilon", EpsilonMin, EpsilonMax, EpsilonDefault, false, true,
      "Intensity below which a reflected ray stops.", "F0" },
    { "SpawnEpsilon", SpawnEpsilonMin, SpawnEpsilonMax, SpawnEpsilonDefault, false, true,
      "Reflected intensity below which no secondary ray is spawned.", "F0" },
    { "ReflectionGenerations", ReflectionGenerationsMin, ReflectionGenerationsMax,
      ReflectionGenerationsDefault, true, true, "Generations of reflected rays.", "F0" },
    // Exposed as a scale (1, 0.5, 0.25); the core works with its divisor (1, 2, 4).
    { "FieldResolutionScale", 1.0 / FieldResolutionDivisorMax, 1.0 / FieldResolutionDivisorMin,
      1.0 / FieldResolutionDivisorDefault, false, true,
      "Resolution of the field relative to the Eq 7 grid: 1, 0.5 or 0.25." },
    { "Dim1", DimMin, DimMax, Dim1Default, false, false, "Weight of the ambient term (Eq 15)." },
    { "Dim2", DimMin, DimMax, Dim2Default, false, false,
      "Weight of the light transmitted from the camera (Eq 15)." },
    { "Exposure", ExposureMin, ExposureMax, ExposureDefault, false, false,
      "Scale on the lit colour before compositing over the background (alpha unchanged); "
      "plain DVR is not scaled." },
    { "SampleDistance", SampleDistanceMin, SampleDistanceMax, SampleDistanceDefault, false, false,
      "Ray-casting step in dataset units; 0 chooses half the in-plane pixel spacing, at most "
      "the volume's thinnest extent / " + std::to_string(SamplesAcrossThinnestExtent) + "." },
    { "EarlyTerminationThreshold", EarlyTerminationThresholdMin, EarlyTerminationThresholdMax,
      EarlyTerminationThresholdDefault, false, false,
      "Accumulated opacity at which a ray stops." },
    // Not a field input itself: the cut region it passes to the precompute is (the key's cut).
    { "LightCutFaces", LightCutFacesMin, LightCutFacesMax, LightCutFacesDefault, true, false,
      "1: the region clipping planes and cropping remove is empty to the light too, so a cut "
      "face is lit as if the data were removed (a plane change then recomputes the field); "
      "0: only the rays are cut." },
    // Sets the field's lights, scale and precision (ErrorBudget.h) when above 0.
    { "MaxFieldError", MaxFieldErrorMin, MaxFieldErrorMax, MaxFieldErrorDefault, false, true,
      "Error budget: the largest relative field error at the visible points to accept (0.01 = 1%); "
      "above 0 it picks the cheapest NumberOfLights, FieldResolutionScale and FieldPrecision the "
      "error model predicts to meet it, over the quality preset and those properties; 0 turns it off." },
    // Not a field input: it decides whether a precompute may run, not what it computes.
    { "MemoryLimitGiB", MemoryLimitGiBMin, MemoryLimitGiBMax, MemoryLimitGiBDefault, false, false,
      memoryLimitDoc() },
  };
  return specs;
}

const std::vector<QualityPresetValues>& qualityPresets()
{
  using namespace limits;
  // { preset, lights, field scale, precision, interpolation, sample distance }; the
  // interpolation 1 is masked trilinear, precision 1 float16 (Enums.h). Balanced is the
  // defaults (TestQualityPresets checks it); docs/tradeoff.md gives each row's measured
  // error and cost.
  static const std::vector<QualityPresetValues> presets = {
    // Interactive: 24 lights on the half grid, on the front against the reference renderer
    // (within 0.1 dB of 72 lights there); float16 halves the memory at no measured error.
    { 0, 24, 0.5, 1, 1, SampleDistanceDefault },
    { 1, NumberOfLightsDefault, 1.0 / FieldResolutionDivisorDefault, 0, 1, SampleDistanceDefault },
    // High: the full grid, the front's most accurate measured point against the reference
    // renderer; 162 lights measured within 0.06 dB of 72 there for 2 to 4 times the precompute.
    { 2, NumberOfLightsDefault, 1.0, 0, 1, SampleDistanceDefault },
  };
  return presets;
}

const QualityPresetValues& qualityPreset(int preset)
{
  const auto& all = qualityPresets();
  checkRange("quality preset", preset, 0, static_cast<double>(all.size()) - 1);
  return all[static_cast<std::size_t>(preset)];
}

CoarseStage coarseStage(int numberOfLights, int resolutionDivisor)
{
  CoarseStage c;
  c.numberOfLights = std::min(numberOfLights, limits::ProgressiveLights);
  c.resolutionDivisor = std::min(limits::FieldResolutionDivisorMax, limits::ProgressiveGridFactor * resolutionDivisor);
  c.subsamples = limits::ProgressiveSubsamples;
  c.reflections = false;
  return c;
}

const ParameterSpec& parameterSpec(const std::string& name)
{
  for (const auto& s : parameterSpecs())
  {
    if (s.name == name)
    {
      return s;
    }
  }
  throw std::out_of_range("unknown Shadowless parameter '" + name + "'");
}

std::string rangeMessage(const std::string& label, double value, double lo, double hi)
{
  std::ostringstream msg;
  msg.precision(10);
  msg << label << " is " << value << "; it must be in [" << lo << ", " << hi << "]";
  return msg.str();
}

void checkRange(const std::string& label, double value, double lo, double hi)
{
  if (!(value >= lo && value <= hi))
  {
    throw std::invalid_argument(rangeMessage(label, value, lo, hi));
  }
}

void checkParameter(const std::string& name, double value, const std::string& label)
{
  const ParameterSpec& s = parameterSpec(name);
  if (!s.contains(value))
  {
    const std::string who = label.empty() ? s.name : label;
    throw std::invalid_argument(
      rangeMessage(who, value, s.min, s.max) + (label.empty() ? "" : " (" + s.name + ")"));
  }
}
} // namespace shadowless
