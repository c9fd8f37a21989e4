// Shadowless: the precomputed ambient light field (Eqs 7 to 12, algorithm.md 2.2).
#pragma once

#include "shadowless/CutRegion.h"
#include "shadowless/LightRig.h"
#include "shadowless/Limits.h"
#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"

#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace shadowless
{
enum class FieldPrecision
{
  Float32,
  Float16
};
const char* precisionName(FieldPrecision p);
FieldPrecision precisionFromName(const std::string& name);

/**
 * What a field cell records of each light's path through it (the value the renderer's
 * interpolation places at the cell centre), from the light T_up entering the cell's slab
 * and T_out = T_up e^(-tau) leaving it, tau the slab's optical depth along the light
 * (docs/core.md, "The surface bias"). The default is AmbientFieldParams::sampling.
 */
enum class FieldSampling
{
  /// T_up, the light entering the slab (Eq 11's L_C = L_in; the rule before the surface
  /// bias was measured): 1.4x too bright at opaque surfaces.
  SlabEntry,
  /// (T_up + T_out) / 2: the light over the slab as a viewer facing the light sees it (the
  /// transmittance averaged with the viewer's weights alpha T). The cell centre's value
  /// to first order in tau, half the entering light in an opaque cell.
  EntryExitMean,
  /// T_up e^(-tau / 2), the light at the cell centre: exact in thin media, too dark where
  /// a cell is opaque (0 for a fully opaque one).
  CellCentre,
  /// T_up (1 - e^(-tau)) / tau, the light averaged over the path.
  SlabMean,
  /// The light averaged with the weights of a viewer looking along the sweep axis into a
  /// slab parallel to the cell's face: T_up (mu / (1 + mu)) (1 - e_a e^(-tau)) / (1 - e_a),
  /// mu the light's cosine to the axis, e_a the cell's transmittance across it. One more
  /// exponential per update.
  VisibleDepth
};

/**
 * The field grid: Eq 7 times a resolution divisor. Isotropic cells of size
 * h = Ps * divisor (Ps the smallest in-plane spacing) cover the volume's cell box,
 * V_a = max(1, round(extent_a / h)) cells per axis, so at divisor 1 the field of a
 * 512 x 512 x 48 CT with 0.57 mm pixels and 5 mm slices is 512 x 512 x 421 and its
 * cell centres coincide with the CT's in-plane points. The spacing per axis is
 * extent_a / V_a (isotropic to rounding).
 *
 * An axis whose extent is below h / 2 collapses to one cell of the volume's own
 * thickness, a slab thinner than its cells are wide (a single CT slice, a 5x9x7 volume
 * with 50 x 50 x 0.1 spacing): the grid's box stays the volume's cell box, and the
 * sweep uses the slab's true thickness (see sweepAxis).
 */
struct FieldGrid
{
  std::array<int, 3> dims{ 0, 0, 0 };
  glm::dvec3 spacing{ 1.0 };
  glm::dvec3 origin{ 0.0 }; ///< min corner of the grid (not the first cell centre)

  /// Throws std::invalid_argument for a bad grid (VolumeView::validateGrid), divisor or
  /// axis of more than 2^20 cells.
  static FieldGrid forVolume(const VolumeView& volume, int divisor);
  std::size_t cellCount() const
  {
    return static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  }
  glm::dvec3 cellCenter(int i, int j, int k) const
  {
    return origin + (glm::dvec3(i, j, k) + 0.5) * spacing;
  }
  Box box() const { return Box{ origin, origin + glm::dvec3(dims[0], dims[1], dims[2]) * spacing }; }
  /// Continuous cell index of a point: cell centres at integers.
  glm::dvec3 continuousIndex(const glm::dvec3& p) const { return (p - origin) / spacing - 0.5; }
};

/// Where the energy of all beams went (algorithm.md 2.2.2, "energy audit"); flux units
/// (intensity x area). For the sweep it closes to float precision: bilinear resampling
/// of a slice conserves flux exactly inside the grid, and the grid's borders are counted.
struct EnergyAudit
{
  double emitted = 0.0;    ///< entering the grid inside the discs
  double absorbed = 0.0;   ///< taken out of beams and not reflected (L_abs)
  double exited = 0.0;     ///< leaving the grid
  double clipped = 0.0;    ///< crossing a disc's rim sideways (radius scale < 1 only)
  double terminated = 0.0; ///< reflected flux below the spawn or cut-off thresholds
  double capped = 0.0;     ///< reflected flux above threshold at the generation cap
  std::uint64_t reflectedRays = 0;
  std::uint64_t budgetDroppedRays = 0; ///< rays the ray budget terminated (in `terminated`)
  double accounted() const { return absorbed + exited + clipped + terminated + capped; }
  /// |emitted - accounted| / emitted.
  double relativeClosureError() const;
};

using ProgressCallback = std::function<bool(double fraction)>; ///< return false to cancel

struct AmbientFieldParams
{
  int numberOfLights = limits::NumberOfLightsDefault;
  LightSet lightSet = LightSet::Antipodal;
  double discRadiusScale = limits::DiscRadiusScaleDefault;
  double f0 = limits::F0Default;
  double epsilon = limits::EpsilonDefault;
  double spawnEpsilon = limits::SpawnEpsilonDefault;
  int reflectionGenerations = limits::ReflectionGenerationsDefault;
  int resolutionDivisor = limits::FieldResolutionDivisorDefault;
  FieldPrecision precision = FieldPrecision::Float32;
  FieldSampling sampling = FieldSampling::EntryExitMean; ///< what a cell records (FieldSampling)
  /// Classification sub-samples per cell edge (1 to FieldResolutionDivisorMax); 0 (the
  /// default) takes resolutionDivisor, i.e. the Eq 7 grid's samples averaged per cell.
  /// Fewer is the coarse stage of progressive refinement (coarseStage(), Limits.h).
  int subsamples = 0;
  int threads = 0; ///< 0: all hardware threads
  bool energyAudit = false;
  /// The region clipping planes and cropping remove, in the volume's dataset
  /// coordinates: empty to the light (classifyMedium), so a cut face is lit as if the
  /// data beyond it were gone. Empty (the default): the whole volume absorbs.
  CutRegion cut;
  /// Whether the table has a gradient opacity (TransferTable::gradientOpacity): the
  /// classification then holds one factor per point (gradientOpacityVolume), which the
  /// memory estimate counts. computeAmbientField sets it from the table it is given.
  bool gradientOpacity = false;
  /// Cut the field's grid and the sweep to the box of cells the transfer function makes
  /// non-transparent, padded by one cell (FieldCrop.h; docs/core.md, "The field's crop"):
  /// the field equals the whole grid's wherever the renderer reads it, to float rounding.
  /// Ignored (the whole grid) when DiscRadiusScale < 1: the discs' rims then shade
  /// transparent cells too, from where the sweep starts. AmbientField::wholeGrid is the
  /// grid without the crop.
  bool crop = true;
  /// The precompute's estimate must fit under it; by default the automatic limit as it
  /// stands when the params are made (Limits.h, memoryLimitBytes()).
  double memoryLimitBytes = shadowless::memoryLimitBytes(limits::MemoryLimitGiBDefault);
  ProgressCallback progress;

  /// Throws std::invalid_argument naming the parameter, the value and its range.
  void validate() const;
};

/// Thrown when a progress callback returns false: by the precompute, and by the
/// reference renderer (ReferenceRenderer.h) with its own message.
class Cancelled : public std::exception
{
public:
  Cancelled() = default;
  explicit Cancelled(const char* message)
    : Message(message)
  {
  }
  const char* what() const noexcept override { return this->Message; }

private:
  const char* Message = "ambient field precompute cancelled";
};

/**
 * The ambient light field V (Eq 12): at every field cell whose classified opacity is
 * non-zero, the mean over the N lights of the light intensity incident on the cell
 * (the beam's transmittance from its disc to the cell's upstream face, Eq 11), plus the
 * reflected share when F0 > 0; 0 where the opacity is 0 (the mask of 2.2.4).
 * With F0 = 0, 0 <= V <= 1.
 */
class AmbientField
{
public:
  AmbientField() = default;

  const FieldGrid& grid() const { return this->Grid; }
  FieldPrecision precision() const { return this->Precision; }
  float at(int i, int j, int k) const { return this->at(this->index(i, j, k)); }
  float at(std::size_t idx) const;
  std::size_t index(int i, int j, int k) const
  {
    return (static_cast<std::size_t>(k) * Grid.dims[1] + j) * Grid.dims[0] + i;
  }
  /// All values as float32 (a copy when stored as float16).
  std::vector<float> toFloat32() const;
  /// Raw storage: float32 values, or IEEE half bit patterns.
  const std::vector<float>& float32Data() const { return this->F32; }
  const std::vector<std::uint16_t>& float16Data() const { return this->F16; }
  std::size_t bytes() const;

  double seconds = 0.0;                 ///< precompute wall time, of which:
  double classifySeconds = 0.0;         ///<   classifying the medium on the field grid
  double sweepSeconds = 0.0;            ///<   sweeping the lights (includes reflectSeconds)
  double reflectSeconds = 0.0;          ///<   tracing reflected rays (F0 > 0)
  std::uint64_t voxelLightUpdates = 0;  ///< cells x lights swept
  double peakWorkingBytes = 0.0;        ///< memory the precompute held at its peak
  /// The grid of the whole volume (FieldGrid::forVolume); grid() is a box of its cells,
  /// the crop (AmbientFieldParams::crop), or all of them.
  FieldGrid wholeGrid;
  EnergyAudit audit;                    ///< filled when params.energyAudit
  int lights = 0;

  /// Build from float32 values (used by the precompute, dilation and tests).
  static AmbientField fromValues(const FieldGrid& grid, std::vector<float> values, FieldPrecision p);

private:
  FieldGrid Grid;
  FieldPrecision Precision = FieldPrecision::Float32;
  std::vector<float> F32;
  std::vector<std::uint16_t> F16;
};

/// Precompute the field with the per-light slice sweep (algorithm.md 2.2.2).
/// Throws std::invalid_argument for bad inputs, shadowless::Cancelled on cancellation.
AmbientField computeAmbientField(const VolumeView& volume, const TransferTable& table,
  const AmbientFieldParams& params);

/// Bytes a precompute would need at its peak, for the memory check and the bench.
double estimatePrecomputeBytes(const VolumeView& volume, const AmbientFieldParams& params);

/// estimatePrecomputeBytes(), after checking it against params.memoryLimitBytes: throws
/// std::invalid_argument when it is over, naming the volume, the need, the limit and how to fit: the
/// FieldResolutionScale that would, or the MemoryLimitGiB to set. Reads the view's
/// dims, spacing and type only, never its data (computeAmbientField calls it first).
double checkPrecomputeMemory(const VolumeView& volume, const AmbientFieldParams& params);

// ---- pieces shared by the sweep and the reference implementations -------------------

/**
 * The classified medium on the field grid: for every cell, log transmittance per unit
 * length l = ln(1 - alpha_tf) / unitDistance (<= 0; -inf for alpha 1), averaged over
 * divisor^3 sub-samples of the scalars (trilinear, clamped to the volume), and the mask
 * alpha > 0. Sub-samples outside `cut` (when given) count as empty.
 */
struct ClassifiedMedium
{
  FieldGrid grid;
  std::vector<float> logTransmittance;
  std::vector<std::uint8_t> mask;
  /// The cells the reflected-ray budget is sized by (detail::reflectedRayBudget): the
  /// whole grid's when `grid` is a crop of it; 0 for grid's own.
  std::size_t budgetCells = 0;
};
/// Log transmittance per unit length of every opacity-table entry a, ln(1 - a) /
/// unitDistance (<= 0; -1e30 stands in for -inf at a = 1), interpolated like the opacity
/// table with texel-centre addressing: the field's classification (classifyMedium) and
/// the reference renderer's (ReferenceRenderer.h).
std::vector<float> logTransmittanceTable(const TransferTable& table);

ClassifiedMedium classifyMedium(const VolumeView& volume, const TransferTable& table,
  const FieldGrid& grid, int divisor, int threads, const CutRegion* cut = nullptr);

/// Trilinear sample of the scalars at a dataset point, clamped to the volume (VTK's
/// clamp-to-edge); NaN propagates.
double sampleScalar(const VolumeView& volume, const glm::dvec3& p);


/// The axis the sweep orders a light's slices along: the dominant axis of omega in cell
/// units, argmax_a |omega_a| / h_a, the axis whose cells the beam crosses fastest. Then
/// the upstream point of a cell, one slab back, lies at most one cell away along the
/// other axes (|t omega_b / h_b| <= 1), inside the sweep's two-cell halo, however thin
/// one axis is (algorithm.md 2.2.2; docs/core.md, "Thin axes").
int sweepAxis(const FieldGrid& grid, const glm::dvec3& omega);

/// The sweep's slab thickness along a direction: the distance t = h_a / |omega_a| between
/// two slices of the sweep axis a, the shortest distance to the next cell plane.
double slabStep(const FieldGrid& grid, const glm::dvec3& omega);

/**
 * The interface weight g of A6: smoothstep(tau0, tau1, |grad s|), with tau0 and tau1 0.5%
 * and 2% of the data range per unit length, so that F = 0 in homogeneous regions. The one
 * rule for the reflection pass (computeInterfaces), the Schlick reading of the
 * transmitted term (TransmittedReading::Schlick, the CPU ray caster) and the fusion
 * shader (its in_tau0 and in_tau1 uniforms come from here).
 */
struct InterfaceWeight
{
  double tau0 = 0.0;
  double tau1 = 0.0;
  /// The thresholds for a data range of `span` (max - min of the finite scalars); a
  /// constant volume (span <= 0) has no interfaces: the weight is 0 everywhere.
  static InterfaceWeight forRange(double span)
  {
    return span > 0.0 ? InterfaceWeight{ 0.005 * span, 0.02 * span } : InterfaceWeight{};
  }
  /// g for a gradient magnitude m (0 for NaN, 0 and without interfaces).
  double operator()(double m) const
  {
    if (!(this->tau1 > this->tau0) || !(m > 0.0))
    {
      return 0.0;
    }
    double x = (m - this->tau0) / (this->tau1 - this->tau0);
    x = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
    return x * x * (3.0 - 2.0 * x);
  }
};

/// Schlick's approximation (Eq 9): F0 + (1 - F0)(1 - cos)^5.
inline double schlick(double f0, double cosTheta)
{
  const double m = 1.0 - cosTheta;
  const double m2 = m * m;
  return f0 + (1.0 - f0) * m2 * m2 * m;
}
} // namespace shadowless
