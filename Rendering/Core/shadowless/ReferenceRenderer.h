// Shadowless: the reference renderer, the ground truth the ambient field approximates
// (docs/reference.md).
//
// It renders exactly as the CPU fusion ray caster (renderFusion: the same rays, samples,
// classification, Eq 14 transmitted term, Eq 15 fusion, Eq 16 compositing, early
// termination, clipping planes, depth, modes), but needs no precomputed field: at every
// sample p with opacity above 0 its ambient term is
//
//   Ahat_ref(p) = V_ref(p) / V_norm,   V_ref(p) = (1/M) sum_m T(p, w_m),
//   T(p, w) = exp( integral over [p, exit of the volume's cell box along w] of
//                  ln(1 - alpha_tf(s(x))) / unitDistance dx ),
//
// the mean over M directions w_m (referenceDirections) of the exact transmittance from
// p itself to the boundary of the field's domain, s trilinear (post-classified) and
// alpha_tf the opacity per unit distance of the same table the field classifies with
// (ln(1 - alpha) interpolated in the table like classifyMedium). This is the limit of the
// field (Eq 12 with F0 = 0 and every disc covering the volume) as the lights become
// uniform (N -> infinity) and its cells small (h -> 0): the field stores the mean over
// its lights of T from the upstream face of each cell, half a slab from the centre, and
// is interpolated between cell centres, which are its discretisation.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/Limits.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace shadowless
{
namespace detail
{
class AmbientSource;
class ReferenceGatherBase;
}

struct ReferenceParams
{
  /// M: directions of the gather (limits::ReferenceDirections*).
  int directions = limits::ReferenceDirectionsDefault;
  /// Shadow-ray step in dataset units; 0: the most allowed, ReferenceShadowStepFractionMax
  /// (1/2) of the smallest data spacing. A shadow ray of length L takes ceil(L / step)
  /// midpoint samples.
  double shadowStep = 0.0;
  /// A shadow ray stops once its transmittance falls below this and counts as 0
  /// (limits::ReferenceShadowCutoff*); 0 never stops.
  double shadowCutoff = limits::ReferenceShadowCutoffDefault;
  /// Skip the occupancy grid's empty blocks (exact: they hold only zero-opacity samples);
  /// off only to test that.
  bool emptySpaceSkipping = true;
  /// Called on the calling thread with the fraction of image rows done; false cancels.
  ProgressCallback progress;

  /// Throws std::invalid_argument naming the parameter, the value and its range.
  void validate() const;
};

/// What a reference render did, besides the caster's own statistics.
struct ReferenceStats
{
  RenderStats render;            ///< seconds, camera-ray samples, the camera-ray step
  int directions = 0;            ///< M
  double shadowStep = 0.0;       ///< the shadow-ray step used, dataset units
  double shadowCutoff = 0.0;     ///< the transmittance cut-off used
  std::uint64_t gathers = 0;     ///< samples whose ambient term was gathered
  std::uint64_t shadowRays = 0;  ///< gathers x M
  std::uint64_t shadowSamples = 0; ///< scalar samples the shadow rays took (skipped ones not counted)
};

/// The M gather directions: the spherical Fibonacci set z_i = 1 - (2i + 1)/M,
/// phi_i = i pi (3 - sqrt 5) (sphereDirections(M, LightSet::Fibonacci)), fixed,
/// deterministic and independent of the field's light rig, in the world: the gather takes
/// them into the dataset frame by worldToDataset (LightRig.h), as the rig. Throws for M
/// out of range.
std::vector<glm::dvec3> referenceDirections(int directions);

/// The shadow-ray step: `requested` when above 0 (it must not exceed
/// ReferenceShadowStepFractionMax x the smallest spacing), else that maximum.
/// Throws std::invalid_argument naming the value (as `label`) and the limit.
double resolveShadowStep(const VolumeView& volume, double requested, const std::string& label = "ReferenceShadowStep");

/**
 * The gather alone, for points given by the caller (tests, the trade study's field error
 * at chosen points). Thread-safe; holds views of the volume and the table, which must
 * outlive it.
 */
class ReferenceAmbient
{
public:
  /// Throws std::invalid_argument for a bad volume, table or parameters.
  ReferenceAmbient(const VolumeView& volume, const TransferTable& table, const ReferenceParams& params);
  ~ReferenceAmbient();
  ReferenceAmbient(const ReferenceAmbient&) = delete;
  ReferenceAmbient& operator=(const ReferenceAmbient&) = delete;

  /// V_ref(p): the mean over the directions of T(p, w_m), in [0, 1].
  double meanTransmittance(const glm::dvec3& p) const;
  /// T(p, w) along one unit direction (with the cut-off).
  double transmittance(const glm::dvec3& p, const glm::dvec3& direction) const;
  double shadowStep() const;
  int directions() const;
  /// The source of Ahat = V_ref / V_norm the caster reads (internal).
  const detail::AmbientSource& source() const;
  /// Counters since construction: gathers, shadow rays, shadow samples.
  void counters(std::uint64_t& gathers, std::uint64_t& shadowRays, std::uint64_t& shadowSamples) const;

private:
  std::unique_ptr<detail::ReferenceGatherBase> Impl;
};

/**
 * Render the reference image. Throws std::invalid_argument on bad inputs (as
 * checkRenderInputs, without the field) and Cancelled("render cancelled") when the
 * progress callback returns false.
 */
Image renderReference(const VolumeView& volume, const TransferTable& table, const Camera& camera,
  const RenderParams& render, const ReferenceParams& reference, ReferenceStats* stats = nullptr);
} // namespace shadowless
