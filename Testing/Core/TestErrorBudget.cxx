// The error budget (ErrorBudget.h): the TF's optical depth per cell against its closed
// form, the model's monotonicity in what it depends on, and the selection: the cheapest
// setting predicted to meet the budget, a tighter budget never cheaper, an impossible
// budget the most accurate setting with met = false, bad budgets refused.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/ErrorBudget.h"
#include "shadowless/Limits.h"

#include <algorithm>
#include <cmath>
#include <limits>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
/// A constant opacity a per unit distance everywhere: every point's one-cell opacity is
/// 1 - (1 - a)^h, so tau = -h ln(1 - a) exactly (every weight is the same).
void opticalDepthClosedForm()
{
  Phantom p(12, 10, 8, glm::dvec3(0.5, 0.5, 2.0));
  const TransferTable table = constantTable(0.3);
  for (double h : { 0.5, 1.0, 2.0 })
  {
    const double tau = opticalDepthPerCell(p.view, table, h);
    const double expected = -h * std::log(1.0 - 0.3);
    check(std::abs(tau - expected) < 1e-5 * expected, "tau at h = " + std::to_string(h) + " is " +
        std::to_string(tau) + ", expected " + std::to_string(expected));
  }
  check(opticalDepthPerCell(p.view, rampTable(0.0), 1.0) == 0.0, "a transparent TF has tau 0");
  expectInvalid([&] { opticalDepthPerCell(p.view, table, 0.0); }, "cell size", "cell size 0 is refused");
}

/// A ball: air does not count, so tau is that of the ball's tissue, and it grows with
/// the cell size.
void opticalDepthIgnoresAir()
{
  const Phantom ball = ballPhantom(24, 6.0, 0.5);
  const TransferTable table = rampTable(0.5);
  const double t1 = opticalDepthPerCell(ball.view, table, 1.0), t2 = opticalDepthPerCell(ball.view, table, 2.0);
  check(t1 > 0.5 * -std::log(0.5) && t1 <= -std::log(0.5) + 1e-6,
    "tau of the ball at h = 1 is " + std::to_string(t1) + ": near its core's -ln(0.5), not diluted by air");
  check(t2 > 1.9 * t1 && t2 < 2.1 * t1, "tau doubles with the cell size");
}

void modelMonotone()
{
  const FieldSetting base{ 72, 2, FieldPrecision::Float32 };
  const double e = predictFieldError(base, FieldSampling::SlabEntry, 0.5);
  check(e > 0.0 && std::isfinite(e), "the prediction is a positive number");
  check(predictFieldError(base, FieldSampling::SlabEntry, 1.0) > e, "more optical depth, more error");
  check(predictFieldError(FieldSetting{ 162, 2, FieldPrecision::Float32 }, FieldSampling::SlabEntry, 0.5) < e,
    "more lights, less error");
  check(predictFieldError(FieldSetting{ 72, 2, FieldPrecision::Float16 }, FieldSampling::SlabEntry, 0.5) >= e,
    "float16 is never predicted more accurate");
  const FieldErrorModel& m = errorModel();
  check(m.entryExitMeanA <= m.slabEntryA, "entry-exit-mean is predicted at most as far off as slab-entry");
}

void selection()
{
  const Phantom ball = ballPhantom(32, 9.0, 1.0);
  const TransferTable table = rampTable(0.2); // soft: budgets of 50% to 20% are met
  double lastCost = 0.0;
  int met = 0;
  for (double budget : { 0.5, 0.3, 0.2, 0.1, 0.05, 0.03, 0.02, 0.01, 0.005 })
  {
    const ErrorBudgetChoice c = chooseFieldSetting(budget, ball.view, table, FieldSampling::EntryExitMean);
    if (!c.met)
    {
      continue;
    }
    check(c.predictedError <= budget, "the choice is predicted to meet " + std::to_string(budget));
    check(c.cost >= lastCost, "a tighter budget (" + std::to_string(budget) + ") never picks a cheaper setting");
    lastCost = c.cost;
    ++met;
    // No cheaper candidate meets it.
    for (const FieldSetting& s : errorBudgetCandidates())
    {
      const double cost = static_cast<double>(s.lights) * FieldGrid::forVolume(ball.view, s.divisor).cellCount();
      const double tau = opticalDepthPerCell(ball.view, table, ball.view.spacing.x * s.divisor);
      if (cost < c.cost)
      {
        check(predictFieldError(s, FieldSampling::EntryExitMean, tau) > budget,
          "a cheaper candidate than the choice does not meet " + std::to_string(budget));
      }
    }
  }
  check(met >= 3, "at least 3 of the budgets are met (" + std::to_string(met) + ")");
  // Impossible: flagged, and the cheapest candidate within 1% of the most accurate one.
  const ErrorBudgetChoice none = chooseFieldSetting(1e-9, ball.view, table, FieldSampling::EntryExitMean);
  check(!none.met, "a budget of 1e-9 is not met");
  double lowest = std::numeric_limits<double>::infinity();
  for (const FieldSetting& s : errorBudgetCandidates())
  {
    const double tau = opticalDepthPerCell(ball.view, table, ball.view.spacing.x * s.divisor);
    lowest = std::min(lowest, predictFieldError(s, FieldSampling::EntryExitMean, tau));
  }
  check(none.predictedError <= 1.01 * lowest, "the impossible budget's choice is within 1% of the most accurate");
  for (const FieldSetting& s : errorBudgetCandidates())
  {
    const double tau = opticalDepthPerCell(ball.view, table, ball.view.spacing.x * s.divisor);
    const double cost = static_cast<double>(s.lights) * FieldGrid::forVolume(ball.view, s.divisor).cellCount();
    if (cost < none.cost)
    {
      check(predictFieldError(s, FieldSampling::EntryExitMean, tau) > 1.01 * lowest,
        "no cheaper candidate is within 1% of the most accurate");
    }
  }
  expectInvalid([&] { chooseFieldSetting(0.0, ball.view, table, FieldSampling::SlabEntry); }, "MaxFieldError",
    "a budget of 0 is refused (0 is off, for the callers)");
  expectInvalid([&] { chooseFieldSetting(1.5, ball.view, table, FieldSampling::SlabEntry); }, "MaxFieldError",
    "a budget above MaxFieldErrorMax is refused");
  expectInvalid([&] { chooseFieldSetting(std::nan(""), ball.view, table, FieldSampling::SlabEntry); },
    "MaxFieldError", "a NaN budget is refused");
}

/// An opaque TF needs a finer (or as fine) field than a soft one for the same budget.
void opaqueNeedsFiner()
{
  const Phantom ball = ballPhantom(32, 9.0, 1.0);
  const ErrorBudgetChoice soft = chooseFieldSetting(0.1, ball.view, rampTable(0.1), FieldSampling::SlabEntry);
  const ErrorBudgetChoice opaque = chooseFieldSetting(0.1, ball.view, rampTable(0.9), FieldSampling::SlabEntry);
  check(opaque.setting.divisor <= soft.setting.divisor, "the opaque TF gets a grid at least as fine");
  check(opaque.cost >= soft.cost || !opaque.met, "the opaque TF costs at least as much");
}
} // namespace

int main()
{
  return runTests("TestErrorBudget",
    { { "optical depth per cell, closed form", opticalDepthClosedForm },
      { "optical depth per cell ignores air", opticalDepthIgnoresAir }, { "the model is monotone", modelMonotone },
      { "selection: cheapest, monotone, impossible, refused", selection },
      { "an opaque TF needs a finer field", opaqueNeedsFiner } });
}
