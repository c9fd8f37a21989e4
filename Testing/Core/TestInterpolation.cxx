// Eq 13 and its alternatives (algorithm.md section 5, check 11), and the dilated render
// copy of 2.2.4.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/FusionRayCaster.h"
#include "shadowless/Interpolation.h"

#include <algorithm>
#include <random>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
CornerValues corners(std::initializer_list<float> v, glm::dvec3 f)
{
  CornerValues c;
  int i = 0;
  for (float x : v)
  {
    c.L[i++] = x;
  }
  c.f = f;
  c.h = glm::dvec3(1.0);
  return c;
}

void exactNodes()
{
  bool ok = true;
  for (int q = 0; q < 8; ++q)
  {
    const glm::dvec3 f((q & 1) ? 1.0 : 0.0, (q & 2) ? 1.0 : 0.0, (q & 4) ? 1.0 : 0.0);
    const CornerValues c = corners({ 0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f }, f);
    ok = ok && interpolateInverseDistance(c, DefaultZeroThreshold) == c.L[q] &&
      std::abs(interpolateMaskedTrilinear(c, DefaultZeroThreshold) - c.L[q]) < 1e-7f;
  }
  check(ok, "at a node both Eq 13 and masked trilinear return the node's value exactly");
}

void boundsAndConstants()
{
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  bool within = true, constant = true;
  for (int trial = 0; trial < 20000; ++trial)
  {
    CornerValues c;
    c.h = glm::dvec3(1.0, 1.3, 0.7);
    c.f = glm::dvec3(u(rng), u(rng), u(rng));
    float lo = 1e30f, hi = -1e30f;
    for (float& L : c.L)
    {
      L = u(rng) < 0.3 ? 0.0f : static_cast<float>(u(rng));
      if (L > DefaultZeroThreshold)
      {
        lo = std::min(lo, L);
        hi = std::max(hi, L);
      }
    }
    const float a = interpolateInverseDistance(c, DefaultZeroThreshold);
    const float b = interpolateMaskedTrilinear(c, DefaultZeroThreshold);
    if (hi >= lo)
    {
      within = within && a >= lo - 1e-6f && a <= hi + 1e-6f && b >= lo - 1e-6f && b <= hi + 1e-6f;
    }
    else
    {
      within = within && a == 0.0f && b == 0.0f;
    }
    for (float& L : c.L)
    {
      L = 0.37f;
    }
    constant = constant && std::abs(interpolateInverseDistance(c, DefaultZeroThreshold) - 0.37f) < 1e-6f &&
      std::abs(interpolateMaskedTrilinear(c, DefaultZeroThreshold) - 0.37f) < 1e-6f;
  }
  check(within, "output stays within [min_S L, max_S L] (0 when every corner is zero), 20000 random cells");
  check(constant, "a constant field interpolates to the constant");
}

void zerosIgnored()
{
  const glm::dvec3 f(0.3, 0.6, 0.2);
  const CornerValues withZeros = corners({ 0.5f, 0.0f, 0.0f, 0.5f, 0.0f, 0.5f, 0.0f, 0.5f }, f);
  check(std::abs(interpolateInverseDistance(withZeros, DefaultZeroThreshold) - 0.5f) < 1e-6f &&
      std::abs(interpolateMaskedTrilinear(withZeros, DefaultZeroThreshold) - 0.5f) < 1e-6f,
    "zero corners are excluded from both sums: four corners of 0.5 and four zeros give 0.5");
  check(interpolateTrilinear(withZeros) < 0.45f,
    fmt("plain trilinear is dragged towards 0 (%.3f)", interpolateTrilinear(withZeros)));
  // Eq 13 by hand for two non-zero corners.
  const CornerValues two = corners({ 0.2f, 0.6f, 0, 0, 0, 0, 0, 0 }, glm::dvec3(0.25, 0.0, 0.0));
  const double expect = (0.2 / 0.25 + 0.6 / 0.75) / (1 / 0.25 + 1 / 0.75);
  check(std::abs(interpolateInverseDistance(two, DefaultZeroThreshold) - expect) < 1e-6,
    fmt("Eq 13 with p = 1 matches the hand value %.4f", expect));
}

void surfaceBrightness()
{
  // Ambient-only first hits on an opaque ball: Eq 13 avoids the dark halo that plain
  // trilinear interpolation of the masked field gives (the paper's Fig 8).
  Phantom ball = ballPhantom(32, 10.0, 0.8);
  const TransferTable t = stepTable(0.5, 1.0);
  const AmbientField field = computeAmbientField(ball.view, t, fieldParams(72));
  double mean[3] = { 0, 0, 0 };
  const AmbientInterpolation modes[3] = { AmbientInterpolation::Trilinear, AmbientInterpolation::InverseDistance,
    AmbientInterpolation::MaskedTrilinear };
  for (int m = 0; m < 3; ++m)
  {
    RenderParams rp;
    rp.width = rp.height = 64;
    rp.mode = ShadingMode::AmbientOnly;
    rp.dim1 = 1.0;
    rp.exposure = 1.0; // pixels read back in field units
    rp.interpolation = modes[m];
    const Image img = renderFusion(ball.view, t, &field, Camera::framing(ball.view.pointBox(), 20, 10), rp);
    double s = 0.0;
    int n = 0;
    for (int i = 0; i < img.width * img.height; ++i)
    {
      if (img.rgba[4 * i + 3] > 0.99f)
      {
        s += img.rgba[4 * i] * limits::AmbientNormalisation; // back to field units
        ++n;
      }
    }
    mean[m] = s / n;
  }
  std::printf("        mean ambient at first hits: trilinear %.3f, Eq 13 %.3f, masked trilinear %.3f\n", mean[0], mean[1], mean[2]);
  check(mean[1] > 1.3 * mean[0], fmt("Eq 13 surfaces are brighter than trilinear by %.2fx (algorithm.md: ~1.5x)", mean[1] / mean[0]));
  check(mean[2] > 1.3 * mean[0], fmt("masked trilinear too (%.2fx)", mean[2] / mean[0]));
}

void dilation()
{
  Phantom ball = ballPhantom(24, 7.0, 0.8);
  const TransferTable t = stepTable(0.5, 1.0);
  const AmbientField field = computeAmbientField(ball.view, t, fieldParams(72));
  const AmbientField d = dilateField(field);
  bool keeps = true, fills = true;
  int filled = 0;
  const auto& g = field.grid();
  for (int k = 1; k < g.dims[2] - 1; ++k)
    for (int j = 1; j < g.dims[1] - 1; ++j)
      for (int i = 1; i < g.dims[0] - 1; ++i)
      {
        const float v = field.at(i, j, k);
        if (v > DefaultZeroThreshold)
        {
          keeps = keeps && d.at(i, j, k) == v;
          continue;
        }
        bool nearSurface = false;
        for (int q = 0; q < 27; ++q)
        {
          nearSurface = nearSurface || field.at(i + q % 3 - 1, j + (q / 3) % 3 - 1, k + q / 9 - 1) > DefaultZeroThreshold;
        }
        if (nearSurface)
        {
          fills = fills && d.at(i, j, k) > DefaultZeroThreshold;
          ++filled;
        }
      }
  check(keeps, "dilation keeps every non-zero cell");
  check(fills && filled > 0, fmt("dilation fills all %d zero cells that touch the field", filled));
}
} // namespace

int main()
{
  return runTests("TestInterpolation",
    { { "exact nodes", exactNodes }, { "bounds and constants", boundsAndConstants }, { "zeros ignored", zerosIgnored },
      { "surface brightness at first hits", surfaceBrightness }, { "dilated render copy", dilation } });
}
