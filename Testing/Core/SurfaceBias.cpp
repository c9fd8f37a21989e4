#include "SurfaceBias.h"

#include "Parallel.h"
#include "shadowless/ReferenceRenderer.h"

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using namespace shadowless;

namespace shadowless_test
{
namespace
{
// The core's reference gather (docs/reference.md) at every point: the mean over
// `directions` Fibonacci directions of the exact transmittance from the point to the cell
// box, shadow step half the smallest spacing, cut off at T = 1e-6.
std::vector<double> referenceAt(const VolumeView& volume, const TransferTable& table,
  const std::vector<glm::dvec3>& points, int directions, int threads)
{
  ReferenceParams params;
  params.directions = directions;
  params.shadowCutoff = 1e-6;
  const ReferenceAmbient reference(volume, table, params);
  std::vector<double> truth(points.size());
  detail::parallelFor(detail::resolveThreads(threads), points.size(), 4,
    [&](std::size_t b, std::size_t e)
    {
      for (std::size_t i = b; i < e; ++i)
      {
        truth[i] = reference.meanTransmittance(points[i]);
      }
    });
  return truth;
}

double minSpacing(const VolumeView& v)
{
  return std::min({ v.spacing.x, v.spacing.y, v.spacing.z });
}

double relativeL2Of(const std::vector<double>& a, const std::vector<double>& b)
{
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    num += (a[i] - b[i]) * (a[i] - b[i]);
    den += b[i] * b[i];
  }
  return den > 0.0 ? std::sqrt(num / den) : 0.0;
}

BiasFigure figure(const std::vector<double>& field, const std::vector<double>& truth)
{
  BiasFigure f;
  f.relativeL2 = relativeL2Of(field, truth);
  double sf = 0.0, st = 0.0;
  for (std::size_t i = 0; i < field.size(); ++i)
  {
    sf += field[i];
    st += truth[i];
  }
  f.ratio = st > 0.0 ? sf / st : 0.0;
  f.count = static_cast<int>(field.size());
  return f;
}
} // namespace

std::vector<WeightedSample> visibleSamples(const VolumeView& volume, const TransferTable& table,
  const Camera& camera, int pixels, double sampleDistance, double minWeight, int row)
{
  RenderParams rp;
  rp.width = rp.height = pixels;
  const Box box = volume.pointBox();
  const glm::dmat4 ndcToData = ndcToDataMatrix(box, camera, rp);
  auto unproject = [&](double x, double y, double z)
  {
    const glm::dvec4 q = ndcToData * glm::dvec4(x, y, z, 1.0);
    return glm::dvec3(q) / q.w;
  };
  std::vector<WeightedSample> out;
  for (int y = row >= 0 ? row : 0; y < (row >= 0 ? row + 1 : pixels); ++y)
    for (int x = 0; x < pixels; ++x)
    {
      const double nx = (x + 0.5) * 2.0 / pixels - 1.0, ny = (y + 0.5) * 2.0 / pixels - 1.0;
      const glm::dvec3 a = unproject(nx, ny, -1.0), b = unproject(nx, ny, 1.0);
      const glm::dvec3 d = glm::normalize(b - a);
      double t0, t1;
      if (!clipRayToBox(box, a, d, t0, t1) || t1 <= 0.0)
      {
        continue;
      }
      t0 = std::max(t0, 0.0);
      std::vector<WeightedSample> ray;
      double A = 0.0;
      for (long k = 1; t0 + k * sampleDistance <= t1 && A < 1.0 - 1.0 / 255.0; ++k)
      {
        const glm::dvec3 p = a + (t0 + k * sampleDistance) * d;
        const double alpha = table.stepOpacity(sampleScalar(volume, p), sampleDistance);
        if (alpha <= 0.0)
        {
          continue;
        }
        const double w = (1.0 - A) * alpha;
        A += w;
        if (w >= minWeight)
        {
          ray.push_back({ p, w, y * pixels + x });
        }
      }
      if (A >= 0.5)
      {
        out.insert(out.end(), ray.begin(), ray.end());
      }
    }
  return out;
}

BiasProbe makeBiasProbe(const VolumeView& volume, const TransferTable& table, const std::vector<Camera>& cameras,
  int pixelsPerSide, int interiorPoints, int directions, int threads)
{
  BiasProbe probe;
  const double dr = resolveSampleDistance(volume, 0.0);
  for (std::size_t c = 0; c < cameras.size(); ++c)
  {
    std::vector<WeightedSample> s = visibleSamples(volume, table, cameras[c], pixelsPerSide, dr);
    for (WeightedSample& w : s)
    {
      w.pixel += static_cast<int>(c) * pixelsPerSide * pixelsPerSide;
    }
    probe.samples.insert(probe.samples.end(), s.begin(), s.end());
  }
  probe.pixels = static_cast<int>(cameras.size()) * pixelsPerSide * pixelsPerSide;
  std::mt19937_64 rng(12345);
  const Box box = volume.pointBox();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (long tries = 0; static_cast<int>(probe.interiorPoints.size()) < interiorPoints && tries < 1000L * interiorPoints;
       ++tries)
  {
    const glm::dvec3 p = box.min + glm::dvec3(u(rng), u(rng), u(rng)) * (box.max - box.min);
    if (table.opacity(sampleScalar(volume, p)) > 0.0f)
    {
      probe.interiorPoints.push_back(p);
    }
  }
  probe.interiorTruth = referenceAt(volume, table, probe.interiorPoints, directions, threads);
  probe.sampleTruth = groundTruthAt(volume, table, probe.samples, directions, threads);
  return probe;
}

std::vector<double> groundTruthAt(const VolumeView& volume, const TransferTable& table,
  const std::vector<WeightedSample>& samples, int directions, int threads)
{
  std::vector<glm::dvec3> points(samples.size());
  std::transform(samples.begin(), samples.end(), points.begin(), [](const WeightedSample& s) { return s.p; });
  return referenceAt(volume, table, points, directions, threads);
}

void visibleAmbient(const std::vector<WeightedSample>& samples, const std::vector<double>& truth,
  const AmbientField& field, AmbientInterpolation interpolation, int pixels, std::vector<double>& fieldOut,
  std::vector<double>& truthOut)
{
  std::vector<double> wsum(pixels, 0.0);
  fieldOut.assign(pixels, 0.0);
  truthOut.assign(pixels, 0.0);
  for (std::size_t i = 0; i < samples.size(); ++i)
  {
    const WeightedSample& s = samples[i];
    fieldOut[s.pixel] += s.weight * interpolateField(field, s.p, interpolation);
    truthOut[s.pixel] += s.weight * truth[i];
    wsum[s.pixel] += s.weight;
  }
  for (int px = 0; px < pixels; ++px)
  {
    fieldOut[px] = wsum[px] > 0.0 ? fieldOut[px] / wsum[px] : -1.0;
    truthOut[px] = wsum[px] > 0.0 ? truthOut[px] / wsum[px] : -1.0;
  }
}

// Pixels darker than this in the truth (an ambient term of 0.04 once normalised) are left
// out of the ripple: a ratio to a near-zero truth measures noise, not contours.
constexpr double RippleTruthFloor = 0.02;

double contourRipple(const std::vector<double>& field, const std::vector<double>& truth, int window)
{
  const int half = window / 2, n = static_cast<int>(field.size());
  double sum = 0.0;
  int count = 0;
  for (int i = half; i + half < n; ++i)
  {
    double mean = 0.0;
    bool whole = true;
    for (int k = -half; k <= half && whole; ++k)
    {
      whole = truth[i + k] > RippleTruthFloor;
      mean += whole ? field[i + k] / truth[i + k] : 0.0;
    }
    if (whole)
    {
      const double d = field[i] / truth[i] - mean / (2 * half + 1);
      sum += d * d;
      ++count;
    }
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

SurfaceBias measureSurfaceBias(const BiasProbe& probe, const AmbientField& field, AmbientInterpolation interpolation)
{
  SurfaceBias out;
  std::vector<double> interior(probe.interiorPoints.size());
  for (std::size_t i = 0; i < interior.size(); ++i)
  {
    interior[i] = interpolateField(field, probe.interiorPoints[i], interpolation);
  }
  out.interior = figure(interior, probe.interiorTruth);
  // Per pixel: the compositing-weighted mean of the field and of the truth.
  std::vector<double> fp, tp, fv, tv;
  visibleAmbient(probe.samples, probe.sampleTruth, field, interpolation, probe.pixels, fp, tp);
  for (int px = 0; px < probe.pixels; ++px)
  {
    if (tp[px] >= 0.0)
    {
      fv.push_back(fp[px]);
      tv.push_back(tp[px]);
    }
  }
  out.visible = figure(fv, tv);
  return out;
}
} // namespace shadowless_test
