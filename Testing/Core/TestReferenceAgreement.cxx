// The sweep against two independent references (algorithm.md section 5, checks 6 and 7):
// photon shooting with weight-normalised splatting and a brute-force gather, on a
// smooth-TF phantom; and the step-size and disc-density invariance of the references.

#include "Phantoms.h"
#include "Reference.h"
#include "TestHarness.h"

#include "shadowless/AmbientField.h"

using namespace shadowless;
using namespace shadowless_test;

namespace
{
void sweepAgrees()
{
  Phantom ball = ballPhantom(24, 7.0, 2.0);
  const TransferTable table = rampTable(0.35);
  for (int divisor : { 1, 2 })
  {
    const AmbientFieldParams p = fieldParams(72, divisor);
    const std::vector<float> sweep = computeAmbientField(ball.view, table, p).toFloat32();
    const std::vector<float> gather = gatherReference(ball.view, table, p).values;
    const std::vector<float> shoot = shootingReference(ball.view, table, p, 0.5, 0.5).values;
    auto mask = [&](std::size_t i) { return gather[i] > 0.0f; };
    const double eg = relativeL2(sweep, gather, mask);
    const double es = relativeL2(sweep, shoot, mask);
    const double gs = relativeL2(shoot, gather, mask);
    check(eg < 0.02, fmt("divisor %d: sweep vs gather %.2f%% < 2%%", divisor, 100 * eg));
    // On the coarse 12^3 grid of divisor 2 the shooting's trilinear splat spans a sixth
    // of the ball and the shooting itself is 2.4% from the converged gather.
    const double limit = divisor == 1 ? 0.02 : 0.04;
    check(es < limit, fmt("divisor %d: sweep vs shooting %.2f%% < %.0f%% (shooting vs gather %.2f%%)", divisor,
      100 * es, 100 * limit, 100 * gs));
  }
}

void stepAndDiscInvariance()
{
  Phantom ball = ballPhantom(20, 6.0, 2.0);
  const TransferTable table = rampTable(0.35);
  const AmbientFieldParams p = fieldParams(24);
  const auto base = shootingReference(ball.view, table, p, 0.5, 0.5).values;
  const auto halfStep = shootingReference(ball.view, table, p, 0.5, 0.25).values;
  const auto halfDisc = shootingReference(ball.view, table, p, 0.25, 0.5).values;
  auto mask = [&](std::size_t i) { return base[i] > 0.0f; };
  const double es = relativeL2(halfStep, base, mask), ed = relativeL2(halfDisc, base, mask);
  check(es < 0.02, fmt("shooting: halving the step changes V by %.2f%% < 2%%", 100 * es));
  check(ed < 0.02, fmt("shooting: halving the disc spacing changes V by %.2f%% < 2%%", 100 * ed));
  const auto g1 = gatherReference(ball.view, table, p, 0.25).values;
  const auto g2 = gatherReference(ball.view, table, p, 0.125).values;
  const double eg = relativeL2(g1, g2, mask);
  check(eg < 0.001, fmt("gather: halving the step changes V by %.3f%% < 0.1%% (converged)", 100 * eg));
}
} // namespace

int main()
{
  return runTests("TestReferenceAgreement",
    { { "sweep vs shooting vs gather", sweepAgrees }, { "step and disc-density invariance", stepAndDiscInvariance } });
}
