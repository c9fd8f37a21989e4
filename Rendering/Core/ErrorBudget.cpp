// The error budget: the fitted field-error model and the choice of the cheapest setting
// predicted to meet a requested error (ErrorBudget.h, docs/tradeoff.md "The error model").

#include "shadowless/ErrorBudget.h"
#include "shadowless/Limits.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace shadowless
{
namespace
{
constexpr std::size_t MaxPoints = std::size_t(1) << 21;
constexpr double OpacityCap = 1.0 - 1e-6;
constexpr double AccurateTolerance = 1.01;

std::size_t fieldBytes(const FieldGrid& grid, FieldPrecision precision)
{
  return grid.cellCount() * (precision == FieldPrecision::Float16 ? 2 : 4);
}
} // namespace

double opticalDepthPerCell(const VolumeView& volume, const TransferTable& table, double cellSize)
{
  volume.validate();
  if (!(cellSize > 0.0 && std::isfinite(cellSize)))
  {
    throw std::invalid_argument("opticalDepthPerCell: cell size is " + std::to_string(cellSize) + "; it must be > 0");
  }
  const std::size_t n = volume.pointCount();
  const std::size_t stride = std::max<std::size_t>(1, n / MaxPoints);
  return dispatchScalars(volume,
    [&](const auto* p)
    {
      double weighted = 0.0, weights = 0.0;
      for (std::size_t i = 0; i < n; i += stride)
      {
        const double v = static_cast<double>(p[i]);
        if (!std::isfinite(v))
        {
          continue;
        }
        const double a = std::min<double>(table.stepOpacity(v, cellSize), OpacityCap);
        if (a > 0.0)
        {
          weighted += a * -std::log1p(-a);
          weights += a;
        }
      }
      return weights > 0.0 ? weighted / weights : 0.0;
    });
}

const FieldErrorModel& errorModel()
{
  // bench/error_model.py's conservative fit on docs/tradeoff.json (124 fields of the CT
  // with ct-bone and ct-skin, the MR and the phantom, against the reference renderer):
  // A_s and P fitted, A_s scaled by the 90% quantile of measured / predicted; B and Q
  // the opaque phantom's light-count convergence (algorithm.md 5.5); E16 float16's
  // rounding. docs/tradeoff.md, "The error model and the budget", has the fit and its
  // residuals, and the check of the budget against the measured error.
  static const FieldErrorModel model{ 0.7560, 0.2824, 0.3845, 1.207, 1.145, 4.883e-4 };
  return model;
}

double predictFieldError(const FieldSetting& setting, FieldSampling sampling, double opticalDepth)
{
  const FieldErrorModel& m = errorModel();
  const double a = sampling == FieldSampling::EntryExitMean ? m.entryExitMeanA : m.slabEntryA;
  const double surface = a * std::pow(std::max(opticalDepth, 0.0), m.p);
  const double lights = m.b * std::pow(static_cast<double>(std::max(setting.lights, 1)), -m.q);
  return std::sqrt(surface * surface + lights * lights) +
    (setting.precision == FieldPrecision::Float16 ? m.float16 : 0.0);
}

const std::vector<FieldSetting>& errorBudgetCandidates()
{
  static const std::vector<FieldSetting> all = []
  {
    std::vector<FieldSetting> c;
    for (int lights : { 6, 12, 24, 72, 162, 512 })
      for (int divisor : { 4, 2, 1 })
        for (FieldPrecision p : { FieldPrecision::Float16, FieldPrecision::Float32 })
          c.push_back(FieldSetting{ lights, divisor, p });
    return c;
  }();
  return all;
}

ErrorBudgetChoice chooseFieldSetting(
  double maxError, const VolumeView& volume, const TransferTable& table, FieldSampling sampling)
{
  if (!(maxError > 0.0 && maxError <= limits::MaxFieldErrorMax))
  {
    throw std::invalid_argument(rangeMessage("MaxFieldError", maxError, 0.0, limits::MaxFieldErrorMax) +
      " and above 0 (0 turns the budget off)");
  }
  const double ps = std::min(volume.spacing.x, volume.spacing.y);
  double tau[limits::FieldResolutionDivisorMax + 1] = {};
  for (int d = limits::FieldResolutionDivisorMin; d <= limits::FieldResolutionDivisorMax; d *= 2)
  {
    tau[d] = opticalDepthPerCell(volume, table, ps * d);
  }
  std::vector<ErrorBudgetChoice> all;
  double lowest = std::numeric_limits<double>::infinity();
  for (const FieldSetting& s : errorBudgetCandidates())
  {
    const FieldGrid grid = FieldGrid::forVolume(volume, s.divisor);
    all.push_back(ErrorBudgetChoice{ s, predictFieldError(s, sampling, tau[s.divisor]), tau[s.divisor],
      static_cast<double>(s.lights) * static_cast<double>(grid.cellCount()), fieldBytes(grid, s.precision), true });
    lowest = std::min(lowest, all.back().predictedError);
  }
  // Met: the cheapest candidate under the budget. Not met: the cheapest candidate within
  // AccurateTolerance of the lowest prediction (the most accurate, without paying for
  // lights whose gain the model puts below 1% of the error).
  const bool met = lowest <= maxError;
  const double bound = met ? maxError : lowest * AccurateTolerance;
  const ErrorBudgetChoice* best = nullptr;
  for (const ErrorBudgetChoice& c : all)
  {
    if (c.predictedError <= bound &&
      (!best || c.cost < best->cost || (c.cost == best->cost && c.bytes < best->bytes)))
    {
      best = &c;
    }
  }
  ErrorBudgetChoice out = *best;
  out.met = met;
  return out;
}
} // namespace shadowless
