// The field only where light can matter (shadowless/FieldCrop.h, docs/core.md "The
// field's crop"): a cropped field is a box of the whole grid's cells holding every cell
// the mask can make non-zero plus one cell, it equals the whole grid's field there to
// float rounding (F0 = 0 and F0 > 0, float16, both sampling rules, coarse grids,
// anisotropic spacing, a body touching the volume's faces), the whole field is 0
// outside it, both interpolate alike everywhere and render the same image; discs with a
// rim keep the whole grid; the scan's bound holds the mask for random transfer functions.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/FieldCrop.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/Interpolation.h"

#include <random>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
/// Cells of `whole` the crop's grid starts at (its origin on the whole grid's corners).
std::array<int, 3> cropOffset(const AmbientField& crop, const AmbientField& whole, bool& aligned)
{
  std::array<int, 3> o{};
  aligned = true;
  for (int a = 0; a < 3; ++a)
  {
    const double c = (crop.grid().origin[a] - whole.grid().origin[a]) / whole.grid().spacing[a];
    o[a] = static_cast<int>(std::lround(c));
    aligned = aligned && std::abs(c - o[a]) < 1e-9 && crop.grid().spacing[a] == whole.grid().spacing[a] &&
      o[a] >= 0 && o[a] + crop.grid().dims[a] <= whole.grid().dims[a];
  }
  return o;
}

struct Comparison
{
  double worstRelative = 0.0; ///< over the crop's cells
  bool zeroOutside = true;    ///< the whole field outside the crop
  double worstInterpolated = 0.0;
  double worstPixel = 0.0;
};

Comparison compare(const Phantom& p, const TransferTable& t, const AmbientField& crop, const AmbientField& whole)
{
  Comparison c;
  bool aligned = false;
  const std::array<int, 3> o = cropOffset(crop, whole, aligned);
  const FieldGrid& g = whole.grid();
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i)
      {
        const int ci = i - o[0], cj = j - o[1], ck = k - o[2];
        const float w = whole.at(i, j, k);
        if (ci < 0 || cj < 0 || ck < 0 || ci >= crop.grid().dims[0] || cj >= crop.grid().dims[1] ||
          ck >= crop.grid().dims[2])
        {
          c.zeroOutside = c.zeroOutside && w == 0.0f;
          continue;
        }
        const double d = std::abs(double(crop.at(ci, cj, ck)) - w);
        c.worstRelative = std::max(c.worstRelative, d / std::max(double(w), 1e-3));
      }
  std::mt19937 rng(11);
  const Box box = p.view.cellBox();
  for (AmbientInterpolation mode :
    { AmbientInterpolation::InverseDistance, AmbientInterpolation::MaskedTrilinear, AmbientInterpolation::Trilinear })
  {
    for (int n = 0; n < 3000; ++n)
    {
      glm::dvec3 q;
      for (int a = 0; a < 3; ++a)
      {
        q[a] = std::uniform_real_distribution<double>(box.min[a] - 1.0, box.max[a] + 1.0)(rng);
      }
      c.worstInterpolated = std::max(c.worstInterpolated,
        static_cast<double>(std::abs(interpolateField(crop, q, mode) - interpolateField(whole, q, mode))));
    }
  }
  RenderParams rp;
  rp.width = rp.height = 48;
  const Camera cam = Camera::framing(p.view.pointBox(), 30, 20);
  const Image a = renderFusion(p.view, t, &crop, cam, rp);
  const Image b = renderFusion(p.view, t, &whole, cam, rp);
  for (std::size_t i = 0; i < a.rgba.size(); ++i)
  {
    c.worstPixel = std::max(c.worstPixel, std::abs(double(a.rgba[i]) - b.rgba[i]));
  }
  return c;
}

/// The crop the rule asks for: the whole grid's mask, its box, fieldCrop of it.
CellRange expectedCrop(const Phantom& p, const TransferTable& t, const AmbientFieldParams& params)
{
  const FieldGrid g = FieldGrid::forVolume(p.view, params.resolutionDivisor);
  const ClassifiedMedium m = classifyMedium(p.view, t, g, params.resolutionDivisor, 1);
  return fieldCrop(maskBounds(m.mask, g.dims), g, params.f0 > 0.0);
}

void checkCase(const char* name, const Phantom& p, const TransferTable& t, AmbientFieldParams params)
{
  params.crop = false; // fieldParams' default
  const AmbientField whole = computeAmbientField(p.view, t, params);
  params.crop = true;
  const AmbientField crop = computeAmbientField(p.view, t, params);
  bool aligned = false;
  const std::array<int, 3> o = cropOffset(crop, whole, aligned);
  const CellRange want = expectedCrop(p, t, params);
  bool rule = aligned;
  for (int a = 0; a < 3; ++a)
  {
    rule = rule && o[a] == want.lo[a] && o[a] + crop.grid().dims[a] == want.hi[a];
  }
  const Comparison c = compare(p, t, crop, whole);
  const double kept = double(crop.grid().cellCount()) / whole.grid().cellCount();
  check(rule && crop.wholeGrid.dims == whole.grid().dims,
    fmt("%s: the crop is cells %d..%d x %d..%d x %d..%d of %dx%dx%d (%.0f%%), the mask's box padded by %d", name,
      o[0], o[0] + crop.grid().dims[0], o[1], o[1] + crop.grid().dims[1], o[2], o[2] + crop.grid().dims[2],
      whole.grid().dims[0], whole.grid().dims[1], whole.grid().dims[2], 100 * kept, FieldCropPadding));
  check(c.zeroOutside, fmt("%s: the whole field is 0 outside the crop", name));
  const double cellTol = params.precision == FieldPrecision::Float16 ? 1e-3 : 2e-5;
  check(c.worstRelative <= cellTol, fmt("%s: crop = whole field in every crop cell, worst %.2e relative (<= %.0e)",
                                      name, c.worstRelative, cellTol));
  check(c.worstInterpolated <= cellTol && c.worstPixel <= cellTol,
    fmt("%s: interpolation anywhere (3 modes) differs by %.2e, the CPU image by %.2e (<= %.0e)", name,
      c.worstInterpolated, c.worstPixel, cellTol));
  check(crop.audit.budgetDroppedRays == 0 && whole.audit.budgetDroppedRays == 0 &&
      crop.voxelLightUpdates <= whole.voxelLightUpdates,
    fmt("%s: no ray dropped; %llu of %llu voxel-light updates", name, (unsigned long long)crop.voxelLightUpdates,
      (unsigned long long)whole.voxelLightUpdates));
}

/// A ball off centre that reaches past the volume's -x face.
Phantom cornerBall()
{
  Phantom p(40, 28, 20, glm::dvec3(1.0, 1.0, 1.6), glm::dvec3(-3.0, 2.0, 1.0));
  const glm::dvec3 c = p.point(2, 10, 8);
  p.fill([&](const glm::dvec3& x) { return 0.5 * (1.0 - std::tanh((glm::length(x - c) - 8.0) / 1.5)); });
  return p;
}

void equalsTheWholeField()
{
  const Phantom ball = ballPhantom(40, 9.0);
  const Phantom corner = cornerBall();
  AmbientFieldParams p = fieldParams(24);
  checkCase("ball, step TF", ball, stepTable(0.5, 0.8), p);
  checkCase("ball, soft ramp", ball, rampTable(0.3), p);
  checkCase("corner ball touching a face, anisotropic", corner, stepTable(0.4, 0.6), p);
  p.sampling = FieldSampling::EntryExitMean;
  checkCase("ball, entry-exit-mean", ball, stepTable(0.5, 0.8), p);
  p = fieldParams(24, 2);
  checkCase("ball, field scale 1/2", ball, stepTable(0.5, 0.8), p);
  p.precision = FieldPrecision::Float16;
  checkCase("corner ball, scale 1/2, float16", corner, rampTable(0.5), p);
  p = fieldParams(12);
  p.f0 = 0.04;
  p.energyAudit = true;
  checkCase("ball, F0 0.04 (blocks aligned to 8)", ball, stepTable(0.5, 0.8), p);
  p.f0 = 0.5;
  p.reflectionGenerations = 2;
  checkCase("corner ball, F0 0.5, 2 generations", corner, stepTable(0.4, 0.6), p);
}

void rimKeepsTheWholeGrid()
{
  const Phantom ball = ballPhantom(32, 6.0);
  AmbientFieldParams p = fieldParams(12);
  p.crop = true;
  p.discRadiusScale = 0.8;
  const AmbientField f = computeAmbientField(ball.view, stepTable(0.5, 0.8), p);
  check(f.grid().dims == f.wholeGrid.dims && f.grid().origin == f.wholeGrid.origin,
    fmt("DiscRadiusScale 0.8: the whole %dx%dx%d grid (the rim's penumbra depends on where the sweep starts)",
      f.grid().dims[0], f.grid().dims[1], f.grid().dims[2]));
}

void transparentGivesOneZeroCell()
{
  const Phantom ball = ballPhantom(24, 6.0);
  const TransferTable t = constantTable(0.0); // no opacity anywhere
  AmbientFieldParams p = fieldParams(12);
  p.crop = true;
  const AmbientField f = computeAmbientField(ball.view, t, p);
  check(f.grid().cellCount() == 1 && f.at(0) == 0.0f && f.voxelLightUpdates == 12,
    fmt("a transparent TF: a field of one zero cell (%dx%dx%d)", f.grid().dims[0], f.grid().dims[1], f.grid().dims[2]));
}

void scanBoundsTheMask()
{
  std::mt19937 rng(5);
  const Phantom ball = ballPhantom(30, 8.0, 3.0);
  int held = 0, cases = 60;
  for (int n = 0; n < cases; ++n)
  {
    // A narrow opacity band anywhere in [0, 1]: thin shells, cut where tanh is steep.
    const double c = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    const double w = std::uniform_real_distribution<double>(1e-4, 0.05)(rng);
    TransferFunction tf;
    for (const std::pair<double, double> node : { std::make_pair(0.0, 0.0), std::make_pair(c - w, 0.0),
           std::make_pair(c, 0.7), std::make_pair(c + w, 0.0), std::make_pair(1.0, 0.0) })
    {
      tf.opacity.push_back({ node.first, node.second });
    }
    const TransferTable t(tf, 0.0, 1.0);
    for (int d : { 1, 2, 4 })
    {
      const FieldGrid g = FieldGrid::forVolume(ball.view, d);
      const CellRange bound = possiblyOpaqueCells(ball.view, t, g, 1);
      const CellRange mask = maskBounds(classifyMedium(ball.view, t, g, d, 1).mask, g.dims);
      bool ok = true;
      for (int a = 0; a < 3 && !mask.empty(); ++a)
      {
        ok = ok && bound.lo[a] <= mask.lo[a] && mask.hi[a] <= bound.hi[a] && mask.lo[a] - bound.lo[a] <= 3 &&
          bound.hi[a] - mask.hi[a] <= 3;
      }
      held += ok ? 1 : 0;
    }
  }
  check(held == 3 * cases, fmt("the scan's bound holds the mask's box, within 3 cells, for %d of %d random bands",
                             held, 3 * cases));
}
} // namespace

int main()
{
  return runTests("TestFieldCrop",
    { { "a crop equals the whole field where it is read", equalsTheWholeField },
      { "discs with a rim keep the whole grid", rimKeepsTheWholeGrid },
      { "a transparent TF needs one cell", transparentGivesOneZeroCell },
      { "the scan's bound holds the mask", scanBoundsTheMask } });
}
