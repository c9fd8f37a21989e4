// Shadowless: the empty-space-skipping grid of the fusion ray caster.
#pragma once

#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"

#include <array>
#include <cstdint>
#include <vector>

namespace shadowless
{
/**
 * Occupancy of blocks of blockSize^3 points: a block is empty (0) when every scalar it
 * can be sampled from (its points plus one point of overlap on the high side, so that
 * every trilinear or nearest sample inside it reads only those) maps to zero-opacity
 * entries of the table under texel-centre lookup. Empty blocks can only hold
 * zero-opacity samples, so skipping them by whole steps changes no sample (exact).
 *
 * With a gradient opacity (TransferTable::gradientOpacity) a block is empty too when the
 * gradient opacity is 0 at every sample it can take (a bound on the gradient magnitude from
 * the scalars within reach of its samples' differences): a homogeneous region the
 * gradient opacity removes is skipped, still exactly.
 *
 * Scalars are compared as float (the value the GPU's R32F texture holds); non-finite
 * values are ignored (transparent). One implementation for the VTK mapper and the
 * VTK-free GL host.
 */
struct OccupancyGrid
{
  std::array<int, 3> dims{ 1, 1, 1 }; ///< blocks per axis: max(1, ceil((points - 1) / blockSize))
  int blockSize = 8;                  ///< points per block edge
  std::vector<std::uint8_t> occupied; ///< 1 or 0 per block, x fastest

  std::size_t blockCount() const
  {
    return static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  }
};

/// Default block edge (points) of the GPU shaders' empty-space skipping.
constexpr int DefaultOccupancyBlockSize = 8;

/// Throws std::invalid_argument for a bad volume, an empty table or blockSize < 1.
OccupancyGrid computeOccupancy(
  const VolumeView& volume, const TransferTable& table, int blockSize = DefaultOccupancyBlockSize);
} // namespace shadowless
