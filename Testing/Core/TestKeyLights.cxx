// Key lights with shadows (issue 13, KeyLights.h): the shadow volume of a ball over a
// slab, the shadow it casts in a render, Shade on and off, the headlight's identity with
// Eq 14, and the readings of the transmitted term.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/FusionRayCaster.h"
#include "shadowless/KeyLights.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
constexpr int N = 48;

// A slab (z in [3, 9]) over the whole xy extent and, above it, a ball of radius 7 at
// (24, 24, 30); `withBall` false leaves the slab alone.
Phantom ballOverSlab(bool withBall = true)
{
  Phantom p(N, N, N);
  p.fill([&](const glm::dvec3& x)
    {
      const double slab = x.z >= 3.0 && x.z <= 9.0 ? 1.0 : 0.0;
      const double ball = withBall && glm::length(x - glm::dvec3(24, 24, 30)) <= 7.0 ? 1.0 : 0.0;
      return std::max(slab, ball);
    });
  return p;
}

// Nearly opaque above 0.5, white.
TransferTable opaqueTable()
{
  return stepTable(0.5, 0.9, 0.1);
}

// Orthographic, looking down -z; one pixel per unit, pixel (i, j) sees the point (i, j).
Camera topDown()
{
  Camera c;
  c.parallel = true;
  c.focalPoint = glm::dvec3(23.5, 23.5, 23.5);
  c.position = c.focalPoint + glm::dvec3(0, 0, 200.0);
  c.viewUp = glm::dvec3(0, 1, 0);
  c.parallelScale = 0.5 * N;
  return c;
}

RenderParams keyLightParams()
{
  RenderParams rp;
  rp.width = N;
  rp.height = N;
  rp.dim1 = 0.0; // no field: the key light alone
  rp.dim2 = 0.0;
  rp.exposure = 1.0; // the closed forms are of the unexposed colour
  rp.threads = 2;
  return rp;
}

double meanRed(const Image& img, int x0, int x1, int y0, int y1)
{
  double s = 0.0;
  int n = 0;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
    {
      s += img.pixel(x, y)[0];
      ++n;
    }
  return s / n;
}

void shadowVolumeOfBallOverSlab()
{
  const Phantom p = ballOverSlab();
  const ClassifiedMedium m = classifyShadowMedium(p.view, opaqueTable(), 1, 2);
  const ShadowVolume above = computeShadowVolume(m, glm::dvec3(0, 0, 2)); // normalised
  check(std::abs(glm::length(above.omega) - 1.0) < 1e-12, "the direction is normalised");
  // The slab's top face (z = 9.5, the first slab cells' upstream face is their own top).
  const double under = above.at(glm::dvec3(24, 24, 9.5));
  const double away = above.at(glm::dvec3(5, 5, 9.5));
  const double high = above.at(glm::dvec3(24, 24, 40));
  check(under < 0.01, fmt("under the ball the slab gets T = %.4f < 0.01", under));
  check(away > 0.99, fmt("away from the ball the slab gets T = %.4f > 0.99", away));
  check(high > 0.999, fmt("above the ball T = %.5f > 0.999", high));
  // An oblique light moves the shadow: omega = (0.6, 0, 0.8) puts the shadow of the
  // ball's centre (z = 30) on z = 9.5 at x = 24 - 20.5 * 0.75 = 8.6.
  const ShadowVolume oblique = computeShadowVolume(m, glm::dvec3(0.6, 0, 0.8));
  double best = 2.0, bestX = -1.0;
  for (int x = 0; x < N; ++x)
  {
    const double t = oblique.at(glm::dvec3(x, 24, 9.5));
    if (t < best - 1e-6)
    {
      best = t;
      bestX = x;
    }
  }
  int darkFrom = N, darkTo = -1;
  for (int x = 0; x < N; ++x)
  {
    if (oblique.at(glm::dvec3(x, 24, 9.5)) < 0.5)
    {
      darkFrom = std::min(darkFrom, x);
      darkTo = std::max(darkTo, x);
    }
  }
  const double centre = 0.5 * (darkFrom + darkTo);
  check(std::abs(centre - 8.6) <= 1.5, fmt("the oblique shadow is centred at x = %.1f (expected 8.6)", centre));
  check(oblique.at(glm::dvec3(24, 24, 9.5)) > 0.99, "and the slab under the ball is lit then");
  check(above.seconds >= 0.0 && bestX >= 0.0, fmt("sweep time %.4f s", above.seconds));
}

void shadowInTheImage()
{
  // Top view, light from (0.6, 0, 0.8): the ball (x in [17, 31]) hides its own shadow's
  // right end only; the shadow on the slab spans about x in [0, 17] at y = 24.
  const TransferTable t = opaqueTable();
  const Camera cam = topDown();
  Image img[2];
  for (int withBall = 0; withBall < 2; ++withBall)
  {
    const Phantom p = ballOverSlab(withBall == 1);
    const ClassifiedMedium m = classifyShadowMedium(p.view, t, 1, 2);
    const ShadowVolume s = computeShadowVolume(m, glm::dvec3(0.6, 0, 0.8));
    RenderParams rp = keyLightParams();
    rp.keyLights.push_back(KeyLight{ glm::dvec3(0.6, 0, 0.8), glm::dvec3(1.0), false, &s });
    img[withBall] = renderFusion(p.view, t, nullptr, cam, rp);
  }
  const double shadow = meanRed(img[1], 3, 12, 21, 27);
  const double lit = meanRed(img[1], 36, 45, 21, 27);
  const double noBall = meanRed(img[0], 3, 12, 21, 27);
  check(lit > 0.5, fmt("the lit slab is bright: %.3f", lit));
  check(shadow < 0.1 * lit, fmt("the ball's shadow on the slab: %.3f < 0.1 x lit %.3f", shadow, lit));
  check(std::abs(noBall - lit) < 0.02 * lit, fmt("without the ball the same region is lit: %.3f", noBall));
  check(meanRed(img[1], 21, 27, 21, 27) > 0.5, "the ball's top faces the light");
}

// An opaque ball seen from the front, lit by a headlight: with Shade on its centre (normal
// along the light) gets Ka + Kd + Ks = 1 (vtkVolumeProperty's defaults), as with Shade
// off, and its rim (normal across the view) little more than Ka; with Shade off the rim
// is as bright as the centre.
void shadeOnAndOff()
{
  const Phantom ball = ballPhantom(N, 16.0, 1.0);
  const TransferTable t = stepTable(0.5, 1.0, 0.1);
  const Camera cam = topDown();
  RenderParams rp = keyLightParams();
  rp.keyLights.push_back(KeyLight{ glm::dvec3(0, 0, 1), glm::dvec3(0.8), true, nullptr });
  const Image flat = renderFusion(ball.view, t, nullptr, cam, rp);
  rp.shade = true;
  const Image shaded = renderFusion(ball.view, t, nullptr, cam, rp);
  const double flatCentre = meanRed(flat, 22, 25, 22, 25), flatRim = meanRed(flat, 9, 9, 23, 24);
  const double centre = meanRed(shaded, 22, 25, 22, 25), rim = meanRed(shaded, 9, 9, 23, 24);
  check(flatCentre > 0.5 && flatRim > 0.85 * flatCentre,
    fmt("Shade off: isotropic, centre %.3f rim %.3f", flatCentre, flatRim));
  const Material mat;
  check(std::abs(mat.ambient + mat.diffuse + mat.specular - 1.0) < 1e-12 && std::abs(centre - flatCentre) < 0.05 * flatCentre,
    fmt("Shade on: the centre %.3f is Ka + Kd + Ks = 1 times the unshaded %.3f", centre, flatCentre));
  check(rim < 0.6 * flatRim, fmt("Shade on: the rim %.3f is darker than unshaded (%.3f)", rim, flatRim));
}

// A headlight key light is Eq 14: with Shade off, colour w and dim2 = 0 give the image of
// dim2 = w without key lights, exactly. A scene light along the view direction, with its
// swept shadow volume, gives nearly the same image (orthographic view).
void headlightIsEq14()
{
  const Phantom ball = ballPhantom(32, 9.0, 2.0);
  const TransferTable t = rampTable(0.3);
  Camera cam = topDown();
  cam.focalPoint = glm::dvec3(15.5);
  cam.position = cam.focalPoint + glm::dvec3(0, 0, 100);
  cam.parallelScale = 16;
  RenderParams rp = keyLightParams();
  rp.width = rp.height = 32;
  rp.dim2 = 0.7;
  const Image eq14 = renderFusion(ball.view, t, nullptr, cam, rp);
  rp.dim2 = 0.0;
  rp.keyLights.push_back(KeyLight{ glm::dvec3(0, 0, 1), glm::dvec3(0.7), true, nullptr });
  const Image head = renderFusion(ball.view, t, nullptr, cam, rp);
  check(eq14.rgba == head.rgba, "a headlight key light is the transmitted term 1 - A, bit for bit");
  const ClassifiedMedium m = classifyShadowMedium(ball.view, t, 1, 2);
  const ShadowVolume s = computeShadowVolume(m, glm::dvec3(0, 0, 1));
  rp.keyLights = { KeyLight{ glm::dvec3(0, 0, 1), glm::dvec3(0.7), false, &s } };
  const Image swept = renderFusion(ball.view, t, nullptr, cam, rp);
  double diff = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < eq14.rgba.size(); i += 4)
  {
    diff = std::max(diff, std::abs(static_cast<double>(eq14.rgba[i]) - swept.rgba[i]));
    peak = std::max(peak, static_cast<double>(eq14.rgba[i]));
  }
  // The sweep classifies at cell centres and counts a cell's light at its upstream face;
  // the ray classifies every half step: 5.3% of the peak apart on this soft ball.
  check(peak > 0.2 && diff < 0.08 * peak,
    fmt("a swept light along the view gives the headlight's image to %.4f (peak %.3f)", diff, peak));
}

// The transmitted readings on an opaque ball seen from the front: the paper's 1 - A is
// flat, Lambert falls to 0 at the rim, Schlick dims only where g > 0 near the rim.
void transmittedReadings()
{
  const Phantom ball = ballPhantom(N, 16.0, 1.0);
  const TransferTable t = stepTable(0.5, 1.0, 0.1);
  RenderParams rp = keyLightParams();
  rp.dim2 = 1.0;
  double centre[3], rim[3];
  for (int r = 0; r < 3; ++r)
  {
    rp.transmitted = static_cast<TransmittedReading>(r);
    const Image img = renderFusion(ball.view, t, nullptr, topDown(), rp);
    centre[r] = meanRed(img, 22, 25, 22, 25);
    rim[r] = meanRed(img, 9, 9, 23, 24);
    std::printf("    %-9s centre %.3f rim %.3f\n", transmittedReadingName(rp.transmitted), centre[r], rim[r]);
  }
  check(centre[0] > 0.5 && rim[0] > 0.85 * centre[0], "headlight: 1 - A, flat");
  check(centre[2] > 0.95 * centre[0] && rim[2] < 0.6 * rim[0], "lambert: |n.v| falls towards the rim");
  check(centre[1] > 0.95 * centre[0] && rim[1] < rim[0] && rim[1] > rim[2], "schlick: dims the rim, less than Lambert");
  // The factors themselves.
  SurfacePoint s;
  s.hasNormal = true;
  s.normal = glm::dvec3(1, 0, 0);
  s.weight = 0.5;
  const glm::dvec3 eye = glm::normalize(glm::dvec3(1, 0, 1));
  const double c = std::sqrt(0.5);
  check(std::abs(transmittedFactor(TransmittedReading::Lambert, s, eye) - c) < 1e-12, "lambert factor |n.v|");
  check(std::abs(transmittedFactor(TransmittedReading::Schlick, s, eye) - (1.0 - 0.5 * std::pow(1.0 - c, 5))) < 1e-12,
    "schlick factor 1 - g (1 - |n.v|)^5");
  check(transmittedFactor(TransmittedReading::Headlight, s, eye) == 1.0, "headlight factor 1");
  const InterfaceWeight w = InterfaceWeight::forRange(100.0);
  check(w(0.4) == 0.0 && w(2.5) == 1.0 && std::abs(w(1.25) - 0.5) < 1e-12, "interface weight: smoothstep(0.5, 2)");
  check(InterfaceWeight::forRange(0.0)(5.0) == 0.0, "a constant volume has no interfaces");
}

void badKeyLights()
{
  const Phantom ball = ballPhantom(16, 5.0);
  const TransferTable t = rampTable(0.3);
  RenderParams rp = keyLightParams();
  rp.width = rp.height = 8;
  rp.keyLights.push_back(KeyLight{ glm::dvec3(0, 0, 1), glm::dvec3(1.0), false, nullptr });
  expectInvalid([&] { renderFusion(ball.view, t, nullptr, topDown(), rp); }, "has no shadow volume",
    "a scene light without a shadow volume");
  rp.keyLights = std::vector<KeyLight>(limits::KeyLightsMax + 1, KeyLight{ glm::dvec3(0, 0, 1), glm::dvec3(1.0), true });
  expectInvalid([&] { renderFusion(ball.view, t, nullptr, topDown(), rp); }, "at most", "too many key lights");
  rp.keyLights = { KeyLight{ glm::dvec3(0, 0, 1), glm::dvec3(-1.0), true } };
  expectInvalid([&] { renderFusion(ball.view, t, nullptr, topDown(), rp); }, "key light 0 colour", "a negative colour");
  rp.keyLights.clear();
  rp.material.specularPower = 200;
  expectInvalid([&] { renderFusion(ball.view, t, nullptr, topDown(), rp); }, "specular power", "a specular power");
  const ClassifiedMedium m = classifyShadowMedium(ball.view, t, 1, 1);
  expectInvalid([&] { computeShadowVolume(m, glm::dvec3(0.0)); }, "key light direction", "a zero direction");
  const glm::dvec3 d = directionFromAngles(90.0, 0.0, glm::dvec3(0, 0, 1), glm::dvec3(0, 1, 0));
  check(glm::length(d - glm::dvec3(1, 0, 0)) < 1e-12, "azimuth 90 turns towards the view's right");
  const glm::dvec3 e = directionFromAngles(0.0, 90.0, glm::dvec3(0, 0, 1), glm::dvec3(0, 1, 0));
  check(glm::length(e - glm::dvec3(0, 1, 0)) < 1e-12, "elevation 90 is the view's up");
}
} // namespace

int main()
{
  return runTests("TestKeyLights",
    {
      { "the shadow volume of a ball over a slab", shadowVolumeOfBallOverSlab },
      { "the ball's shadow on the slab in a render", shadowInTheImage },
      { "Shade on and off", shadeOnAndOff },
      { "a headlight is Eq 14", headlightIsEq14 },
      { "the transmitted readings", transmittedReadings },
      { "bad key lights", badKeyLights },
    });
}
