// Numerical stability at the extremes (architecture.md "Tests are the contract"):
// opacity 0 and 1 everywhere, thin and anisotropic volumes, constant volumes, NaN and
// Inf scalars, 1 and 4096 lights, float16 storage, huge and tiny scalar ranges, every
// scalar type, tiny epsilon, quarter resolution, memory limits, cancellation, bad input.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/FusionRayCaster.h"

#include <cmath>
#include <cstdint>
#include <limits>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
bool finite(const std::vector<float>& v)
{
  for (float x : v)
  {
    if (!std::isfinite(x))
    {
      return false;
    }
  }
  return true;
}

double maxValue(const std::vector<float>& v)
{
  double m = 0.0;
  for (float x : v)
  {
    m = std::max<double>(m, x);
  }
  return m;
}

Image quickRender(const VolumeView& v, const TransferTable& t, const AmbientField* f, ShadingMode mode = ShadingMode::Fusion)
{
  RenderParams rp;
  rp.width = rp.height = 24;
  rp.mode = mode;
  rp.background = glm::dvec3(0.1, 0.2, 0.3);
  return renderFusion(v, t, f, Camera::framing(v.pointBox(), 30, 20), rp);
}

void opacityExtremes()
{
  Phantom ball = ballPhantom(16, 5.0);
  const AmbientField zero = computeAmbientField(ball.view, constantTable(0.0), fieldParams(12));
  const Image img = quickRender(ball.view, constantTable(0.0), &zero);
  bool bg = true;
  for (int i = 0; i < img.width * img.height; ++i)
  {
    bg = bg && std::abs(img.rgba[4 * i + 2] - 0.3f) < 1e-6f && img.rgba[4 * i + 3] == 0.0f;
  }
  check(maxValue(zero.toFloat32()) == 0.0 && bg, "opacity 0 everywhere: V = 0 and the image is the background");

  const AmbientField one = computeAmbientField(ball.view, constantTable(1.0), fieldParams(12));
  const std::vector<float> v = one.toFloat32();
  check(finite(v) && maxValue(v) > 0.0 && one.at(8, 8, 8) == 0.0f,
    fmt("opacity 1 everywhere: finite, the boundary lit (max %.3f), the interior dark", maxValue(v)));
  check(finite(quickRender(ball.view, constantTable(1.0), &one).rgba), "and it renders finite");
}

void thinAndAnisotropic()
{
  Phantom thin(16, 12, 1);
  thin.fill([](const glm::dvec3&) { return 1.0; });
  const AmbientField f = computeAmbientField(thin.view, rampTable(0.5), fieldParams(12));
  check(f.grid().dims[2] == 1 && finite(f.toFloat32()) && maxValue(f.toFloat32()) > 0.5,
    fmt("one voxel thick: a %dx%dx%d field, lit (max %.3f)", f.grid().dims[0], f.grid().dims[1], f.grid().dims[2], maxValue(f.toFloat32())));
  const Image img = quickRender(thin.view, rampTable(0.5), &f);
  double alpha = 0.0;
  for (int i = 0; i < img.width * img.height; ++i)
    alpha = std::max<double>(alpha, img.rgba[4 * i + 3]);
  check(finite(img.rgba) && alpha > 0.0, "and it renders (a thin slab is visible)");

  Phantom aniso(24, 24, 4, glm::dvec3(0.5, 0.5, 5.0));
  aniso.fill([](const glm::dvec3&) { return 1.0; });
  const AmbientField fa = computeAmbientField(aniso.view, constantTable(1e-7), fieldParams(24));
  double vmin = 1.0;
  for (float x : fa.toFloat32())
    vmin = std::min<double>(vmin, x);
  check(fa.grid().dims[2] == 40 && vmin > 0.999,
    fmt("5 mm slices, 0.5 mm pixels: field z = round(4 x 5 / 0.5) = %d, transparent medium V >= 0.999 (min %.5f)",
      fa.grid().dims[2], vmin));
}

void constantVolumes()
{
  Phantom c(12, 12, 12);
  c.fill([](const glm::dvec3&) { return 7.0; });
  const auto range = c.view.finiteRange();
  TransferFunction tf;
  tf.opacity = { { 6.0, 0.0 }, { 7.0, 0.2 }, { 8.0, 0.2 } };
  const TransferTable t(tf, range[0], range[1]);
  const AmbientField f = computeAmbientField(c.view, t, fieldParams(12));
  check(finite(f.toFloat32()) && maxValue(f.toFloat32()) > 0.5 && f.at(6, 6, 6) > 0.0f,
    "a constant volume (range widened): a finite, lit field");
}

void nonFiniteScalars()
{
  Phantom ball = ballPhantom(20, 6.0);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  ball.at(10, 10, 10) = nan;
  ball.at(5, 9, 9) = inf;
  ball.at(9, 5, 9) = -inf;
  for (int i = 0; i < 20; ++i)
    ball.at(i, 2, 2) = nan;
  const auto range = ball.view.finiteRange();
  check(std::isfinite(range[0]) && std::isfinite(range[1]) && range[1] <= 1.0, "the data range skips NaN and Inf");
  AmbientFieldParams p = fieldParams(24);
  p.f0 = 0.04;
  const TransferTable t = rampTable(0.6, range[0], range[1]);
  const AmbientField f = computeAmbientField(ball.view, t, p);
  check(finite(f.toFloat32()), "NaN and Inf scalars: the field has no NaN (F0 = 0.04, gradients included)");
  check(f.at(10, 10, 10) == 0.0f, "the cell of a NaN voxel is transparent (V = 0)");
  check(finite(quickRender(ball.view, t, &f).rgba), "the render has no NaN pixels");
}

void lightExtremes()
{
  Phantom ball = ballPhantom(12, 4.0);
  const TransferTable t = rampTable(0.5);
  const AmbientField one = computeAmbientField(ball.view, t, fieldParams(1));
  const AmbientField many = computeAmbientField(ball.view, t, fieldParams(4096));
  check(one.lights == 1 && finite(one.toFloat32()) && maxValue(one.toFloat32()) <= 1.0, "1 light: bounded, finite");
  check(many.lights == 4096 && finite(many.toFloat32()) && maxValue(many.toFloat32()) <= 1.0,
    fmt("4096 lights: bounded, finite (%.2f s)", many.seconds));
}

void halfPrecision()
{
  Phantom ball = ballPhantom(20, 6.0);
  const TransferTable t = rampTable(0.5);
  AmbientFieldParams p = fieldParams(24);
  const AmbientField f32 = computeAmbientField(ball.view, t, p);
  p.precision = FieldPrecision::Float16;
  const AmbientField f16 = computeAmbientField(ball.view, t, p);
  double worst = 0.0;
  for (std::size_t i = 0; i < f32.grid().cellCount(); ++i)
  {
    if (f32.at(i) > 1e-3f)
      worst = std::max(worst, std::abs(double(f16.at(i)) - f32.at(i)) / f32.at(i));
  }
  check(worst < 1e-3, fmt("float16 field within %.2e relative of float32 (half has 11 significant bits)", worst));
  check(f16.bytes() * 2 == f32.bytes(), fmt("float16 halves the memory (%zu vs %zu bytes)", f16.bytes(), f32.bytes()));
  // Overflow guard: values above half's range saturate instead of becoming Inf.
  const FieldGrid g = f32.grid();
  const AmbientField big = AmbientField::fromValues(g, std::vector<float>(g.cellCount(), 1e6f), FieldPrecision::Float16);
  check(std::isfinite(big.at(0)) && big.at(0) == 65504.0f, "float16 overflow saturates at 65504, never Inf");
}

template <typename T>
std::vector<float> fieldOfType(const Phantom& src, double scale, double offset)
{
  std::vector<T> data(src.values.size());
  for (std::size_t i = 0; i < data.size(); ++i)
  {
    data[i] = static_cast<T>(std::round(src.values[i] * scale + offset));
  }
  VolumeView v = src.view;
  v.data = data.data();
  v.type = std::is_same_v<T, std::uint8_t> ? ScalarType::UInt8
    : std::is_same_v<T, std::int16_t>      ? ScalarType::Int16
    : std::is_same_v<T, std::uint16_t>     ? ScalarType::UInt16
    : std::is_same_v<T, std::int32_t>      ? ScalarType::Int32
    : std::is_same_v<T, double>            ? ScalarType::Float64
                                           : ScalarType::Float32;
  TransferFunction tf;
  tf.opacity = { { offset, 0.0 }, { offset + scale, 0.5 } };
  return computeAmbientField(v, TransferTable(tf, offset, offset + scale), fieldParams(12)).toFloat32();
}

void scalarTypesAndRanges()
{
  Phantom ball = ballPhantom(16, 5.0);
  for (float& x : ball.values)
    x = std::round(x * 200.0f) / 200.0f; // representable exactly in every type below
  const std::vector<float> ref = fieldOfType<float>(ball, 200.0, 0.0);
  auto all = [](std::size_t) { return true; };
  check(relativeL2(fieldOfType<std::uint8_t>(ball, 200.0, 0.0), ref, all) < 1e-5 &&
      relativeL2(fieldOfType<std::int16_t>(ball, 200.0, -100.0), ref, all) < 1e-5 &&
      relativeL2(fieldOfType<std::uint16_t>(ball, 200.0, 1000.0), ref, all) < 1e-5 &&
      relativeL2(fieldOfType<std::int32_t>(ball, 200.0, -70000.0), ref, all) < 1e-5 &&
      relativeL2(fieldOfType<double>(ball, 200.0, 0.0), ref, all) < 1e-5,
    "uint8, int16, uint16, int32 and float64 volumes give the float32 field");
  // The same shape scaled by 1e30 and 1e-30 (float64): the TF follows, the field must not change.
  std::vector<double> huge(ball.values.size()), tiny(ball.values.size());
  for (std::size_t i = 0; i < huge.size(); ++i)
  {
    huge[i] = ball.values[i] * 1e30;
    tiny[i] = ball.values[i] * 1e-30;
  }
  auto fieldScaled = [&](const std::vector<double>& d, double s)
  {
    VolumeView v = ball.view;
    v.data = d.data();
    v.type = ScalarType::Float64;
    TransferFunction tf;
    tf.opacity = { { 0.0, 0.0 }, { s, 0.5 } };
    return computeAmbientField(v, TransferTable(tf, 0.0, s), fieldParams(12)).toFloat32();
  };
  TransferFunction unit;
  unit.opacity = { { 0.0, 0.0 }, { 1.0, 0.5 } };
  const std::vector<float> base = computeAmbientField(ball.view, TransferTable(unit, 0.0, 1.0), fieldParams(12)).toFloat32();
  const double eh = relativeL2(fieldScaled(huge, 1e30), base, all), et = relativeL2(fieldScaled(tiny, 1e-30), base, all);
  check(eh < 1e-5 && et < 1e-5, fmt("scalar ranges of 1e30 and 1e-30: the field is unchanged (%.1e, %.1e)", eh, et));
}

void reflectionExtremes()
{
  Phantom ball = ballPhantom(16, 5.0, 0.8);
  const AmbientField f = computeAmbientField(ball.view, stepTable(0.5, 0.9), extremeReflectionParams(12));
  check(finite(f.toFloat32()) && f.audit.relativeClosureError() < 1e-5,
    fmt("F0 = 1, epsilon 1e-6, 4 generations: terminates (%llu rays), finite, audit closes (%.1e)",
      static_cast<unsigned long long>(f.audit.reflectedRays), f.audit.relativeClosureError()));
}

void quarterResolution()
{
  Phantom ball = ballPhantom(32, 10.0);
  const AmbientField f = computeAmbientField(ball.view, rampTable(0.5), fieldParams(24, 4));
  check(f.grid().dims[0] == 8 && finite(f.toFloat32()) && maxValue(f.toFloat32()) <= 1.0 && maxValue(f.toFloat32()) > 0.0,
    "field resolution 1/4: an 8^3 field for a 32^3 volume, bounded and lit");
  check(finite(quickRender(ball.view, rampTable(0.5), &f).rgba), "and it renders finite");
}

void limitsAndCancellation()
{
  Phantom ball = ballPhantom(16, 5.0);
  AmbientFieldParams p = fieldParams(12);
  p.memoryLimitBytes = 1024.0;
  expectInvalid([&] { computeAmbientField(ball.view, rampTable(0.5), p); }, "raise MemoryLimitGiB",
    "over the memory limit: an error naming the need, the limit and the remedy");
  p = fieldParams(12);
  std::vector<double> seen;
  p.progress = [&](double f) { seen.push_back(f); return true; };
  computeAmbientField(ball.view, rampTable(0.5), p);
  bool monotone = !seen.empty() && std::abs(seen.back() - 1.0) < 1e-12;
  for (std::size_t i = 1; i < seen.size(); ++i)
    monotone = monotone && seen[i] >= seen[i - 1];
  check(monotone, fmt("progress rises monotonically to 1 (%zu reports)", seen.size()));
  p.progress = [](double f) { return f < 0.3; };
  bool cancelled = false;
  try
  {
    computeAmbientField(ball.view, rampTable(0.5), p);
  }
  catch (const Cancelled&)
  {
    cancelled = true;
  }
  check(cancelled, "a progress callback returning false cancels with shadowless::Cancelled");
  p.energyAudit = true;
  cancelled = false;
  try
  {
    computeAmbientField(ball.view, rampTable(0.5), p);
  }
  catch (const Cancelled&)
  {
    cancelled = true;
  }
  check(cancelled, "cancellation also works with the audit (two-barrier path)");
}

void badInput()
{
  Phantom ball = ballPhantom(8, 2.0);
  const TransferTable t = rampTable(0.5);
  VolumeView v = ball.view;
  v.dims[1] = 0;
  expectInvalid([&] { computeAmbientField(v, t, fieldParams(6)); }, "dimension y is 0", "a zero dimension is named");
  v = ball.view;
  v.spacing.z = -1.0;
  expectInvalid([&] { computeAmbientField(v, t, fieldParams(6)); }, "spacing z is -1", "a negative spacing is named");
  v = ball.view;
  v.spacing.x = std::nan("");
  expectInvalid([&] { computeAmbientField(v, t, fieldParams(6)); }, "spacing x is nan", "a NaN spacing is named");
  v = ball.view;
  v.data = nullptr;
  expectInvalid([&] { computeAmbientField(v, t, fieldParams(6)); }, "no scalar data", "null data is refused");
  AmbientFieldParams p = fieldParams(6);
  p.f0 = 1.5;
  expectInvalid([&] { computeAmbientField(ball.view, t, p); }, "F0 is 1.5; it must be in [0, 1]", "F0 out of range is named");
  p = fieldParams(6);
  p.resolutionDivisor = 3;
  expectInvalid([&] { computeAmbientField(ball.view, t, p); }, "1, 2 or 4", "divisor 3 is refused");
}
} // namespace

int main()
{
  return runTests("TestExtremes",
    { { "opacity 0 and 1 everywhere", opacityExtremes }, { "thin and anisotropic volumes", thinAndAnisotropic },
      { "constant volumes", constantVolumes }, { "NaN and Inf scalars", nonFiniteScalars },
      { "1 and 4096 lights", lightExtremes }, { "float16 storage", halfPrecision },
      { "scalar types and extreme ranges", scalarTypesAndRanges }, { "reflection extremes", reflectionExtremes },
      { "quarter resolution", quarterResolution }, { "memory limit and cancellation", limitsAndCancellation },
      { "bad input", badInput } });
}
