// The reference renderer (ReferenceRenderer.h, docs/reference.md): its ambient term
// against closed forms (a homogeneous medium filling the box, a homogeneous ball, a cone
// profile ball, one opaque ball), its exact empty-space skipping and bounded early
// termination, convergence of the image as the directions grow, the fusion around it
// (modes without an ambient term are renderFusion's images bit for bit), progress,
// cancellation and bad input; and the converged field (2048 lights, field scale 1)
// rendered by renderFusion against it.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/FusionRayCaster.h"
#include "shadowless/ReferenceRenderer.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
/// A distance field: n^3 points of spacing h, the value at every point its distance
/// from the volume's centre. Trilinear interpolation overestimates the distance r by up
/// to about h^2 / (4 r) (|x| is convex, its Hessian's trace 2 / r), more in the centre
/// cell: the phantom's own error, second order in h.
Phantom distancePhantom(int n, double h = 1.0)
{
  Phantom p(n, n, n, glm::dvec3(h));
  const glm::dvec3 c(0.5 * (n - 1) * h);
  p.fill([&](const glm::dvec3& x) { return glm::length(x - c); });
  return p;
}

glm::dvec3 centreOf(const Phantom& p)
{
  return p.view.pointBox().center();
}

/// A soft ball's TF: transparent below 0.1 (the ball's far tails, so that empty space is
/// empty), then opacity per unit distance rising to maxAlpha at 1; white.
TransferTable softTable(double maxAlpha)
{
  TransferFunction tf;
  tf.opacity = { { 0.0, 0.0 }, { 0.1, 0.0 }, { 1.0, maxAlpha } };
  tf.color = { { 0.0, 1.0, 1.0, 1.0 } };
  return TransferTable(tf, 0.0, 1.0);
}

/// A table over [0, r1] whose log transmittance per unit distance is -sigma(s) at every
/// entry (unit distance 1): l is then sigma interpolated linearly between entries.
TransferTable radialTable(const std::function<double(double)>& sigma, double r1, int width = 4096)
{
  std::vector<float> a(width), rgb(3 * static_cast<std::size_t>(width), 1.0f);
  for (int i = 0; i < width; ++i)
  {
    const double sg = sigma(r1 * i / (width - 1));
    a[i] = std::isinf(sg) ? 1.0f : static_cast<float>(-std::expm1(-sg));
  }
  return TransferTable::fromTables(a, rgb, 0.0, r1, 1.0);
}

/// Length of the part of the ray p + t w (t > 0) inside the ball (centre c, radius R).
double chordInBall(const glm::dvec3& p, const glm::dvec3& w, const glm::dvec3& c, double R)
{
  const glm::dvec3 q = p - c;
  const double b = glm::dot(q, w), cc = glm::dot(q, q) - R * R;
  const double disc = b * b - cc;
  if (disc <= 0.0)
  {
    return 0.0;
  }
  const double t0 = std::max(0.0, -b - std::sqrt(disc)), t1 = -b + std::sqrt(disc);
  return std::max(0.0, t1 - t0);
}

/// Distance from p (inside) to the exit of box b along w.
double exitDistance(const Box& b, const glm::dvec3& p, const glm::dvec3& w)
{
  double t = 1e300;
  for (int a = 0; a < 3; ++a)
  {
    if (w[a] > 0.0)
      t = std::min(t, (b.max[a] - p[a]) / w[a]);
    else if (w[a] < 0.0)
      t = std::min(t, (b.min[a] - p[a]) / w[a]);
  }
  return t;
}

ReferenceParams params(int directions, double step = 0.0)
{
  ReferenceParams p;
  p.directions = directions;
  p.shadowStep = step;
  return p;
}

void homogeneousBox()
{
  // A medium of constant opacity fills the box; anisotropic spacing. T = (1 - a)^L with
  // L the distance to the cell box's face: the midpoint rule is exact for a constant, so
  // only the float table (l in float, relative 6e-8) separates the two.
  Phantom box(12, 9, 7, glm::dvec3(1.0, 1.5, 0.8), glm::dvec3(-3.0, 2.0, 1.0));
  const TransferTable t = constantTable(0.05);
  const ReferenceAmbient gather(box.view, t, params(64));
  const double l = std::log1p(-static_cast<double>(t.opacityTable()[0]));
  double worst = 0.0, mean = 0.0, expectedMean = 0.0;
  for (const glm::dvec3& p : { box.view.pointBox().center(), box.point(1, 7, 2) })
  {
    for (const glm::dvec3& w : referenceDirections(64))
    {
      const double expected = std::exp(l * exitDistance(box.view.cellBox(), p, w));
      worst = std::max(worst, std::abs(gather.transmittance(p, w) / expected - 1.0));
    }
    mean = gather.meanTransmittance(p);
  }
  for (const glm::dvec3& w : referenceDirections(64))
  {
    expectedMean += std::exp(l * exitDistance(box.view.cellBox(), box.point(1, 7, 2), w)) / 64.0;
  }
  check(worst < 1e-6, fmt("homogeneous box: T = (1 - a)^L to the cell box's faces, every direction (worst relative %.2e < 1e-6)", worst));
  check(std::abs(mean / expectedMean - 1.0) < 1e-6,
    fmt("homogeneous box: the mean over the directions (%.8f vs %.8f)", mean, expectedMean));
}

void coneBall()
{
  // sigma(r) = sigma0 (1 - r / R) inside R, 0 outside: from the centre every direction
  // has tau = sigma0 R / 2, T = e^(-tau) exactly. The profile is continuous, so the
  // midpoint rule adds O(dt^2); what remains is the phantom's (distancePhantom), which
  // lowers tau by about (sigma0 / R) (h^2 / 2) ln(R / h): 0.5 %% of T at h = 0.25. So: within
  // 0.5 %% at h = 0.25, and the error falls about 4x (second order) from h = 0.5.
  const double R = 6.0, sigma0 = 0.6;
  const double expected = std::exp(-0.5 * sigma0 * R);
  const TransferTable t = radialTable([&](double r) { return r < R ? sigma0 * (1.0 - r / R) : 0.0; }, 12.0);
  double error[2], worst = 0.0, mean = 0.0;
  for (int k = 0; k < 2; ++k)
  {
    const double h = k == 0 ? 0.5 : 0.25;
    const Phantom ball = distancePhantom(static_cast<int>(std::lround(14.0 / h)) + 1, h);
    const ReferenceAmbient gather(ball.view, t, params(128));
    worst = 0.0;
    for (const glm::dvec3& w : referenceDirections(128))
    {
      worst = std::max(worst, std::abs(gather.transmittance(centreOf(ball), w) / expected - 1.0));
    }
    mean = gather.meanTransmittance(centreOf(ball));
    error[k] = std::abs(mean / expected - 1.0);
  }
  check(worst < 5e-3, fmt("cone-profile ball, from the centre: T = e^(-sigma0 R / 2) = %.5f in every direction (worst relative %.2e < 5e-3)",
    expected, worst));
  check(error[1] < 5e-3 && error[0] > 2.5 * error[1],
    fmt("cone-profile ball: V_ref = %.5f vs %.5f; error %.2e at h = 0.5, %.2e at h = 0.25 (second order: the phantom's)",
      mean, expected, error[0], error[1]));
}

void homogeneousBall()
{
  // A ball of constant extinction sigma, radius R, in empty space; from an off-centre
  // point, T = e^(-sigma chord) per direction. A sharp edge costs the midpoint rule up to
  // sigma dt / 2 of tau per ray (dt <= 0.02 here), the phantom (h = 0.25) moves the edge
  // in by about h^2 / (4 R) and the table's entries blur it by 0.003: tolerance
  // 1e-3 + 0.5 %% per direction, 0.1 %% on the mean.
  const double R = 6.0, sigma = 0.25, h = 0.25;
  const Phantom ball = distancePhantom(57, h);
  const TransferTable t = radialTable([&](double r) { return r < R ? sigma : 0.0; }, 12.0);
  const ReferenceAmbient gather(ball.view, t, params(128, 0.02));
  const glm::dvec3 c = centreOf(ball);
  const glm::dvec3 p = c + glm::dvec3(2.5, -2.0, 1.5);
  double worst = 0.0, expectedMean = 0.0;
  for (const glm::dvec3& w : referenceDirections(128))
  {
    const double expected = std::exp(-sigma * chordInBall(p, w, c, R));
    expectedMean += expected / 128.0;
    worst = std::max(worst, std::abs(gather.transmittance(p, w) - expected) / (1e-3 + 5e-3 * expected) );
  }
  const double mean = gather.meanTransmittance(p);
  check(worst < 1.0, fmt("homogeneous ball, off centre: T = e^(-sigma chord) per direction (worst %.2f of the tolerance)", worst));
  check(std::abs(mean / expectedMean - 1.0) < 1e-3, fmt("homogeneous ball: V_ref = %.5f vs %.5f", mean, expectedMean));
}

void opaqueBall()
{
  // One fully opaque ball: from a point outside it, T is 0 along the directions that hit
  // it and 1 along the others, so V_ref is the fraction of the sky it leaves open; over
  // a uniform set that tends to the cap (1 + cos theta) / 2, sin theta = R / d. On the
  // surface, half the sky: Ahat = 1 (V_norm's design).
  const double R = 5.0;
  const Phantom ball = distancePhantom(57, 0.25);
  const TransferTable t = radialTable([&](double r) { return r < R ? INFINITY : 0.0; }, 12.0);
  const glm::dvec3 c = centreOf(ball);
  const glm::dvec3 u = glm::normalize(glm::dvec3(1.0, 0.7, -0.4));
  const ReferenceAmbient gather(ball.view, t, params(4096, 0.05));
  const ReferenceAmbient coarse(ball.view, t, params(256));
  ReferenceParams noSkip = params(256);
  noSkip.emptySpaceSkipping = false;
  const ReferenceAmbient full(ball.view, t, noSkip);
  int mismatches = 0, directions = 0;
  double worstCap = 0.0;
  bool sameAsFull = true;
  for (double d : { R + 0.05, R + 0.3, R + 1.0, R + 2.0 })
  {
    const glm::dvec3 p = c + d * u;
    for (const glm::dvec3& w : referenceDirections(256))
    {
      const bool hits = chordInBall(p, w, c, R) > 0.0;
      mismatches += (coarse.transmittance(p, w) > 0.5) == hits ? 1 : 0;
      ++directions;
    }
    const double cap = 0.5 * (1.0 + std::sqrt(1.0 - (R / d) * (R / d)));
    worstCap = std::max(worstCap, std::abs(gather.meanTransmittance(p) - cap));
    sameAsFull = sameAsFull && coarse.meanTransmittance(p) == full.meanTransmittance(p);
  }
  // Misses: directions grazing the ball within the edge's blur (table entry, interpolation).
  check(mismatches <= directions / 100, fmt("opaque ball: each direction shadowed exactly when it hits the ball (%d of %d grazing ones differ)", mismatches, directions));
  check(worstCap < 5e-3, fmt("opaque ball, 4096 directions: V_ref = the open sky (1 + cos theta) / 2 (worst %.2e < 5e-3)", worstCap));
  check(sameAsFull, "empty-space skipping is exact: the same V_ref bit for bit as the full march");
  // Near the surface the cap is steep (d cos / dd = 1 / sqrt(2 R delta)), so the edge's
  // blur (about 0.003) matters: tolerance 0.03.
  const double surface = gather.meanTransmittance(c + (R + 0.01) * u) / limits::AmbientNormalisation;
  const double cap = 1.0 + std::sqrt(1.0 - (R / (R + 0.01)) * (R / (R + 0.01)));
  check(std::abs(surface - cap) < 0.03, fmt("opaque ball: Ahat 0.01 outside the surface = %.4f vs the cap's %.4f (1 on it)", surface, cap));
}

void cutoffBound()
{
  // Early termination: each direction's T is low by less than the cut-off, V_ref too.
  const Phantom ball = ballPhantom(24, 8.0);
  const TransferTable t = softTable(0.6);
  ReferenceParams exact = params(128), cut = params(128);
  exact.shadowCutoff = 0.0;
  cut.shadowCutoff = limits::ReferenceShadowCutoffMax;
  const ReferenceAmbient a(ball.view, t, exact), b(ball.view, t, cut);
  double worst = 0.0;
  std::uint64_t ga, ra, sa, gb, rb, sb;
  for (int k = 0; k < 8; ++k)
  {
    const glm::dvec3 p(11.5, 11.5 + 0.6 * k, 11.5 - 0.3 * k);
    const double d = a.meanTransmittance(p) - b.meanTransmittance(p);
    check(d >= 0.0, fmt("cut-off at (%.1f, %.1f, %.1f) lowers V_ref (by %.2e)", p.x, p.y, p.z, d));
    worst = std::max(worst, d);
  }
  a.counters(ga, ra, sa);
  b.counters(gb, rb, sb);
  check(worst <= limits::ReferenceShadowCutoffMax,
    fmt("cut-off %.0e: V_ref lower by at most the cut-off (%.2e); the rays take %.0f%% of the samples",
      limits::ReferenceShadowCutoffMax, worst, 100.0 * sb / sa));
}

RenderParams smallRender(int size, ShadingMode mode)
{
  RenderParams rp;
  rp.width = rp.height = size;
  rp.mode = mode;
  rp.threads = 2;
  rp.exposure = 1.0; // the images before any exposure (the closed forms are at exposure 1)
  return rp;
}

double rmse(const Image& a, const Image& b)
{
  double s = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); i += 4)
    for (int c = 0; c < 3; ++c)
    {
      const double d = static_cast<double>(a.rgba[i + c]) - b.rgba[i + c];
      s += d * d;
    }
  return std::sqrt(s / (3.0 * a.rgba.size() / 4));
}

void modesWithoutAmbient()
{
  const Phantom ball = ballPhantom(20, 6.0);
  const TransferTable t = softTable(0.4);
  const Camera cam = Camera::framing(ball.view.pointBox(), 30.0, 20.0);
  for (ShadingMode m : { ShadingMode::PlainDVR, ShadingMode::TransmittedOnly })
  {
    const RenderParams rp = smallRender(24, m);
    ReferenceStats st;
    const Image a = renderReference(ball.view, t, cam, rp, ReferenceParams{}, &st);
    const Image b = renderFusion(ball.view, t, nullptr, cam, rp);
    check(a.rgba == b.rgba && st.gathers == 0,
      std::string("mode '") + shadingModeName(m) + "': renderFusion's image bit for bit, no gather");
  }
  RenderParams rp = smallRender(24, ShadingMode::Fusion);
  rp.dim1 = 0.0;
  check(renderReference(ball.view, t, cam, rp, ReferenceParams{}).rgba == renderFusion(ball.view, t, nullptr, cam, rp).rgba,
    "fusion with dim1 = 0: renderFusion's image bit for bit");
}

void convergence()
{
  // Ambient-only images (the gather alone) against M = 1024: the error falls as M grows.
  const Phantom ball = ballPhantom(24, 7.0);
  const TransferTable t = softTable(0.3);
  const Camera cam = Camera::framing(ball.view.pointBox(), 20.0, 35.0);
  RenderParams rp = smallRender(16, ShadingMode::AmbientOnly);
  rp.sampleDistance = 1.0;
  const Image truth = renderReference(ball.view, t, cam, rp, params(1024));
  double previous = 1e300, first = 0.0, last = 0.0;
  bool monotone = true;
  for (int m : { 8, 32, 128, 512 })
  {
    const double e = rmse(renderReference(ball.view, t, cam, rp, params(m)), truth);
    std::printf("        M = %4d: RMSE %.2e against M = 1024\n", m, e);
    monotone = monotone && e <= 1.25 * previous;
    first = m == 8 ? e : first;
    last = e;
    previous = e;
  }
  check(monotone, "the image error falls as M grows (each step within 1.25x of the last)");
  check(last < first / 8.0, fmt("M = 512 is 8x closer than M = 8 (%.2e vs %.2e)", last, first));
}

/// A soft ball of radius R (edge about `edge` wide) in a cube of side `side`, sampled
/// with spacing h: the same object at every h.
Phantom softBall(double side, double h, double R, double edge)
{
  const int n = static_cast<int>(std::lround(side / h)) + 1;
  Phantom p(n, n, n, glm::dvec3(h));
  const glm::dvec3 c(0.5 * side);
  p.fill([&](const glm::dvec3& x) { return 0.5 * (1.0 - std::tanh((glm::length(x - c) - R) / edge)); });
  return p;
}

void fieldAgreement()
{
  // The converged field (2048 lights, field scale 1) through renderFusion against the
  // reference (M = 64: 1e-4 from converged, see convergence) on one soft ball sampled at
  // h = 1 and h = 0.5, with the same camera-ray and shadow-ray steps: the gap is the
  // field's discretisation (its cells store the light at their upstream face, half a
  // slab from the centre, e^(sigma h / 2) brighter, and are interpolated between
  // centres), first order in h. Measured: RMSE 3.0e-2 at h = 1, 1.5e-2 at h = 0.5.
  const TransferTable t = softTable(0.5);
  double err[2] = { 0.0, 0.0 };
  for (int k = 0; k < 2; ++k)
  {
    const double h = k == 0 ? 1.0 : 0.5;
    const Phantom ball = softBall(16.0, h, 5.0, 1.0);
    const Camera cam = Camera::framing(ball.view.pointBox(), 25.0, 30.0);
    RenderParams rp = smallRender(16, ShadingMode::Fusion);
    rp.sampleDistance = 0.25;
    const Image ref = renderReference(ball.view, t, cam, rp, params(64, 0.125));
    AmbientFieldParams fp = fieldParams(2048, 1);
    fp.threads = 2;
    const AmbientField field = computeAmbientField(ball.view, t, fp);
    err[k] = rmse(renderFusion(ball.view, t, &field, cam, rp), ref);
    std::printf("        h = %.1f: RMSE %.2e, PSNR %.1f dB against the reference\n", h, err[k], 20.0 * std::log10(1.0 / err[k]));
  }
  check(err[1] < 0.7 * err[0], fmt("the converged field's gap shrinks with the cell: %.2e at h = 1, %.2e at h = 0.5", err[0], err[1]));
  check(err[0] < 0.04, fmt("the converged field at h = 1 agrees with the reference: RMSE %.2e < 0.04 (PSNR > 28 dB)", err[0]));
}

void progressAndCancel()
{
  const Phantom ball = ballPhantom(16, 5.0);
  const TransferTable t = softTable(0.3);
  const Camera cam = Camera::framing(ball.view.pointBox(), 0.0, 0.0);
  const RenderParams rp = smallRender(16, ShadingMode::Fusion);
  ReferenceParams p = params(16);
  std::vector<double> seen;
  p.progress = [&](double f)
  {
    seen.push_back(f);
    return true;
  };
  ReferenceStats st;
  renderReference(ball.view, t, cam, rp, p, &st);
  check(!seen.empty() && seen.back() == 1.0 && std::is_sorted(seen.begin(), seen.end()),
    fmt("progress: %zu calls, non-decreasing, ending at 1", seen.size()));
  check(st.directions == 16 && st.shadowStep == 0.5 && st.shadowRays == 16 * st.gathers && st.gathers > 0 &&
      st.shadowSamples > 0 && st.render.seconds > 0.0,
    fmt("stats: M %d, shadow step %.2f (half the spacing), %llu gathers", st.directions, st.shadowStep,
      static_cast<unsigned long long>(st.gathers)));
  p.progress = [](double f) { return f < 0.25; };
  bool cancelled = false;
  try
  {
    renderReference(ball.view, t, cam, rp, p);
  }
  catch (const Cancelled& e)
  {
    cancelled = std::string(e.what()) == "render cancelled";
  }
  check(cancelled, "a progress callback returning false cancels with Cancelled(\"render cancelled\")");
}

void badInput()
{
  const Phantom ball = ballPhantom(8, 2.0);
  const TransferTable t = rampTable(0.3);
  const Camera cam = Camera::framing(ball.view.pointBox(), 0.0, 0.0);
  const RenderParams rp = smallRender(8, ShadingMode::Fusion);
  expectInvalid([&] { renderReference(ball.view, t, cam, rp, params(0)); }, "ReferenceDirections is 0", "M = 0");
  expectInvalid([&] { renderReference(ball.view, t, cam, rp, params(5000)); }, "[1, 4096]", "M = 5000");
  expectInvalid([&] { renderReference(ball.view, t, cam, rp, params(8, 0.6)); }, "ReferenceShadowStep is 0.6",
    "a shadow step above half the spacing");
  ReferenceParams p = params(8);
  p.shadowCutoff = 0.5;
  expectInvalid([&] { renderReference(ball.view, t, cam, rp, p); }, "ReferenceShadowCutoff is 0.5", "cut-off 0.5");
  p = params(8, std::nan(""));
  expectInvalid([&] { renderReference(ball.view, t, cam, rp, p); }, "ReferenceShadowStep is nan", "a NaN shadow step");
  RenderParams bad = rp;
  bad.width = 0;
  expectInvalid([&] { renderReference(ball.view, t, cam, bad, params(8)); }, "image size", "image width 0");
}

/// The test, then its wall time (a figure to read, never asserted).
std::function<void()> timed(void (*test)())
{
  return [test]
  {
    const auto start = std::chrono::steady_clock::now();
    test();
    std::printf("        (%.2f s)\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  };
}
} // namespace

int main()
{
  return runTests("TestReferenceRenderer",
    { { "homogeneous medium filling the box", timed(homogeneousBox) }, { "cone-profile ball", timed(coneBall) },
      { "homogeneous ball", timed(homogeneousBall) }, { "one opaque ball", timed(opaqueBall) },
      { "shadow-ray cut-off", timed(cutoffBound) }, { "modes without an ambient term", timed(modesWithoutAmbient) },
      { "convergence in M", timed(convergence) },
      { "converged field against the reference", timed(fieldAgreement) },
      { "progress and cancellation", timed(progressAndCancel) }, { "bad input", timed(badInput) } });
}
