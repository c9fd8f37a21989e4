// vtkVolumeProperty's gradient opacity (GradientOpacity.h, docs/core.md "Gradient
// opacity"): VTK 9.2's gradient magnitude, the table, and its effect on the CPU ray
// caster, the field's classification, the key lights' shadow medium and the reference
// renderer. The phantom is a ball whose scalars ramp linearly from 1 (a plateau inside
// radius R1) to 0 (outside R2): the gradient is constant in the ramp and 0 elsewhere, so a
// gradient opacity that is 0 below a threshold removes the plateau and the outside and
// keeps the ramp, exactly what a scalar opacity that is 0 at 0 and at 1 keeps.
#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/FusionRayCaster.h"
#include "shadowless/GradientOpacity.h"
#include "shadowless/KeyLights.h"
#include "shadowless/Occupancy.h"
#include "shadowless/ReferenceRenderer.h"

#include <algorithm>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
constexpr int N = 48;
constexpr double R1 = 7.0, R2 = 21.0; // plateau radius, outer radius of the ramp
constexpr double Opacity = 0.1;

Phantom rampBall(double r1 = R1, double r2 = R2)
{
  Phantom p(N, N, N);
  const glm::dvec3 c(0.5 * (N - 1));
  p.fill([&](const glm::dvec3& x) { return std::clamp((r2 - glm::length(x - c)) / (r2 - r1), 0.0, 1.0); });
  return p;
}

TransferFunction colours()
{
  TransferFunction tf;
  tf.color = { { 0.0, 1.0, 0.5, 0.2 }, { 1.0, 0.2, 0.6, 1.0 } };
  return tf;
}

/// Constant scalar opacity, and a gradient opacity 0 below magnitude 0.02 (data units per
/// spacing), 1 above 0.03: the ramp's magnitude is 1 / 14 * 48 / 47 = 0.073.
TransferTable gradientTable()
{
  TransferFunction tf = colours();
  tf.opacity = { { 0.0, Opacity }, { 1.0, Opacity } };
  tf.gradientOpacity = { { 0.0, 0.0 }, { 0.02, 0.0 }, { 0.03, 1.0 } };
  return TransferTable(tf, 0.0, 1.0);
}

/// The scalar-only classification the gradient opacity is equivalent to on this phantom.
TransferTable scalarEquivalentTable()
{
  TransferFunction tf = colours();
  tf.opacity = { { 0.0, 0.0 }, { 0.002, Opacity }, { 0.998, Opacity }, { 1.0, 0.0 } };
  return TransferTable(tf, 0.0, 1.0);
}

TransferTable constantTable()
{
  TransferFunction tf = colours();
  tf.opacity = { { 0.0, Opacity }, { 1.0, Opacity } };
  return TransferTable(tf, 0.0, 1.0);
}

double meanAbs(const Image& a, const Image& b)
{
  double s = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i)
  {
    s += std::abs(a.rgba[i] - b.rgba[i]);
  }
  return s / a.rgba.size();
}

void stencilIsVtks()
{
  // A linear ramp s = 2 x + 3 y - z on spacing (1, 2, 0.5): VTK's magnitude is the
  // gradient times the average spacing times N / (N - 1) (its fetch offset).
  Phantom p(9, 5, 17, glm::dvec3(1.0, 2.0, 0.5));
  p.fill([](const glm::dvec3& x) { return 2.0 * x.x + 3.0 * x.y - x.z; });
  const GradientStencil s = GradientStencil::forVolume(p.view);
  const double avg = 3.5 / 3.0;
  const glm::dvec3 expected(2.0 * avg * 9 / 8, 3.0 * avg * 5 / 4, -1.0 * avg * 17 / 16);
  const auto sample = [&](const glm::dvec3& q) { return sampleScalar(p.view, q); };
  const glm::dvec3 centre(4.0, 4.0, 4.0);
  const double m = gradientMagnitude(sample, centre, s);
  check(std::abs(m - glm::length(expected)) < 1e-9,
    fmt("point data: magnitude %.9f, VTK's rule %.9f", m, glm::length(expected)));
  check(std::abs(s.offset.x - 9.0 / 8.0) < 1e-15 && std::abs(s.offset.z - 0.5 * 17 / 16) < 1e-15,
    "point data: offsets of N / (N - 1) spacings");
  p.view.cellCentred = true;
  const GradientStencil c = GradientStencil::forVolume(p.view);
  check(c.offset == p.view.spacing, "cell data: offsets of one spacing");
  // The per-point factors (the field's) are gradientOpacityAt at the points.
  const Phantom ball = rampBall();
  const TransferTable t = gradientTable();
  const std::vector<float> factors = gradientOpacityVolume(ball.view, t.gradientOpacity(), 2);
  const GradientStencil bs = GradientStencil::forVolume(ball.view);
  const auto ballSample = [&](const glm::dvec3& q) { return sampleScalar(ball.view, q); };
  double worst = 0.0;
  for (int k = 0; k < N; k += 3)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i)
      {
        const float g = gradientOpacityAt(ballSample, ball.point(i, j, k), bs, t.gradientOpacity(), true);
        worst = std::max(worst, std::abs(static_cast<double>(g - factors[(static_cast<std::size_t>(k) * N + j) * N + i])));
      }
  check(worst < 1e-5, fmt("gradientOpacityVolume = gradientOpacityAt at the points (max difference %.2g)", worst));
  Phantom slab(6, 6, 1);
  check(GradientStencil::forVolume(slab.view).weight.z == 0.0, "an axis of one point has no gradient");
}

void tableRules()
{
  TransferFunction tf = colours();
  tf.opacity = { { 0.0, Opacity }, { 1.0, Opacity } };
  const TransferTable none(tf, 0.0, 1.0);
  tf.gradientOpacity = { { 0.0, 1.0 }, { 255.0, 1.0 } }; // VTK's default function
  const TransferTable ones(tf, 0.0, 1.0);
  check(!ones.gradientOpacity().enabled() && ones.opacityHash() == none.opacityHash(),
    "a gradient opacity of 1 everywhere is none: same hash (the field key)");
  const TransferTable g = gradientTable();
  check(g.gradientOpacity().enabled() && g.opacityHash() != none.opacityHash(), "an effective one changes the hash");
  const GradientOpacityTable& t = g.gradientOpacity();
  check(std::abs(t.maxMagnitude() - 0.25) < 1e-15, "the table spans a quarter of the data range (VTK)");
  check(t.factor(0.0, true) == 0.0f && t.factor(0.2, true) == 1.0f && t.factor(1e9, true) == 1.0f &&
      t.factor(std::nan(""), true) == 0.0f,
    "factors: 0 at 0, 1 above the step, clamped, NaN reads as magnitude 0");
  expectInvalid([] { GradientOpacityTable({ { 0.0, 1.5 } }, 1.0); }, "gradient opacity point 0",
    "a gradient opacity above 1 is refused");
}

Camera camera(const Phantom& p)
{
  return Camera::framing(p.view.pointBox(), 30.0, 20.0);
}

RenderParams dvr()
{
  RenderParams rp;
  rp.width = rp.height = 48;
  rp.mode = ShadingMode::PlainDVR;
  rp.sampleDistance = 0.5;
  return rp;
}

void casterRemovesThePlateau()
{
  const Phantom ball = rampBall();
  const Camera cam = camera(ball);
  const Image graded = renderFusion(ball.view, gradientTable(), nullptr, cam, dvr());
  const Image equivalent = renderFusion(ball.view, scalarEquivalentTable(), nullptr, cam, dvr());
  const Image plain = renderFusion(ball.view, constantTable(), nullptr, cam, dvr());
  const double same = meanAbs(graded, equivalent), apart = meanAbs(plain, equivalent);
  check(same < 0.1 * apart && same < 0.01,
    fmt("CPU caster: gradient opacity vs the scalar equivalent %.5f, vs no gradient opacity %.5f", same, apart));
  const float* c = graded.pixel(24, 24);
  const float* q = plain.pixel(24, 24);
  check(1.0f - c[3] > 5.0f * (1.0f - q[3]),
    fmt("the centre ray crosses the shell only: transmittance %.4f (without it %.4f)", 1.0f - c[3], 1.0f - q[3]));
  TransferFunction tf = colours();
  tf.opacity = { { 0.0, Opacity }, { 1.0, Opacity } };
  tf.gradientOpacity = { { 0.0, 1.0 }, { 10.0, 1.0 } };
  check(renderFusion(ball.view, TransferTable(tf, 0.0, 1.0), nullptr, cam, dvr()).rgba == plain.rgba,
    "a gradient opacity of 1 everywhere leaves the image bit-identical");
}

void fieldFollowsTheClassification()
{
  const Phantom ball = rampBall();
  AmbientFieldParams p = fieldParams(24, 2);
  const AmbientField graded = computeAmbientField(ball.view, gradientTable(), p);
  const AmbientField equivalent = computeAmbientField(ball.view, scalarEquivalentTable(), p);
  const AmbientField plain = computeAmbientField(ball.view, constantTable(), p);
  const FieldGrid& g = graded.grid();
  const glm::dvec3 c(0.5 * (N - 1));
  double num = 0.0, den = 0.0, plainDiff = 0.0;
  int interiorLit = 0, interiorCells = 0;
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i)
      {
        const double r = glm::length(g.cellCenter(i, j, k) - c);
        const float a = graded.at(i, j, k), b = equivalent.at(i, j, k);
        if (r < R1 - 3.0)
        {
          ++interiorCells;
          interiorLit += a != 0.0f;
        }
        if (r > R1 + 2.0 && r < R2 - 2.0) // away from the kinks, where the two agree
        {
          num += (a - b) * (a - b);
          den += b * b;
          plainDiff += (plain.at(i, j, k) - b) * (plain.at(i, j, k) - b);
        }
      }
  const double rel = std::sqrt(num / den), relPlain = std::sqrt(plainDiff / den);
  check(interiorCells > 0 && interiorLit == 0,
    fmt("the plateau is empty to the field: %d of %d interior cells hold light", interiorLit, interiorCells));
  // Not exact: VTK's central differences reach about a third of a spacing past each kink
  // of the ramp (their magnitude is above the step's there), a slightly thicker shell.
  check(rel < 0.05 && relPlain > 5.0 * rel,
    fmt("field in the ramp: vs the scalar equivalent %.4f relative L2, vs no gradient opacity %.4f", rel, relPlain));
  AmbientFieldParams q = p;
  const double base = estimatePrecomputeBytes(ball.view, q);
  q.gradientOpacity = true;
  check(estimatePrecomputeBytes(ball.view, q) - base == gradientOpacityVolumeBytes(ball.view),
    "the memory estimate counts the factor volume (one float per point)");
  const ClassifiedMedium m = classifyShadowMedium(ball.view, gradientTable(), 2, 2);
  const std::size_t centre = (static_cast<std::size_t>(m.grid.dims[2] / 2) * m.grid.dims[1] + m.grid.dims[1] / 2) *
      m.grid.dims[0] + m.grid.dims[0] / 2;
  check(m.mask[centre] == 0 && m.logTransmittance[centre] == 0.0f, "the key lights' shadow medium: plateau empty");
}

/// Occupancy: the plateau's blocks (homogeneous, gradient opacity 0) are empty, exactly:
/// no block is emptied where some sample inside it has a non-zero gradient opacity.
void occupancySkipsWhatTheGradientOpacityEmpties()
{
  const Phantom ball = rampBall(14.0, 21.0); // a plateau wider than a block and its reach
  const TransferTable graded = gradientTable();
  const OccupancyGrid with = computeOccupancy(ball.view, graded, 4);
  const OccupancyGrid without = computeOccupancy(ball.view, constantTable(), 4);
  const std::size_t centre = (static_cast<std::size_t>(with.dims[2] / 2) * with.dims[1] + with.dims[1] / 2) *
      with.dims[0] + with.dims[0] / 2;
  const auto empty = [](const OccupancyGrid& g) { return std::count(g.occupied.begin(), g.occupied.end(), 0); };
  check(with.occupied[centre] == 0 && without.occupied[centre] == 1 && empty(without) == 0,
    fmt("the plateau's block is empty with the gradient opacity: %ld of %zu blocks empty (none without)",
      static_cast<long>(empty(with)), with.blockCount()));
  const GradientStencil stencil = GradientStencil::forVolume(ball.view);
  const auto sample = [&](const glm::dvec3& q) { return sampleScalar(ball.view, q); };
  int wrong = 0;
  for (int k = 0; k < N - 1; ++k)
    for (int j = 0; j < N - 1; ++j)
      for (int i = 0; i < N - 1; ++i)
      {
        const std::size_t b = (static_cast<std::size_t>(k / 4) * with.dims[1] + j / 4) * with.dims[0] + i / 4;
        const glm::dvec3 p = ball.point(i, j, k) + 0.5;
        wrong += !with.occupied[b] && gradientOpacityAt(sample, p, stencil, graded.gradientOpacity(), true) > 0.0f;
      }
  check(wrong == 0, fmt("no sample of an emptied block has a gradient opacity (%d do)", wrong));
}

void referenceFollows()
{
  const Phantom ball = rampBall();
  const Camera cam = camera(ball);
  RenderParams rp = dvr();
  rp.mode = ShadingMode::AmbientOnly;
  rp.width = rp.height = 24;
  ReferenceParams ref;
  ref.directions = 32;
  const Image graded = renderReference(ball.view, gradientTable(), cam, rp, ref);
  const Image equivalent = renderReference(ball.view, scalarEquivalentTable(), cam, rp, ref);
  const Image plain = renderReference(ball.view, constantTable(), cam, rp, ref);
  const double same = meanAbs(graded, equivalent), apart = meanAbs(plain, equivalent);
  check(same < 0.1 * apart,
    fmt("reference renderer: vs the scalar equivalent %.5f, vs no gradient opacity %.5f", same, apart));
}
} // namespace

int main()
{
  return runTests("TestGradientOpacity",
    { { "VTK's stencil and magnitude", stencilIsVtks }, { "the table", tableRules },
      { "the CPU caster", casterRemovesThePlateau }, { "the field", fieldFollowsTheClassification },
      { "occupancy", occupancySkipsWhatTheGradientOpacityEmpties }, { "the reference renderer", referenceFollows } });
}
