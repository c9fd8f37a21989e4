// Shadowless: the error budget (issue 12): a model of the field's error fitted on the
// trade study's measurements against the reference renderer (bench/bench_tradeoff.py,
// bench/error_model.py, docs/tradeoff.md "The error model"), and the choice of the
// cheapest field setting predicted to meet a requested error.
//
// The error is the field's relative error at the points the viewer sees: mean |V - V_ref|
// / mean V_ref over the points where camera rays reach an accumulated opacity of 0.5,
// V_ref the reference renderer's exact gather. The model:
//
//   e = sqrt( (A_s tau^P)^2 + (B N^-Q)^2 ) + E16 [float16],
//
// tau the TF's optical depth per field cell (opticalDepthPerCell, at the setting's cell
// size), N the light count, A_s per field sampling rule. The cost model is the sweep's
// work: N x field cells (the study's precompute time is proportional to it).
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"

#include <cstddef>
#include <vector>

namespace shadowless
{
/**
 * The TF's optical depth per field cell as the volume sees it: over the volume's points
 * (a regular subsample of at most 2^21), the mean of tau(v) = -ln(1 - a_c(v)) weighted by
 * a_c(v), a_c the opacity of one step of length cellSize from the step-corrected table
 * (TransferTable::stepOpacity), so the tissue that absorbs counts and air does not.
 * a_c is capped at 1 - 1e-6 (tau at most 13.8). 0 for a transparent volume. Throws
 * std::invalid_argument for cellSize <= 0 or a bad volume.
 */
double opticalDepthPerCell(const VolumeView& volume, const TransferTable& table, double cellSize);

/// The knobs the budget chooses.
struct FieldSetting
{
  int lights = 0;
  int divisor = 1; ///< field resolution divisor (1, 2, 4: scale 1, 1/2, 1/4)
  FieldPrecision precision = FieldPrecision::Float32;
};

/// The fitted coefficients (errorModel()); bench/error_model.py prints the fit.
struct FieldErrorModel
{
  double slabEntryA;     ///< A_s for FieldSampling::SlabEntry (and the unmeasured rules)
  double entryExitMeanA; ///< A_s for FieldSampling::EntryExitMean
  double p;              ///< P
  double b;              ///< B
  double q;              ///< Q
  double float16;        ///< E16
};
const FieldErrorModel& errorModel();

/// e for a setting, a sampling rule and the optical depth per cell at that setting's
/// cell size.
double predictFieldError(const FieldSetting& setting, FieldSampling sampling, double opticalDepth);

/// The budget's candidates: lights {6, 12, 24, 72, 162, 512} x divisors {4, 2, 1} x
/// precision {float16, float32}, the study's measured range.
const std::vector<FieldSetting>& errorBudgetCandidates();

struct ErrorBudgetChoice
{
  FieldSetting setting;
  double predictedError = 0.0;
  double opticalDepth = 0.0; ///< tau at the chosen setting's cell size
  double cost = 0.0;         ///< lights x field cells
  std::size_t bytes = 0;     ///< the field's storage
  bool met = false;          ///< false: no candidate meets it; setting is the most accurate
};

/**
 * The cheapest candidate (by lights x field cells, then storage) predicted to meet
 * maxError (a fraction: 0.01 = 1%). A tighter budget never picks a cheaper setting.
 * When none meets it, met = false (the caller warns) and the cheapest candidate predicted
 * within 1% of the lowest prediction: the most accurate setting, without lights whose
 * predicted gain is below 1% of the error.
 * Throws std::invalid_argument for maxError outside (0, MaxFieldErrorMax].
 */
ErrorBudgetChoice chooseFieldSetting(
  double maxError, const VolumeView& volume, const TransferTable& table, FieldSampling sampling);
} // namespace shadowless
