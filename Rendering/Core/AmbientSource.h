// Shadowless internal: where the fusion ray caster's ambient term comes from (not installed).
//
// The CPU fusion ray caster (FusionRayCaster.cpp) marches every camera ray, classifies,
// shades (Eq 15) and composites (Eq 16) the same way whatever supplies the ambient term
// Ahat(p) of a sample: a lookup of the precomputed field (renderFusion), or the reference
// renderer's gather of shadow rays (ReferenceRenderer.cpp). Both call renderWithAmbient.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/FusionRayCaster.h"

#include <glm/vec3.hpp>

namespace shadowless
{
namespace detail
{
/// The ambient term of Eq 15 at a sample: Ahat(p) = V(p) / V_norm. Called concurrently by
/// the caster's threads, so it must be thread-safe (const, no shared mutable state but
/// atomics).
class AmbientSource
{
public:
  virtual ~AmbientSource() = default;
  /// Ahat at dataset point p (a sample whose classified opacity is above 0).
  virtual double ambient(const glm::dvec3& p) const = 0;
};

/**
 * The checks of checkRenderInputs but the field's: the volume, the parameters, the
 * table, the depth image. Throws std::invalid_argument.
 */
void checkRenderInputsButField(const VolumeView& volume, const TransferTable& table, const RenderParams& params);

/**
 * The fusion ray caster of renderFusion with the ambient term from `ambient` (null:
 * none, which is right exactly where shadingReadsField is false). Inputs must have
 * passed checkRenderInputsButField. Rows are handed to the threads `rowGrain` at a
 * time; when `progress` is set it is called on the calling thread with the fraction of
 * rows done (and 1 at the end), and when it returns false the render stops and throws
 * Cancelled("render cancelled").
 */
Image renderWithAmbient(const VolumeView& volume, const TransferTable& table, const AmbientSource* ambient,
  const Camera& camera, const RenderParams& params, RenderStats* stats, std::size_t rowGrain = 4,
  const ProgressCallback& progress = {});
} // namespace detail
} // namespace shadowless
