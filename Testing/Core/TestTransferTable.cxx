// Transfer-function tables with VTK's conventions (vtk-volume-conventions.md section 2),
// the A9 step correction, parsing and presets, and the Eq 7 field grid.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/AmbientField.h"
#include "shadowless/Enums.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/Limits.h"
#include "shadowless/TransferFunction.h"

#include <algorithm>
#include <cmath>
#include <limits>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
void piecewiseSemantics()
{
  TransferFunction tf;
  tf.opacity = { { 100, 0.2 }, { 0, 0.0 }, { 200, 0.6 } }; // unsorted on purpose
  tf.color = { { 0, 1, 0, 0 }, { 100, 0, 1, 0 } };
  check(std::abs(tf.opacityAt(50) - 0.1) < 1e-12, "linear between nodes (nodes sorted first)");
  check(tf.opacityAt(-5) == 0.0 && tf.opacityAt(500) == 0.6, "clamped to the end values outside the nodes");
  check(std::abs(tf.colorAt(25).r - 0.75) < 1e-12 && tf.colorAt(1000).g == 1.0, "colour: linear, clamped");
  check(tf.opacityAt(std::nan("")) == 0.0, "NaN is transparent");
  TransferFunction empty;
  check(empty.opacityAt(3) == 0.0 && empty.colorAt(3) == glm::dvec3(1.0), "empty TF: transparent and white");
}

void duplicateNodes()
{
  // vtkPiecewiseFunction::AddPoint and vtkColorTransferFunction::AddRGBPoint (VTK 9.2,
  // AllowDuplicateScalars off): a node at the x of an earlier one replaces it.
  TransferFunction dup;
  dup.opacity = { { 0, 0.2 }, { 0.5, 0.0 }, { 0.5, 1.0 } };
  dup.color = { { 0.5, 1, 0, 0 }, { 0.5, 0, 1, 0 } };
  check(std::abs(dup.opacityAt(0.25) - 0.6) < 1e-12 && dup.opacityAt(0.5) == 1.0,
    "the later opacity node at x = 0.5 replaces the earlier one (a ramp to 1, no step)");
  check(dup.colorAt(0.5) == glm::dvec3(0, 1, 0) && dup.colorAt(0.0) == glm::dvec3(0, 1, 0),
    "the later colour node replaces the earlier one");
  TransferFunction kept;
  kept.opacity = { { 0, 0.2 }, { 0.5, 1.0 } };
  kept.color = { { 0.5, 0, 1, 0 } };
  const TransferTable a(dup, 0, 1);
  const TransferTable b(kept, 0, 1);
  check(a.opacityTable() == b.opacityTable() && a.colorTable() == b.colorTable(),
    "the tables equal those of the nodes VTK keeps");
  const auto parsed = TransferFunction::parseOpacity("0.5:0,0.5:1,0:0.2");
  check(parsed.size() == 2 && parsed[0].x == 0.0 && parsed[1].x == 0.5 && parsed[1].a == 1.0,
    "parseOpacity returns the nodes in effect, sorted");
}

void vtkTableRule()
{
  TransferFunction tf;
  tf.opacity = { { 0, 0 }, { 500, 0.5 }, { 4095, 1.0 } };
  tf.color = { { 0, 0, 0, 1 }, { 4095, 1, 0, 0 } };
  const TransferTable t(tf, 0, 4095);
  check(t.width() == 1024, fmt("nodes 500 apart over [0, 4095]: W = 1024 (got %d)", t.width()));
  double worst = 0.0;
  for (int i = 0; i < t.width(); ++i)
  {
    const double x = 4095.0 * i / (t.width() - 1);
    worst = std::max(worst, std::abs(t.opacityTable()[i] - tf.opacityAt(x)));
  }
  check(worst < 1e-6, fmt("entry i is TF(r0 + i (r1 - r0) / (W - 1)) (max error %.1e)", worst));
  TransferFunction fine;
  fine.opacity = { { 0, 0 }, { 0.2, 1 } , { 255, 1 } };
  const TransferTable tw(fine, 0, 255);
  check(tw.width() == 2048, fmt("nodes 0.2 apart over [0, 255]: W = 2048 (got %d)", tw.width()));
  // Texel-centre lookup: s W - 0.5, so the value at s = (i + 0.5) / W is entry i exactly.
  const int i = 300;
  const double v = (i + 0.5) / t.width() * 4095.0;
  check(std::abs(t.opacity(v) - t.opacityTable()[i]) < 1e-6, "lookup at texel centre i returns entry i (GL addressing)");
  check(t.opacity(-100) == t.opacityTable()[0] && t.opacity(1e9) == t.opacityTable().back(), "lookup clamps to edge");
  check(t.opacity(std::numeric_limits<double>::infinity()) == 0.0f && t.opacity(std::nan("")) == 0.0f,
    "Inf and NaN scalars are transparent");
  check(texelCoordinate((i + 0.5) / t.width(), t.width()) == i && texelCoordinate(-1.0, 8) == 0.0 &&
      texelCoordinate(2.0, 8) == 7.0 && texelCoordinate(0.5, 8) == 3.5,
    "texelCoordinate: s W - 0.5, clamped to [0, W - 1]");
}

void stepCorrection()
{
  TransferFunction tf;
  tf.opacity = { { 0, 0.3 }, { 1, 0.3 } };
  tf.unitDistance = 2.0;
  const TransferTable t(tf, 0, 1);
  const auto c = t.correctedOpacityTable(0.5);
  const double expect = 1.0 - std::pow(0.7, 0.5 / 2.0);
  check(std::abs(c[10] - expect) < 1e-7, fmt("alpha_step = 1 - (1 - a)^(step / unit) (%.6f vs %.6f)", c[10], expect));
  // Two half steps compose to one full step.
  const double half = t.stepOpacity(0.5, 1.0), full = t.stepOpacity(0.5, 2.0);
  check(std::abs((1 - half) * (1 - half) - (1 - full)) < 1e-6, "two half steps transmit what one full step does");
}

void hashes()
{
  TransferFunction tf = preset("ct-bone", -1024, 3071);
  const TransferTable a(tf, -1024, 3071);
  TransferFunction colourOnly = tf;
  colourOnly.color[2].r = 0.1;
  const TransferTable b(colourOnly, -1024, 3071);
  TransferFunction opacityEdit = tf;
  opacityEdit.opacity[2].a = 0.2;
  const TransferTable c(opacityEdit, -1024, 3071);
  TransferFunction unit = tf;
  unit.unitDistance = 0.5;
  const TransferTable d(unit, -1024, 3071);
  check(a.opacityHash() == b.opacityHash() && a.colorHash() != b.colorHash(), "a colour edit changes only the colour hash");
  check(a.opacityHash() != c.opacityHash(), "an opacity edit changes the opacity hash");
  check(a.opacityHash() != d.opacityHash(), "the unit distance is part of the opacity hash");
}

void parsingAndPresets()
{
  const auto o = TransferFunction::parseOpacity("-1000:0,300:0.5");
  check(o.size() == 2 && o[1].x == 300 && o[1].a == 0.5, "parse \"x:a,x:a\"");
  const auto c = TransferFunction::parseColor("0:1:0.5:0.25");
  check(c.size() == 1 && c[0].g == 0.5, "parse \"x:r:g:b\"");
  expectInvalid([] { TransferFunction::parseOpacity("0:0,300"); }, "\"300\"", "a malformed opacity item is named");
  expectInvalid([] { TransferFunction::parseOpacity("0:1.5"); }, "[0, 1]", "opacity above 1 names the limit");
  expectInvalid([] { TransferFunction::parseColor("0:1:x:0"); }, "\"x\" is not a number", "a bad number is named");
  expectInvalid([] { preset("ct-brain", 0, 1); }, "ct-bone", "an unknown preset lists the known ones");
  for (const auto& n : presetNames())
  {
    const TransferFunction tf = preset(n, -1024, 3071);
    bool ok = true;
    try
    {
      tf.validate();
    }
    catch (const std::exception&)
    {
      ok = false;
    }
    check(ok && !tf.opacity.empty() && !tf.color.empty(), "preset " + n + " is valid");
  }
  TransferFunction bad;
  bad.unitDistance = 0.0;
  expectInvalid([&] { TransferTable(bad, 0, 1); }, "unit distance is 0", "unit distance 0 is refused");
  expectInvalid([&] { TransferTable(TransferFunction{}, 0, std::nan("")); }, "must be finite", "a NaN range is refused");
}

void constantAndDegenerateRanges()
{
  TransferFunction tf;
  tf.opacity = { { 5, 0.4 }, { 6, 0.4 } };
  const TransferTable t(tf, 5, 5);
  check(t.rangeMax() > t.rangeMin() && std::abs(t.opacity(5) - 0.4) < 1e-6, "a constant range is widened, lookups work");
  const TransferTable huge(preset("mr-default", 0, 1e30), 0, 1e30);
  check(std::abs(huge.opacity(1e30) - 0.4) < 1e-5, "range [0, 1e30]: lookups are well conditioned");
  const TransferTable tiny(preset("mr-default", 0, 1e-30), 0, 1e-30);
  check(std::abs(tiny.opacity(1e-30) - 0.4) < 1e-5, "range [0, 1e-30]: lookups are well conditioned");
}

void eq7Grid()
{
  // The real CT: 512 x 512 x 48, 0.5703 mm pixels, 5 mm slices.
  Phantom ct(512, 512, 48, glm::dvec3(0.5703, 0.5703, 5.0));
  const FieldGrid g1 = FieldGrid::forVolume(ct.view, 1);
  check(g1.dims[0] == 512 && g1.dims[1] == 512 && g1.dims[2] == static_cast<int>(std::lround(48 * 5.0 / 0.5703)),
    fmt("Eq 7: 512 x 512 x 48 at 0.5703/5 mm -> %d x %d x %d (V_z = round(N_z dz / Ps) = 421)", g1.dims[0], g1.dims[1], g1.dims[2]));
  check(std::abs(g1.cellCenter(0, 0, 0).x - ct.view.origin.x) < 1e-9, "full-resolution cell centres sit on the CT's in-plane points");
  const FieldGrid g2 = FieldGrid::forVolume(ct.view, 2), g4 = FieldGrid::forVolume(ct.view, 4);
  check(g2.dims[0] == 256 && g2.dims[2] == 210 && g4.dims[0] == 128 && g4.dims[2] == 105,
    fmt("divisors 2 and 4: %dx%dx%d and %dx%dx%d", g2.dims[0], g2.dims[1], g2.dims[2], g4.dims[0], g4.dims[1], g4.dims[2]));
  const double aniso = std::max({ g2.spacing.x, g2.spacing.y, g2.spacing.z }) / std::min({ g2.spacing.x, g2.spacing.y, g2.spacing.z });
  check(aniso < 1.01, fmt("field cells are isotropic to rounding (ratio %.4f)", aniso));
  expectInvalid([&] { FieldGrid::forVolume(ct.view, 3); }, "1, 2 or 4", "divisor 3 is refused");
}

void parameterTable()
{
  check(parameterSpec("NumberOfLights").defaultValue == limits::NumberOfLightsDefault &&
      parameterSpec("NumberOfLights").max == limits::NumberOfLightsMax,
    "the parameter table reads the limits constants");
  bool defaultsInRange = true;
  for (const auto& s : parameterSpecs())
  {
    defaultsInRange = defaultsInRange && s.defaultValue >= s.min && s.defaultValue <= s.max;
  }
  check(defaultsInRange, "every default lies in its range");
  const AmbientFieldParams p;
  check(p.numberOfLights == parameterSpec("NumberOfLights").defaultValue &&
      p.discRadiusScale == parameterSpec("DiscRadiusScale").defaultValue && p.f0 == parameterSpec("F0").defaultValue &&
      1.0 / p.resolutionDivisor == parameterSpec("FieldResolutionScale").defaultValue,
    "AmbientFieldParams defaults equal the table");
  bool threw = false;
  try
  {
    parameterSpec("NoSuchThing");
  }
  catch (const std::out_of_range&)
  {
    threw = true;
  }
  check(threw, "unknown parameter names throw");
  expectInvalid([] { checkParameter("Dim1", -1.0); }, "Dim1 is -1; it must be in [0, 8]",
    "checkParameter names the parameter, the value and the range");
  expectInvalid([] { checkParameter("Dim1", 8.0000001, "--dim1"); },
    "--dim1 is 8.0000001; it must be in [0, 8] (Dim1)", "a label comes first, the parameter after it");
  expectInvalid([] { checkParameter("F0", std::nan("")); }, "F0 is nan", "NaN is out of every range");
  checkParameter("NumberOfLights", 4096);
  check(parameterSpec("Dim2").clamp(9.0) == 8.0 && parameterSpec("Dim2").clamp(-1.0) == 0.0 &&
      parameterSpec("Dim2").clamp(0.3) == 0.3,
    "ParameterSpec::clamp clamps to the range (the mapper's setters)");
}

void enumTables()
{
  bool ordered = true;
  for (const EnumSpec* spec : enumSpecs())
  {
    for (std::size_t i = 0; i < spec->entries.size(); ++i)
    {
      const EnumEntry& e = spec->entries[i];
      ordered = ordered && e.value == static_cast<int>(i) && spec->valueOf(e.name) == e.value &&
        std::string(spec->nameOf(e.value)) == e.name;
    }
  }
  check(enumSpecs().size() == 8 && ordered, "every enum table lists the values 0, 1, ... and round-trips its names");
  check(std::string(shadingModeName(ShadingMode::PlainDVR)) == "dvr" &&
      shadingModeFromName("transmitted") == ShadingMode::TransmittedOnly &&
      interpolationFromName("masked-trilinear") == AmbientInterpolation::MaskedTrilinear &&
      precisionFromName("float16") == FieldPrecision::Float16 && std::string(lightSetName(LightSet::Fibonacci)) == "fibonacci",
    "the core's name functions read the tables");
  expectInvalid([] { shadingModeFromName("mip"); }, "unknown shading mode 'mip'; known: fusion, ambient, transmitted, dvr",
    "an unknown name lists the known ones");
}
} // namespace

// The quality presets: one row per QualityPreset entry in its order, every value inside
// its parameter's range and enumeration, Balanced equal to the defaults, and the
// presets ordered by cost (Interactive no more lights or cells than Balanced, High no
// fewer).
void qualityPresetTable()
{
  const auto& q = qualityPresets();
  const EnumSpec& names = qualityPresetSpec();
  bool ok = q.size() == names.entries.size();
  for (std::size_t i = 0; ok && i < q.size(); ++i)
  {
    ok = q[i].preset == static_cast<int>(i) && parameterSpec("NumberOfLights").contains(q[i].numberOfLights) &&
      parameterSpec("FieldResolutionScale").contains(q[i].fieldResolutionScale) &&
      parameterSpec("SampleDistance").contains(q[i].sampleDistance) &&
      std::string(fieldPrecisionSpec().nameOf(q[i].fieldPrecision)) != "unknown" &&
      std::string(ambientInterpolationSpec().nameOf(q[i].ambientInterpolation)) != "unknown";
  }
  check(ok, "one preset per QualityPreset entry, each value inside its parameter's range or table");
  const QualityPresetValues& b = qualityPreset(names.valueOf("balanced"));
  const RenderParams rp;
  const AmbientFieldParams fp;
  check(b.numberOfLights == limits::NumberOfLightsDefault &&
      b.fieldResolutionScale == 1.0 / limits::FieldResolutionDivisorDefault &&
      b.fieldPrecision == static_cast<int>(fp.precision) && b.ambientInterpolation == static_cast<int>(rp.interpolation) &&
      b.sampleDistance == limits::SampleDistanceDefault,
    "Balanced is the defaults");
  const QualityPresetValues& lo = qualityPreset(names.valueOf("interactive"));
  const QualityPresetValues& hi = qualityPreset(names.valueOf("high"));
  check(lo.numberOfLights <= b.numberOfLights && lo.fieldResolutionScale <= b.fieldResolutionScale &&
      hi.numberOfLights >= b.numberOfLights && hi.fieldResolutionScale >= b.fieldResolutionScale,
    "Interactive costs no more than Balanced, High no less");
  expectInvalid([] { qualityPreset(3); }, "quality preset is 3; it must be in [0, 2]", "an unknown preset is refused");
}

// Progressive refinement's coarse stage (coarseStage(), limits::Progressive*): fewer lights
// (never more than asked), a grid at least as coarse, at most an eighth of the
// classification's sub-samples whatever the requested grid, no reflection pass; the sub-sample count is an
// AmbientFieldParams input of its own whose default (0) is the divisor, exactly.
void coarseStageRule()
{
  bool ok = true;
  for (int lights : { 1, 12, 72, 4096 })
    for (int divisor : { 1, 2, 4 })
    {
      const CoarseStage c = coarseStage(lights, divisor);
      // Classification sub-samples per cell of the Eq 7 grid: the requested field's 1.
      const double samples = std::pow(static_cast<double>(c.subsamples) / c.resolutionDivisor, 3.0);
      ok = ok && c.numberOfLights == std::min(lights, limits::ProgressiveLights) &&
        c.resolutionDivisor == std::min(limits::FieldResolutionDivisorMax, limits::ProgressiveGridFactor * divisor) &&
        c.subsamples == limits::ProgressiveSubsamples && samples <= 0.125 && !c.reflections;
    }
  check(ok, "the coarse stage: min(lights, ProgressiveLights), a coarser grid, at most 1/8 of the sub-samples");

  Phantom ball = ballPhantom(24, 7.0);
  const TransferTable t = rampTable(0.6);
  AmbientFieldParams p = fieldParams(12, 2);
  const std::vector<float> byDefault = computeAmbientField(ball.view, t, p).toFloat32();
  p.subsamples = 2;
  check(computeAmbientField(ball.view, t, p).toFloat32() == byDefault, "subsamples 0 is the divisor's");
  p.subsamples = 1;
  const AmbientField coarse = computeAmbientField(ball.view, t, p);
  check(coarse.grid().dims == FieldGrid::forVolume(ball.view, 2).dims && coarse.toFloat32() != byDefault,
    "fewer sub-samples: the same grid, another classification");
  p.subsamples = limits::FieldResolutionDivisorMax + 1;
  expectInvalid([&] { p.validate(); }, "sub-samples per cell edge is 5", "too many sub-samples are refused");
}

int main()
{
  return runTests("TestTransferTable",
    { { "piecewise-linear semantics", piecewiseSemantics }, { "duplicate nodes as VTK", duplicateNodes },
      { "VTK table rule and lookup", vtkTableRule },
      { "step correction (A9)", stepCorrection }, { "cache hashes", hashes },
      { "parsing and presets", parsingAndPresets }, { "constant and extreme ranges", constantAndDegenerateRanges },
      { "Eq 7 field grid", eq7Grid }, { "parameter table", parameterTable },
      { "enum tables", enumTables }, { "quality presets", qualityPresetTable },
      { "progressive coarse stage", coarseStageRule } });
}
