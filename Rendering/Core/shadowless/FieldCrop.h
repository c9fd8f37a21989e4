// Shadowless: the ambient field only where light can matter (docs/core.md, "The field's
// crop"). The renderer reads the field only around samples whose opacity is non-zero,
// and light crosses fully transparent cells unattenuated, so the field's grid and the
// sweep may be cut to the box of cells the transfer function makes non-transparent.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/SubField.h"

namespace shadowless
{
/**
 * The cells of `whole` (FieldGrid::forVolume) that may classify with a non-zero mask
 * under `table` (classifyMedium), found from the scalars without classifying: the
 * bounding box of the volume's cells (between 2^3 points) whose scalar range reaches an
 * opacity-table entry above 0 (widened by two entries for rounding), in field cells,
 * widened by one cell. A superset of the box of the mask; empty when no scalar can be
 * opaque. Non-finite scalars are ignored (they classify as transparent). Threads as
 * AmbientFieldParams::threads.
 */
CellRange possiblyOpaqueCells(const VolumeView& volume, const TransferTable& table, const FieldGrid& whole,
  int threads = 0);

/// The cells [lo, hi) of `mask` (one byte per cell of a grid of `dims`) that are 1;
/// empty when none is.
CellRange maskBounds(const std::vector<std::uint8_t>& mask, const std::array<int, 3>& dims);

/**
 * The crop of the field: `bounds` (cells of `whole` holding every mask cell) widened by
 * FieldCropPadding cells and clamped to `whole`, so that every interpolation stencil
 * around an opaque sample reads inside it and a stencil outside it reads zero cells, as
 * the whole grid does. With `blockAlign` (reflected rays, whose tracer skips empty
 * blocks of 8^3 cells from the grid's first cell) each end is moved out to a multiple of
 * 8 cells (or the whole grid's end), so that the tracer's blocks are the whole grid's.
 * An empty `bounds` gives the whole grid's first cell (a field of one zero cell).
 */
CellRange fieldCrop(const CellRange& bounds, const FieldGrid& whole, bool blockAlign);

/// Cells of padding around the mask's box (the interpolation's stencil reaches one cell).
constexpr int FieldCropPadding = 1;

/**
 * The medium on the cells `target` of `whole`, from one classified on the cells `source`
 * of it (`medium.grid`): cells outside `source` are transparent (logT 0, mask 0), as the
 * bound of possiblyOpaqueCells guarantees.
 */
ClassifiedMedium cropMedium(const ClassifiedMedium& medium, const CellRange& source, const FieldGrid& whole,
  const CellRange& target);
} // namespace shadowless
