// Cutting a field to the cells a piece reads (shadowless/SubField.h, docs/distributed.md):
// the cut holds the whole field's values bit for bit, and interpolates, everywhere inside
// the piece, exactly as the whole field does (its edge clamps only where the whole
// grid's does); ranges clamp to the grid; bad ranges are refused.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/Interpolation.h"
#include "shadowless/SubField.h"

#include <random>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
AmbientField ballField(FieldPrecision precision)
{
  static const Phantom p = ballPhantom(24, 7.0);
  AmbientFieldParams params;
  params.numberOfLights = 12;
  params.resolutionDivisor = 1;
  params.precision = precision;
  return computeAmbientField(p.view, stepTable(0.5, 0.5), params);
}

// Pieces of the 24^3 ball as ParaView splits it: point boxes sharing one plane.
const Box Pieces[] = { { glm::dvec3(0, 0, 0), glm::dvec3(23, 11, 23) },
  { glm::dvec3(0, 11, 0), glm::dvec3(12, 23, 23) }, { glm::dvec3(12, 11, 0), glm::dvec3(23, 23, 23) },
  { glm::dvec3(5.3, 7.9, 9.1), glm::dvec3(6.1, 8.2, 17.5) } };

void valuesBitForBit()
{
  for (FieldPrecision precision : { FieldPrecision::Float32, FieldPrecision::Float16 })
  {
    const AmbientField whole = ballField(precision);
    for (const Box& piece : Pieces)
    {
      const CellRange r = cellsCovering(whole.grid(), piece, 1);
      const AmbientField cut = extractCells(whole, r);
      bool same = cut.precision() == precision;
      for (int k = 0; k < cut.grid().dims[2]; ++k)
        for (int j = 0; j < cut.grid().dims[1]; ++j)
          for (int i = 0; i < cut.grid().dims[0]; ++i)
          {
            same = same && cut.at(i, j, k) == whole.at(i + r.lo[0], j + r.lo[1], k + r.lo[2]);
          }
      check(same, fmt("%s: cells %d-%d x %d-%d x %d-%d hold the whole field's values", precisionName(precision),
                    r.lo[0], r.hi[0], r.lo[1], r.hi[1], r.lo[2], r.hi[2]));
    }
  }
}

void interpolatesAsTheWhole()
{
  const AmbientField whole = ballField(FieldPrecision::Float32);
  std::mt19937 rng(7);
  for (const Box& piece : Pieces)
  {
    const AmbientField cut = extractCells(whole, cellsCovering(whole.grid(), piece, 1));
    double worst = 0.0;
    for (AmbientInterpolation mode :
      { AmbientInterpolation::InverseDistance, AmbientInterpolation::MaskedTrilinear, AmbientInterpolation::Trilinear })
    {
      for (int n = 0; n < 2000; ++n)
      {
        glm::dvec3 p;
        for (int a = 0; a < 3; ++a)
        {
          p[a] = std::uniform_real_distribution<double>(piece.min[a], piece.max[a])(rng);
        }
        worst = std::max(worst, static_cast<double>(std::abs(interpolateField(cut, p, mode) - interpolateField(whole, p, mode))));
      }
    }
    check(worst <= 1e-6, fmt("piece (%.1f..%.1f, %.1f..%.1f, %.1f..%.1f): cut and whole interpolate alike, "
                             "largest difference %.2e", piece.min.x, piece.max.x, piece.min.y, piece.max.y, piece.min.z,
                           piece.max.z, worst));
  }
}

void rangesClampAndRefuse()
{
  const AmbientField whole = ballField(FieldPrecision::Float32);
  const CellRange all = cellsCovering(whole.grid(), Box{ glm::dvec3(-100.0), glm::dvec3(100.0) }, 3);
  check(all.lo == std::array<int, 3>{ 0, 0, 0 } && all.hi == whole.grid().dims, "a box beyond the grid clamps to it");
  const CellRange one = cellsCovering(whole.grid(), Box{ glm::dvec3(10.0), glm::dvec3(10.0) }, 0);
  check(one.hi[0] - one.lo[0] == 2, fmt("a point reads 2 cells per axis (got %d)", one.hi[0] - one.lo[0]));
  const FieldGrid sub = subGrid(whole.grid(), one);
  check(sub.spacing == whole.grid().spacing &&
      sub.origin == whole.grid().origin + glm::dvec3(one.lo[0], one.lo[1], one.lo[2]) * whole.grid().spacing,
    "the sub-grid keeps the spacing and starts at its first cell's corner");
  CellRange bad = one;
  bad.hi[2] = whole.grid().dims[2] + 1;
  expectInvalid([&] { extractCells(whole, bad); }, "outside the field's", "a range past the grid is refused");
  bad = one;
  bad.hi[1] = bad.lo[1];
  expectInvalid([&] { extractCells(whole, bad); }, "is empty", "an empty range is refused");
}
} // namespace

int main()
{
  return runTests("TestSubField",
    { { "values bit for bit", valuesBitForBit }, { "interpolates as the whole field", interpolatesAsTheWhole },
      { "ranges clamp and are refused", rangesClampAndRefuse } });
}
