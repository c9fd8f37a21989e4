// Physical checks of the swept ambient field (algorithm.md section 5, checks 1-4, 8):
// energy closure, bounds, Beer-Lambert, homogeneous media, coverage and the disc rim.

#include "Phantoms.h"
#include "Reference.h"
#include "SweepInternal.h"
#include "TestHarness.h"

#include "shadowless/AmbientField.h"
#include "shadowless/Enums.h"

#include <algorithm>
#include <cmath>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
void energyClosure()
{
  Phantom ball = ballPhantom(24, 7.0);
  const TransferTable table = rampTable(0.5);
  for (double f0 : { 0.0, 0.04 })
  {
    AmbientFieldParams p = fieldParams(72);
    p.f0 = f0;
    p.energyAudit = true;
    const AmbientField field = computeAmbientField(ball.view, table, p);
    const EnergyAudit& a = field.audit;
    check(a.relativeClosureError() < 1e-5,
      fmt("sweep F0=%.2f: emitted %.6g = absorbed %.6g + exited %.6g + terminated %.3g + capped %.3g; "
          "closure error %.2e < 1e-5 (%llu reflected rays)",
        f0, a.emitted, a.absorbed, a.exited, a.terminated, a.capped, a.relativeClosureError(),
        static_cast<unsigned long long>(a.reflectedRays)));
    check(a.absorbed > 0.01 * a.emitted, fmt("the ball absorbs a real share: %.3f", a.absorbed / a.emitted));
    if (f0 > 0.0)
    {
      check(a.reflectedRays > 0, "F0 > 0 spawns reflected rays");
    }
    const ReferenceResult shot = shootingReference(ball.view, table, p, 1.0, 1.0);
    check(shot.audit.relativeClosureError() < 1e-6,
      fmt("shooting F0=%.2f: closure error %.2e < 1e-6 (terminated+capped %.2e of emitted)", f0,
        shot.audit.relativeClosureError(), (shot.audit.terminated + shot.audit.capped) / shot.audit.emitted));
  }
}

void bounds()
{
  Phantom ball = ballPhantom(24, 7.0);
  const TransferTable soft = rampTable(0.5);
  const AmbientField field = computeAmbientField(ball.view, soft, fieldParams(72));
  const ClassifiedMedium m = classifyMedium(ball.view, soft, field.grid(), 1, 0);
  float vmin = 1e30f, vmax = -1e30f;
  bool zeroWhereTransparent = true;
  for (std::size_t i = 0; i < field.grid().cellCount(); ++i)
  {
    const float v = field.at(i);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
    if (!m.mask[i] && v != 0.0f)
    {
      zeroWhereTransparent = false;
    }
  }
  check(vmin >= 0.0f && vmax <= 1.0f, fmt("F0 = 0: 0 <= V <= 1 (min %.4f, max %.4f)", vmin, vmax));
  check(zeroWhereTransparent, "V is exactly 0 wherever the opacity is 0");

  // A fully opaque ball: light cannot reach its interior.
  const TransferTable opaque = stepTable(0.5, 1.0);
  const AmbientField of = computeAmbientField(ball.view, opaque, fieldParams(72));
  const glm::dvec3 c(11.5);
  float deep = 0.0f, surface = 1.0f;
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i)
      {
        const double r = glm::length(of.grid().cellCenter(i, j, k) - c);
        if (r < 4.0)
        {
          deep = std::max(deep, of.at(i, j, k));
        }
      }
  check(deep < 1e-6f, fmt("inside an opaque ball V ~ 0 (max %.2e deeper than 3 cells)", deep));
  (void)surface;
}

void beerLambert()
{
  // One light along +z (antipodal N = 1), axis aligned, a slab of constant opacity per
  // unit distance: the light entering the cell at depth k slabs is exactly (1 - alpha)^k;
  // the field records it (SlabEntry) or its mean with the light leaving the cell,
  // (1 - alpha)^k (1 + (1 - alpha)) / 2 (EntryExitMean, the default; docs/core.md, "The
  // surface bias").
  Phantom slab(6, 5, 20);
  const double alpha = 0.1;
  const TransferTable table = constantTable(alpha);
  for (FieldSampling rule : { FieldSampling::SlabEntry, FieldSampling::EntryExitMean })
  {
    const bool mean = rule == FieldSampling::EntryExitMean;
    AmbientFieldParams p = fieldParams(1);
    p.sampling = rule;
    const AmbientField field = computeAmbientField(slab.view, table, p);
    double worst = 0.0;
    for (int k = 0; k < 20; ++k)
    {
      const int depth = 19 - k;
      const double expect = std::pow(1.0 - alpha, depth) * (mean ? 0.5 * (2.0 - alpha) : 1.0);
      for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 6; ++i)
        {
          worst = std::max(worst, std::abs(field.at(i, j, k) - expect) / expect);
        }
    }
    check(worst < 1e-5, fmt("%s: V(depth k) = (1 - alpha)^k%s to float precision (max relative error %.2e)",
      fieldSamplingSpec().nameOf(static_cast<int>(rule)), mean ? " (2 - alpha) / 2" : "", worst));

    // The same with a unit distance of 2: the opacity is per 2 units.
    TransferFunction tf;
    tf.opacity = { { 0.0, alpha }, { 1.0, alpha } };
    tf.unitDistance = 2.0;
    const AmbientField f2 = computeAmbientField(slab.view, TransferTable(tf, 0.0, 1.0), p);
    const double expect10 = std::pow(1.0 - alpha, 10 / 2.0) * (mean ? 0.5 * (1.0 + std::sqrt(1.0 - alpha)) : 1.0);
    check(std::abs(f2.at(2, 2, 9) - expect10) / expect10 < 1e-5,
      fmt("%s, unit distance 2: V after 10 slabs = (1 - a)^(10/2)%s (%.6f vs %.6f)",
        fieldSamplingSpec().nameOf(static_cast<int>(rule)), mean ? " (1 + (1 - a)^(1/2)) / 2" : "", f2.at(2, 2, 9),
        expect10));
  }
}

void homogeneous()
{
  Phantom box(20, 18, 16);
  {
    const AmbientField f = computeAmbientField(box.view, constantTable(1e-6), fieldParams(72));
    double sum = 0.0, sum2 = 0.0, vmin = 1.0;
    const std::size_t n = f.grid().cellCount();
    for (std::size_t i = 0; i < n; ++i)
    {
      sum += f.at(i);
      sum2 += double(f.at(i)) * f.at(i);
      vmin = std::min<double>(vmin, f.at(i));
    }
    const double mean = sum / n;
    const double cv = std::sqrt(std::max(0.0, sum2 / n - mean * mean)) / mean;
    check(vmin >= 0.999, fmt("nearly transparent medium: V >= 0.999 everywhere (min %.6f)", vmin));
    check(cv < 1e-3, fmt("nearly transparent medium: coefficient of variation %.2e < 0.1%%", cv));
  }
  {
    // Constant finite opacity: V equals the mean over lights of what the field's rule
    // records of the light (1 - a)^(chord / unit) entering each cell's slab.
    const double alpha = 0.05;
    const AmbientFieldParams p = fieldParams(72);
    const AmbientField f = computeAmbientField(box.view, constantTable(alpha), p);
    const LightRig rig(72, LightSet::Antipodal, p.discRadiusScale, f.grid().box(), box.view.direction);
    const Box b = f.grid().box();
    std::vector<float> analytic(f.grid().cellCount());
    for (int k = 0; k < f.grid().dims[2]; ++k)
      for (int j = 0; j < f.grid().dims[1]; ++j)
        for (int i = 0; i < f.grid().dims[0]; ++i)
        {
          const glm::dvec3 x = f.grid().cellCenter(i, j, k);
          double s = 0.0;
          for (const auto& l : rig.lights())
          {
            const glm::dvec3 start = x + 0.5 * slabStep(f.grid(), l.omega) * l.omega;
            double chord = std::numeric_limits<double>::infinity();
            for (int a = 0; a < 3; ++a)
            {
              if (l.omega[a] > 1e-12)
                chord = std::min(chord, (b.max[a] - start[a]) / l.omega[a]);
              else if (l.omega[a] < -1e-12)
                chord = std::min(chord, (b.min[a] - start[a]) / l.omega[a]);
            }
            // The light entering the cell's slab, recorded by the field's rule with the
            // slab's own optical depth along the light (docs/core.md, "The surface bias").
            const double t = slabStep(f.grid(), l.omega);
            const double lt = t * std::log1p(-alpha);
            const double mu = f.grid().spacing[sweepAxis(f.grid(), l.omega)] / t;
            double out = 0.0;
            s += detail::recordLight(p.sampling, std::pow(1.0 - alpha, std::max(0.0, chord)), lt, mu, out,
              [](double v) { return std::exp(v); });
          }
          analytic[f.index(i, j, k)] = static_cast<float>(s / rig.count());
        }
    const double err = relativeL2(f.toFloat32(), analytic, [](std::size_t) { return true; });
    check(err < 0.01, fmt("constant alpha %.2f: V matches the analytic chord mean (relative L2 %.3f%%)", alpha, 100 * err));
  }
}

void coverage()
{
  // Every cell is reached by all N beams when r_L >= R: the "count field".
  Phantom box(16, 16, 16);
  const AmbientField f = computeAmbientField(box.view, constantTable(1e-9), fieldParams(72));
  double minCount = 1e30;
  for (std::size_t i = 0; i < f.grid().cellCount(); ++i)
  {
    minCount = std::min(minCount, double(f.at(i)) * 72.0);
  }
  check(minCount > 72.0 * (1.0 - 1e-6), fmt("count field: every cell sees all 72 beams (min %.4f)", minCount));

  // Every outer-surface voxel of an opaque object is lit.
  Phantom ball = ballPhantom(24, 7.0);
  const TransferTable opaque = stepTable(0.5, 1.0);
  const AmbientField of = computeAmbientField(ball.view, opaque, fieldParams(72));
  const ClassifiedMedium m = classifyMedium(ball.view, opaque, of.grid(), 1, 0);
  int surfaceCells = 0, black = 0;
  const auto& d = of.grid().dims;
  for (int k = 1; k < d[2] - 1; ++k)
    for (int j = 1; j < d[1] - 1; ++j)
      for (int i = 1; i < d[0] - 1; ++i)
      {
        const std::size_t idx = of.index(i, j, k);
        if (!m.mask[idx])
          continue;
        const bool exposed = !m.mask[of.index(i - 1, j, k)] || !m.mask[of.index(i + 1, j, k)] ||
          !m.mask[of.index(i, j - 1, k)] || !m.mask[of.index(i, j + 1, k)] || !m.mask[of.index(i, j, k - 1)] ||
          !m.mask[of.index(i, j, k + 1)];
        if (exposed)
        {
          ++surfaceCells;
          black += of.at(idx) > 0.0f ? 0 : 1;
        }
      }
  check(surfaceCells > 100 && black == 0,
    fmt("opaque ball: %d of %d outer-surface cells are black (expect 0)", black, surfaceCells));

  // Below radius scale 1 the discs leave the rim unlit; the loss shrinks monotonically.
  int last = 1 << 30;
  bool monotone = true;
  int atOne = -1;
  for (double r : { 0.4, 0.6, 0.8, 0.9, 1.0, 1.001 })
  {
    AmbientFieldParams p = fieldParams(72);
    p.discRadiusScale = r;
    p.energyAudit = true;
    const AmbientField fr = computeAmbientField(box.view, constantTable(1e-9), p);
    int under = 0;
    for (std::size_t i = 0; i < fr.grid().cellCount(); ++i)
    {
      under += fr.at(i) < 1.0f - 0.5f / 72.0f ? 1 : 0;
    }
    std::printf("        radius scale %.3f: %d under-covered cells, audit closure %.1e (clipped %.3g)\n", r,
      under, fr.audit.relativeClosureError(), fr.audit.clipped);
    monotone = monotone && under <= last;
    last = under;
    if (r == 1.0)
    {
      atOne = under;
    }
    check(fr.audit.relativeClosureError() < 1e-5, fmt("radius %.3f: audit closes with the rim", r));
  }
  check(monotone, "under-covered cells fall monotonically with the disc radius");
  check(atOne == 0 && last == 0, "no cell is under-covered at radius scale >= 1");
}
} // namespace

int main()
{
  return runTests("TestFieldPhysics",
    { { "energy closure (F0 = 0, 0.04; sweep and shooting)", energyClosure }, { "bounds", bounds },
      { "Beer-Lambert", beerLambert }, { "homogeneous medium", homogeneous }, { "coverage", coverage } });
}
