// The field where the viewer reads it (docs/core.md, "The surface bias"): on an opaque
// surface whose optical depth per default field cell is above 1, at the default field
// scale, the entry-exit mean's error at the visible surface against a field-free ground
// truth (the mean transmittance over 64 directions, SurfaceBias.h) is bounded and well
// below the slab entry's (the light entering each cell's slab, FieldSampling::SlabEntry),
// which is too bright there; and over a smooth, gently curved surface the contours both
// rules draw (the wood grain) shrink with the cell size.

#include "Phantoms.h"
#include "SurfaceBias.h"
#include "TestHarness.h"

#include "shadowless/AmbientField.h"
#include "shadowless/Enums.h"

#include <algorithm>
#include <cmath>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
AmbientField fieldWith(const Phantom& p, const TransferTable& table, FieldSampling sampling)
{
  // Field scale 1/2 (the default before the trade study, and the quality preset
  // Interactive's): the opaque ball's optical depth per cell is then 3.2.
  AmbientFieldParams params = fieldParams(72, 2);
  params.sampling = sampling;
  return computeAmbientField(p.view, table, params);
}

// An opaque ball of radius 11 (a 1-unit edge) in a 32^3 box, opacity 0.8 per unit:
// extinction 1.61, 3.2 per default cell of 2 units; the penetration depth 0.62 is a
// third of a cell.
void opaqueBall()
{
  const Phantom ball = ballPhantom(32, 11.0, 0.5);
  const TransferTable table = stepTable(0.5, 0.8, 0.2);
  const std::vector<Camera> views = { Camera::framing(ball.view.pointBox(), 0.0, 0.0),
    Camera::framing(ball.view.pointBox(), 35.0, 40.0) };
  const BiasProbe probe = makeBiasProbe(ball.view, table, views, 24, 150, 64);
  const SurfaceBias before = measureSurfaceBias(probe, fieldWith(ball, table, FieldSampling::SlabEntry));
  const SurfaceBias after = measureSurfaceBias(probe, fieldWith(ball, table, FieldSampling::EntryExitMean));
  std::printf("  %zu visible samples over %d pixels, %d interior points\n", probe.samples.size(),
    after.visible.count, after.interior.count);
  std::printf("  slab entry:  visible %.1f%% (ratio %.3f), interior %.1f%% (ratio %.3f)\n",
    100 * before.visible.relativeL2, before.visible.ratio, 100 * before.interior.relativeL2, before.interior.ratio);
  std::printf("  %s: visible %.1f%% (ratio %.3f), interior %.1f%% (ratio %.3f)\n",
    fieldSamplingSpec().nameOf(static_cast<int>(FieldSampling::EntryExitMean)), 100 * after.visible.relativeL2,
    after.visible.ratio, 100 * after.interior.relativeL2, after.interior.ratio);
  check(before.visible.ratio > 1.3, fmt("the slab-entry rule is too bright at the visible surface (%.2fx > 1.3x)",
    before.visible.ratio));
  // The bound: the same rule on a field of twice the resolution is 28.7% off here, so
  // what is left is the interpolation's at a ball of 5.5 cells (masked trilinear
  // extrapolates the first cell centre's value to the surface), not the rule's; 35%
  // leaves a fifth of margin over the 29.1% measured.
  check(after.visible.relativeL2 < 0.35,
    fmt("entry-exit-mean: visible error %.1f%% < 35%%", 100 * after.visible.relativeL2));
  check(after.visible.relativeL2 < 0.65 * before.visible.relativeL2,
    fmt("entry-exit-mean: visible error %.1f%% < 0.65 x the slab entry's %.1f%%", 100 * after.visible.relativeL2,
      100 * before.visible.relativeL2));
  check(std::abs(after.visible.ratio - 1.0) < 0.1,
    fmt("entry-exit-mean: visible brightness ratio %.3f within 10%% of the truth", after.visible.ratio));
}
// A gently curved skin-like surface (a paraboloid cap of radius of curvature 60 under a
// 1-unit edge, opacity 0.4 per unit: optical depth 1 per default cell of 2) seen from
// above: its depth in the cell layer it cuts changes slowly, and the value the viewer
// reads changes with that depth, so the field draws contours, one per layer crossed.
// Along a line of pixels through the apex, the ripple of field / truth about its moving
// average measures them: both rules draw them, and they shrink with the cell size.
void smoothSurface()
{
  Phantom cap(72, 72, 24);
  const glm::dvec3 c(35.5, 35.5, 0.0);
  cap.fill([&](const glm::dvec3& x)
    {
      const double dx = x.x - c.x, dy = x.y - c.y;
      const double zs = 18.0 - (dx * dx + dy * dy) / 120.0;
      return 0.5 * (1.0 - std::tanh((x.z - zs) / 1.0));
    });
  const TransferTable table = stepTable(0.5, 0.4, 0.2);
  const int pixels = 160;
  const Camera top = Camera::framing(cap.view.pointBox(), 0.0, 0.0);
  std::vector<WeightedSample> row =
    visibleSamples(cap.view, table, top, pixels, resolveSampleDistance(cap.view, 0.0), 1e-3, pixels / 2);
  for (WeightedSample& s : row)
  {
    s.pixel -= (pixels / 2) * pixels;
  }
  const std::vector<double> truth = groundTruthAt(cap.view, table, row, 64);
  const FieldSampling rules[2] = { FieldSampling::SlabEntry, FieldSampling::EntryExitMean };
  for (FieldSampling rule : rules)
  {
    double ripple[3] = { 0.0, 0.0, 0.0 };
    for (int d = 0; d < 3; ++d)
    {
      AmbientFieldParams params = fieldParams(72, 1 << d);
      params.sampling = rule;
      std::vector<double> f, t;
      visibleAmbient(row, truth, computeAmbientField(cap.view, table, params), AmbientInterpolation::MaskedTrilinear,
        pixels, f, t);
      ripple[d] = contourRipple(f, t, 9);
    }
    const char* name = fieldSamplingSpec().nameOf(static_cast<int>(rule));
    std::printf("  %s: ripple of field / truth along %d pixels at field scale 1, 1/2, 1/4: %.2f%%, %.2f%%, %.2f%%\n",
      name, pixels, 100 * ripple[0], 100 * ripple[1], 100 * ripple[2]);
    check(ripple[1] > 0.02, fmt("%s draws contours at the default scale (ripple %.2f%% > 2%%)", name, 100 * ripple[1]));
    check(ripple[0] < 0.9 * ripple[1] && ripple[1] < ripple[2],
      fmt("%s: the contours shrink with the cell size", name));
  }
}
} // namespace

int main()
{
  return runTests("TestSurfaceBias", { { "opaque ball: error at the visible surface", opaqueBall },
                                  { "smooth surface: contours shrink with the cell size", smoothSurface } });
}
