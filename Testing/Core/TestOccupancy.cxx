// The empty-space-skipping grid (shadowless::computeOccupancy), shared by the VTK mapper
// and the GL host: block counts, exactness at block faces (one point of overlap), the
// texel-centre neighbourhood of the table, non-finite scalars, typed input, bad input.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/Occupancy.h"

#include <cmath>
#include <limits>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
std::size_t block(const OccupancyGrid& g, int bx, int by, int bz)
{
  return (static_cast<std::size_t>(bz) * g.dims[1] + by) * g.dims[0] + bx;
}

void blockCounts()
{
  Phantom p(17, 9, 1); // 16 and 8 cells: 2 x 1 blocks; one point thick: 1
  const OccupancyGrid g = computeOccupancy(p.view, stepTable(0.5, 0.5));
  check(g.dims[0] == 2 && g.dims[1] == 1 && g.dims[2] == 1 && g.blockSize == 8, "blocks per axis: ceil(cells / 8)");
  check(g.occupied.size() == g.blockCount(), "one entry per block");
  Phantom q(18, 9, 2);
  const OccupancyGrid h = computeOccupancy(q.view, stepTable(0.5, 0.5), 4);
  check(h.dims[0] == 5 && h.dims[1] == 2 && h.dims[2] == 1 && h.blockSize == 4, "block size 4: ceil(17/4), ceil(8/4), 1");
}

void exactAtFaces()
{
  // Zero everywhere except one point on the face x = 8 between blocks 0 and 1: both read
  // it (block 0 through its one point of overlap), so both must be occupied.
  Phantom p(25, 9, 9);
  p.at(8, 4, 4) = 1.0f;
  const OccupancyGrid g = computeOccupancy(p.view, stepTable(0.5, 0.5));
  check(g.dims[0] == 3, "three blocks along x");
  check(g.occupied[block(g, 0, 0, 0)] == 1 && g.occupied[block(g, 1, 0, 0)] == 1, "a face point occupies both blocks");
  check(g.occupied[block(g, 2, 0, 0)] == 0, "the far block stays empty");
  // Opacity only at the very top of the range: the block's range [0, 0] is empty.
  Phantom e(9, 9, 9);
  const OccupancyGrid none = computeOccupancy(e.view, stepTable(0.5, 0.5));
  check(none.occupied[0] == 0, "an all-transparent block is empty");
  // Constant opacity everywhere (entry 0 non-zero): occupied.
  const OccupancyGrid all = computeOccupancy(e.view, constantTable(0.2));
  check(all.occupied[0] == 1, "a block of opaque-classified values is occupied");
}

void tableNeighbourhood()
{
  // A value just below the step classifies through the next table entry too (texel-centre
  // linear lookup reads floor(c) and floor(c) + 1), so its block must count as occupied
  // exactly when that entry is non-zero.
  const TransferTable t = stepTable(0.5, 0.5, 0.002);
  const std::vector<float>& a = t.opacityTable();
  int first = 0;
  while (first < t.width() && !(a[first] > 0.0f))
    ++first;
  const double w = t.width();
  Phantom p(9, 9, 9);
  p.at(4, 4, 4) = static_cast<float>((first - 1 + 0.5 + 0.25) / w); // c = first - 0.75 -> entries first-1, first
  check(computeOccupancy(p.view, t).occupied[0] == 1, "a value whose lookup reaches the first opaque entry occupies");
  p.at(4, 4, 4) = static_cast<float>((first - 2 + 0.5 + 0.25) / w); // entries first-2, first-1: both zero
  check(computeOccupancy(p.view, t).occupied[0] == 0, "a value two entries below it does not");
}

void nonFinite()
{
  Phantom p(9, 9, 9);
  p.at(1, 1, 1) = std::numeric_limits<float>::quiet_NaN();
  p.at(2, 2, 2) = std::numeric_limits<float>::infinity();
  check(computeOccupancy(p.view, stepTable(0.5, 0.5)).occupied[0] == 0, "NaN and Inf scalars are ignored");
}

void typedInput()
{
  std::vector<std::int16_t> v(9 * 9 * 9, -1000);
  v[4 * 81 + 4 * 9 + 4] = 400;
  VolumeView view;
  view.data = v.data();
  view.type = ScalarType::Int16;
  view.dims = { 9, 9, 9 };
  TransferFunction tf;
  tf.opacity = { { -1000, 0.0 }, { 100, 0.0 }, { 300, 0.5 } };
  tf.color = { { -1000, 1, 1, 1 } };
  const TransferTable t(tf, -1000, 400);
  check(computeOccupancy(view, t).occupied[0] == 1, "int16 scalars: a bone voxel occupies its block");
  v[4 * 81 + 4 * 9 + 4] = -1000;
  check(computeOccupancy(view, t).occupied[0] == 0, "int16 scalars: air only is empty");
}

void badInput()
{
  Phantom p(9, 9, 9);
  expectInvalid([&] { computeOccupancy(p.view, rampTable(0.5), 0); }, "block size is 0", "block size 0");
  VolumeView empty = p.view;
  empty.dims = { 0, 9, 9 };
  expectInvalid([&] { computeOccupancy(empty, rampTable(0.5)); }, "", "an empty volume");
}
} // namespace

int main()
{
  return runTests("TestOccupancy",
    { { "block counts", blockCounts }, { "exact at block faces", exactAtFaces },
      { "table neighbourhood", tableNeighbourhood }, { "non-finite scalars", nonFinite },
      { "typed input", typedInput }, { "bad input", badInput } });
}
