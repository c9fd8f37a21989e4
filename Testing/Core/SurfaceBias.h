// The field's error where the viewer reads it, against a field-free ground truth
// (docs/core.md, "The surface bias"): used by TestSurfaceBias and by
// bench/bench_surface_bias.py (through the shadowless-surface-bias program).
//
// The ground truth at a point p is what the field approximates with full disc coverage
// and F0 = 0: the mean over M near-uniform directions (a Fibonacci sphere, independent
// of the light rig) of the exact transmittance of the continuous, post-classified
// medium from p to the volume's cell box, marched at half the smallest data
// spacing (midpoint rule), shadow rays stopped below 1e-6.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/Interpolation.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <vector>

namespace shadowless_test
{
/// A point the viewer reads and its weight in the pixel's colour.
struct WeightedSample
{
  glm::dvec3 p;
  double weight; ///< compositing weight (1 - A) alpha of the sample
  int pixel;     ///< which pixel (index into the rays cast)
};

/**
 * The samples of a plain emission-absorption render (the fusion caster's sampling: one
 * step inside, step corrected opacity, early termination) of `pixels` x `pixels` rays
 * through the camera, with their compositing weights; samples with a weight below
 * minWeight are dropped. Pixels whose rays accumulate less than 0.5 opacity are dropped.
 * row >= 0 keeps that row of pixels only.
 */
std::vector<WeightedSample> visibleSamples(const shadowless::VolumeView& volume,
  const shadowless::TransferTable& table, const shadowless::Camera& camera, int pixels, double sampleDistance,
  double minWeight = 1e-3, int row = -1);

/// Ground truth at every sample: the core reference gather (ReferenceAmbient) over
/// `directions` directions (threads: 0 for all).
std::vector<double> groundTruthAt(const shadowless::VolumeView& volume, const shadowless::TransferTable& table,
  const std::vector<WeightedSample>& samples, int directions, int threads = 0);

/// Per pixel (index = WeightedSample::pixel, `pixels` of them): the compositing-weighted
/// mean of the field as the renderer reads it and of `truth`; -1 for pixels without
/// samples.
void visibleAmbient(const std::vector<WeightedSample>& samples, const std::vector<double>& truth,
  const shadowless::AmbientField& field, shadowless::AmbientInterpolation interpolation, int pixels,
  std::vector<double>& fieldOut, std::vector<double>& truthOut);

/// Relative L2 error and brightness ratio of a field value against the ground truth.
/**
 * Contours the truth does not have, along a line of pixels: the RMS of field / truth
 * minus its moving average over `window` pixels, over the pixels whose whole window
 * sees the object lit (truth above 0.02, an ambient term of 0.04).
 */
double contourRipple(const std::vector<double>& field, const std::vector<double>& truth, int window);

struct BiasFigure
{
  double relativeL2 = 0.0; ///< ||field - truth|| / ||truth||
  double ratio = 0.0;      ///< sum field / sum truth
  int count = 0;
};

struct SurfaceBias
{
  BiasFigure interior; ///< at random points where the TF's opacity is > 0
  BiasFigure visible;  ///< per pixel, the compositing-weighted mean over its samples
};

/// The points the comparison reads, fixed once per volume and TF, so that each field
/// candidate is measured at the same points against the same truth.
struct BiasProbe
{
  std::vector<glm::dvec3> interiorPoints;
  std::vector<double> interiorTruth;
  std::vector<WeightedSample> samples;
  std::vector<double> sampleTruth;
  int pixels = 0; ///< number of pixels the samples belong to
};

/**
 * Draws `interiorPoints` random points with opacity > 0 (fixed seed) and the visible
 * samples of `cameras` (pixelsPerSide^2 rays each), and computes the ground truth at
 * every one of them with `directions` directions (threads: 0 for all).
 */
BiasProbe makeBiasProbe(const shadowless::VolumeView& volume, const shadowless::TransferTable& table,
  const std::vector<shadowless::Camera>& cameras, int pixelsPerSide, int interiorPoints, int directions,
  int threads = 0);

/// The field, interpolated as the renderer reads it, against the probe's truth.
SurfaceBias measureSurfaceBias(const BiasProbe& probe, const shadowless::AmbientField& field,
  shadowless::AmbientInterpolation interpolation = shadowless::AmbientInterpolation::MaskedTrilinear);
} // namespace shadowless_test
