// Shadowless: the one set of ranges and defaults for every user-facing parameter.
//
// The VTK mapper's clamp macros, the ParaView XML, the Python documentation and the
// command line all take their limits from here, and every range check (the core's
// validate(), the Python module, the command line) goes through checkParameter; tests
// check that each copy agrees (algorithm.md section 2.0 gives the defaults and why).
#pragma once

#include <string>
#include <vector>

namespace shadowless
{
namespace limits
{
// Number of disc lights on the sphere (Eq 6). The paper uses 72.
constexpr int NumberOfLightsMin = 1;
constexpr int NumberOfLightsMax = 4096;
constexpr int NumberOfLightsDefault = 72;

// Disc radius relative to the bounding-sphere radius (Eq 6, A3). Below 1 the discs
// leave the volume's rim unlit, as in the paper's Figs 5 and 9.
constexpr double DiscRadiusScaleMin = 0.01;
constexpr double DiscRadiusScaleMax = 4.0;
constexpr double DiscRadiusScaleDefault = 1.001;

// Schlick reflectance at normal incidence (Eq 9). 0 skips the reflection pass.
constexpr double F0Min = 0.0;
constexpr double F0Max = 1.0;
constexpr double F0Default = 0.0;

// Photon cut-off: a reflected ray stops when its intensity falls below this (A12).
constexpr double EpsilonMin = 1e-6;
constexpr double EpsilonMax = 0.5;
constexpr double EpsilonDefault = 1e-3;

// Minimum reflected intensity that spawns a secondary ray (A12).
constexpr double SpawnEpsilonMin = 1e-6;
constexpr double SpawnEpsilonMax = 0.5;
constexpr double SpawnEpsilonDefault = 1e-2;

// Generations of reflected rays (G_max, A12).
constexpr int ReflectionGenerationsMin = 1;
constexpr int ReflectionGenerationsMax = 4;
constexpr int ReflectionGenerationsDefault = 1;

// Field resolution as a divisor of the Eq 7 grid: 1 (full), 2 (half), 4 (quarter). The
// default is the half grid. Against the study's stand-in ground truth the full grid gains
// 10 to 17 dB of PSNR on downsampled volumes (docs/tradeoff.md), but on the full-resolution
// CT it is a 512x512x421 field: 441 MB and 35 s of precompute on an idle 2-core machine
// (scripts/quickstart.sh's stats), against 8 times less memory and a few seconds. A
// low-frequency field is the method's point, so the full grid is the High quality preset.
constexpr int FieldResolutionDivisorMin = 1;
constexpr int FieldResolutionDivisorMax = 4;
constexpr int FieldResolutionDivisorDefault = 2;

// Fusion weights of Eq 15 (A16): dim1 * ambient + dim2 * transmitted.
constexpr double DimMin = 0.0;
constexpr double DimMax = 8.0;
constexpr double Dim1Default = 0.6;
constexpr double Dim2Default = 0.4;

// Key lights (KeyLights.h): at most this many shade a render (each shadowed one is a
// texture of the fusion shader, beside its five), and whether the mapper's KeyLights
// toggle starts on (docs/core.md, "Key lights": the renderer's automatic headlight would
// otherwise add its full intensity to every existing scene).
constexpr int KeyLightsMax = 6;
constexpr bool KeyLightsDefault = false;

// Exposure: one scale on the lit colour C of a pixel before it is composited over the
// background (rgb = Exposure C + (1 - A) bg; A unchanged), in the lit modes (fusion,
// ambient, transmitted). Plain DVR is the unlit emission-absorption image and is not
// scaled (effectiveExposure in FusionRayCaster.h). The default compensates the fusion's
// dimming: at exposure 1 its mean object brightness is 0.51 to 0.67 of plain DVR's on the
// CT, the MR and a phantom; 1.5 brings it to 0.77 to 1.0 with at most 8% of the object's
// pixels clipped, where the exposure that would equalise the means (1.9) clips up to 45%
// (docs/tradeoff.md, "Brightness and exposure").
constexpr double ExposureMin = 0.0;
constexpr double ExposureMax = 16.0;
constexpr double ExposureDefault = 1.5;

// Ray-casting step in dataset units; 0 means automatic: half the Eq 7 voxel, i.e. half
// the smallest in-plane pixel spacing (Dr = h/2, algorithm.md 2.0), but no more than the
// thinnest extent of the volume's point box over SamplesAcrossThinnestExtent, so that a
// slab thinner than h/2 (a single slice, a stack of closely spaced slices) still gets
// samples instead of rendering blank (resolveSampleDistance in FusionRayCaster.h).
constexpr double SampleDistanceMin = 0.0;
constexpr double SampleDistanceMax = 1000.0;
constexpr double SampleDistanceDefault = 0.0;
constexpr int SamplesAcrossThinnestExtent = 4;

// Early ray termination: stop when accumulated opacity exceeds this (VTK uses 1 - 1/255).
constexpr double EarlyTerminationThresholdMin = 0.5;
constexpr double EarlyTerminationThresholdMax = 1.0;
constexpr double EarlyTerminationThresholdDefault = 1.0 - 1.0 / 255.0;

// Whether the region clipping planes and cropping remove is empty to the precompute too,
// so that a cut face is lit as if the data beyond it were gone (1, the default), or only
// to the rays (0: the cut face shows the unlit inside). A toggle (0 or 1). It is not in
// the field key itself: the cut region it lets through is (so with nothing cut, toggling
// it recomputes nothing).
constexpr int LightCutFacesMin = 0;
constexpr int LightCutFacesMax = 1;
constexpr int LightCutFacesDefault = 1;

// Normalisation of the ambient term: Ahat = V / VNorm (A5): an exposed flat opaque
// surface sees half the lights, so it gets Ahat close to 1.
constexpr double AmbientNormalisation = 0.5;

// The reference renderer (ReferenceRenderer.h, docs/reference.md), which is no VTK
// property: M, the directions of its ambient gather at every sample (a spherical
// Fibonacci set); the transmittance below which a shadow ray stops and counts as 0
// (0: never stops; the bias of Ahat is at most cutoff / AmbientNormalisation); its shadow
// step as a fraction of the smallest data spacing (the most it may be; 0 chooses that).
constexpr int ReferenceDirectionsMin = 1;
constexpr int ReferenceDirectionsMax = 4096;
constexpr int ReferenceDirectionsDefault = 512;
constexpr double ReferenceShadowCutoffMin = 0.0;
constexpr double ReferenceShadowCutoffMax = 0.01;
constexpr double ReferenceShadowCutoffDefault = 1e-4;
constexpr double ReferenceShadowStepFractionMax = 0.5;

// The error budget (ErrorBudget.h, docs/tradeoff.md "The error budget"): the largest field
// error at the visible points the user accepts, as a fraction (0.01 = 1%); 0 (the
// default) turns it off. When on it picks the light count, field scale and precision.
constexpr double MaxFieldErrorMin = 0.0;
constexpr double MaxFieldErrorMax = 1.0;
constexpr double MaxFieldErrorDefault = 0.0;

// Upper bound on the memory one precompute may take (estimatePrecomputeBytes), in GiB.
// 0 (the default) means automatic: min(MemoryLimitGiBAutomaticMax, MemoryLimitAvailableFraction
// x the memory available when the precompute starts), automaticMemoryLimitBytes(). Half
// of what is available leaves room for the volume itself, its copies in the mapper and
// the GPU driver, which the estimate does not count.
constexpr double MemoryLimitGiBMin = 0.0;
constexpr double MemoryLimitGiBMax = 16384.0;
constexpr double MemoryLimitGiBDefault = 0.0;
constexpr double MemoryLimitGiBAutomaticMax = 8.0;
constexpr double MemoryLimitAvailableFraction = 0.5;

// Volume spacing the Python API and the file readers accept (checkSpacing, Volume.h), in
// dataset units (mm for CT). The GL path works in float32 and the ray caster clamps some
// lengths at 1e-6 and 1e-12 absolute, so spacings far outside [1e-6, 1e6] would leave
// their valid range; rescale such data to other units. The ratio bounds the field grid:
// its cells are as wide as the smallest in-plane spacing (Eq 7), so an axis 1000 times
// wider gets 1000 field cells per volume cell, and one 1000 times thinner a sliver.
constexpr double SpacingMin = 1e-6;
constexpr double SpacingMax = 1e6;
constexpr double SpacingRatioMax = 1000.0;

// Largest rendered image side in pixels (the CPU caster, the Python API, the CLI and the
// GL host bench), and largest transfer-function table: both 16384, the 2-D/1-D texture
// size OpenGL 4.5 guarantees (GL_MAX_TEXTURE_SIZE >= 16384).
constexpr int ImageSizeMax = 16384;
constexpr int TransferTableWidthMax = 16384;

// Grid spacing the core computes with (VolumeView::validateGrid, FieldGrid::forVolume),
// every axis, in dataset units; wider than the API policy above. The sweep keeps slab lengths in float
// and stands -1e30 per unit length in for a fully opaque cell, which must still
// extinguish the thinnest slab (-1e30 x 1e-20 is far below float's e^-87); the products
// of spacings the core forms (cell volumes and areas, squared box sizes) stay far inside
// double's range.
constexpr double GridSpacingMin = 1e-20;
constexpr double GridSpacingMax = 1e20;

// Progressive refinement (the VTK mapper's ProgressiveRefinement, docs/mapper.md): after
// a change that needs a new field, the asynchronous worker first computes a coarse stage
// and the render shows it until the requested field replaces it. The coarse stage keeps
// at most ProgressiveLights lights, a grid ProgressiveGridFactor times coarser per axis
// (at most FieldResolutionDivisorMax), ProgressiveSubsamples classification sub-samples
// per cell edge (the requested field takes divisor^3 per cell, whatever its grid: the
// classification samples the Eq 7 grid, a third of the CT's default precompute and most
// of a coarser one's) and no reflection pass. On the chest CT's default field, with two
// sub-samples the coarse stage took 11% to 16% of the requested field's precompute (the
// classification still most of it), with one 5% to 6% (docs/mapper.md, "Progressive
// refinement", bench/bench_progressive.py). One sub-sample per cell of 4
// voxels can miss tissue thinner than the cell (a cell's mask is "some sub-sample is
// opaque"), which then reads as an unlit hole in the coarse image until the requested
// field replaces it.
constexpr int ProgressiveRefinementDefault = 1;
constexpr int ProgressiveLights = 12;
constexpr int ProgressiveGridFactor = 2;
constexpr int ProgressiveSubsamples = 1;

} // namespace limits

/// Bytes this process can still allocate: the smaller of /proc/meminfo's MemAvailable
/// and the room left under its cgroup's memory limits (a container's own limit); the
/// physical memory where MemAvailable is unknown; -1 when nothing is known.
double availableMemoryBytes();

/// What MemoryLimitGiB 0 stands for, in bytes: min(MemoryLimitGiBAutomaticMax GiB,
/// MemoryLimitAvailableFraction x availableMemoryBytes()), the cap alone where the
/// available memory is unknown. Read anew at every call (memory comes and goes).
double automaticMemoryLimitBytes();

/// A MemoryLimitGiB value in bytes: gib x 2^30, or automaticMemoryLimitBytes() for 0.
double memoryLimitBytes(double gib);

/// One user-facing parameter: its name as the VTK setter spells it, range, default.
struct ParameterSpec
{
  std::string name;
  double min;
  double max;
  double defaultValue;
  bool integer;
  bool invalidatesField; ///< whether changing it requires a new precompute
  std::string doc;
  /// A parameter that must be > 0 for this one to have any effect (F0 for the reflection
  /// parameters: with F0 = 0 no reflected ray is cast), or empty when it always has.
  std::string enabledBy = {};

  /// Whether value lies in [min, max] (false for NaN and infinities outside it).
  bool contains(double value) const { return value >= this->min && value <= this->max; }
  /// The value clamped to [min, max], as the VTK mapper's setters do (NaN passes through).
  double clamp(double value) const
  {
    return value < this->min ? this->min : (value > this->max ? this->max : value);
  }
};

/**
 * One quality preset (qualityPresetSpec() in Enums.h names them): the values it gives the
 * knobs that decide the field's cost and error and the frame's, chosen from the trade
 * study (bench/bench_tradeoff.py, docs/tradeoff.md). Selecting a preset (the mapper's
 * SetQualityPreset, the command line's --quality, shadowless.quality_preset()) sets each
 * of these knobs; an individual setting made afterwards (the mapper) or given
 * explicitly (the command line, Python keywords) wins. Balanced is the defaults.
 */
struct QualityPresetValues
{
  int preset;                  ///< its value in qualityPresetSpec()
  int numberOfLights;          ///< NumberOfLights
  double fieldResolutionScale; ///< FieldResolutionScale: 1, 0.5 or 0.25
  int fieldPrecision;          ///< fieldPrecisionSpec() value (0 float32, 1 float16)
  int ambientInterpolation;    ///< ambientInterpolationSpec() value
  double sampleDistance;       ///< SampleDistance (0: automatic, h/2)
};

/// The presets, in qualityPresetSpec() order (one source of truth for every front end).
const std::vector<QualityPresetValues>& qualityPresets();

/// A preset's values; throws std::invalid_argument naming the value and the known range.
const QualityPresetValues& qualityPreset(int preset);

/// The settings of the coarse stage of progressive refinement (limits::Progressive*).
struct CoarseStage
{
  int numberOfLights;    ///< min(requested, ProgressiveLights)
  int resolutionDivisor; ///< min(FieldResolutionDivisorMax, ProgressiveGridFactor x requested)
  int subsamples;        ///< classification sub-samples per cell edge: ProgressiveSubsamples
  bool reflections;      ///< whether the reflection pass runs (never in the coarse stage)
};

/**
 * The coarse stage for a requested field of numberOfLights lights on the grid of
 * resolutionDivisor. It always costs less than the requested field: fewer or as many
 * lights, a coarser grid (or the coarsest), at most a 64th of its classification's
 * sub-samples at the default grid (an eighth at FieldResolutionScale 1), no reflections.
 */
CoarseStage coarseStage(int numberOfLights, int resolutionDivisor);

/// The table of all parameters, built from the constants above (one source of truth).
const std::vector<ParameterSpec>& parameterSpecs();

/// Look up a parameter by name; throws std::out_of_range naming it when unknown.
const ParameterSpec& parameterSpec(const std::string& name);

/**
 * The one message for a value outside a range: "<label> is <value>; it must be in
 * [<lo>, <hi>]" (values with 10 significant digits, so that a value just outside a
 * limit does not print as the limit).
 */
std::string rangeMessage(const std::string& label, double value, double lo, double hi);

/// Throws std::invalid_argument(rangeMessage(...)) unless lo <= value <= hi (NaN fails).
void checkRange(const std::string& label, double value, double lo, double hi);

/**
 * Check a value against the named parameter's range (its ParameterSpec); throws
 * std::invalid_argument with the standard message. label names the input the way its
 * user typed it (a Python keyword, a command-line option); when given, the parameter's
 * own name follows in parentheses: "dim1 is -1; it must be in [0, 8] (Dim1)".
 */
void checkParameter(const std::string& name, double value, const std::string& label = {});
} // namespace shadowless
