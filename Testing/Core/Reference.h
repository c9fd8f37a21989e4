// Two independent reference implementations of the ambient field, used only by tests
// (algorithm.md 2.2.3 and section 5 check 6): photon shooting from the discs with
// weight-normalised splatting, and a brute-force gather with a fine-step shadow ray.
#pragma once

#include "shadowless/AmbientField.h"

#include <vector>

namespace shadowless_test
{
struct ReferenceResult
{
  std::vector<float> values; ///< on FieldGrid::forVolume(volume, params.resolutionDivisor)
  shadowless::EnergyAudit audit;
};

/// Photon shooting: for each light, rays from a square lattice of spacing
/// discSpacing * h on the disc, marched with step stepLength * h; each sample deposits
/// its incident intensity with trilinear weights into S and the weights into W;
/// V = mask * mean_j S_j / W_j. F0 > 0 splits reflected rays (Eqs 9 to 11). Every ray
/// carries its own flux, so the audit closes to double precision.
ReferenceResult shootingReference(const shadowless::VolumeView& volume, const shadowless::TransferTable& table,
  const shadowless::AmbientFieldParams& params, double discSpacing = 0.5, double stepLength = 0.5);

/// Gather: for every masked cell and light, the transmittance of the continuous medium
/// (trilinear scalars, post-classified) from half a sweep slab upstream of the cell
/// centre to the grid's boundary and the optical depth of the cell's own slab (the
/// sweep's segment through the centre), midpoint rule with step stepLength * h, recorded
/// by params.sampling's rule as the sweep does (FieldSampling). F0 = 0 only.
ReferenceResult gatherReference(const shadowless::VolumeView& volume, const shadowless::TransferTable& table,
  const shadowless::AmbientFieldParams& params, double stepLength = 0.125);
} // namespace shadowless_test
