// Shadowless: a box of cells cut out of a field. Distributed rendering lights each piece
// of a volume with the part of the whole volume's field that covers it (docs/distributed.md).
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/Volume.h"

#include <array>

namespace shadowless
{
/// Cells [lo, hi) per axis of a field grid.
struct CellRange
{
  std::array<int, 3> lo{ 0, 0, 0 };
  std::array<int, 3> hi{ 0, 0, 0 };
  bool empty() const { return hi[0] <= lo[0] || hi[1] <= lo[1] || hi[2] <= lo[2]; }
};

/**
 * The cells of `grid` that the ambient interpolation reads for points inside `region`
 * (every stencil of Interpolation.h and the shader: the cell of the point's continuous
 * index and the next one per axis), widened by `margin` cells on every side and clamped
 * to the grid. With margin >= 1 a field cut to these cells interpolates, inside
 * `region`, exactly as the whole field: its edge clamps only where the whole grid's does.
 */
CellRange cellsCovering(const FieldGrid& grid, const Box& region, int margin);

/// The grid of the cells `r`: the same spacing, the origin at the first cell's corner.
FieldGrid subGrid(const FieldGrid& grid, const CellRange& r);

/**
 * The values of `field` on the cells `r` (bit for bit, same precision). The timings,
 * counters and energy audit stay the whole field's: they describe the precompute.
 * Throws std::invalid_argument when `r` is empty or not inside the field's grid.
 */
AmbientField extractCells(const AmbientField& field, const CellRange& r);
} // namespace shadowless
