// Thin field axes (docs/core.md, "Thin axes"): a volume whose extent along z is below
// half the in-plane cell collapses to a field one cell thick along z, a slab much
// thinner than its cells are wide. Light must still reach every cell only from inside
// the grid or from outside it: at F0 = 0 the field is finite and 0 <= V <= 1, the energy
// audit closes, and the slab's field is what light entering through its faces gives.
// Also: spacings at and beyond the limits the core accepts.

#include "Phantoms.h"
#include "SweepInternal.h"
#include "TestHarness.h"

#include "shadowless/LightRig.h"

#include <algorithm>
#include <cmath>
#include <limits>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
struct ThinCase
{
  const char* name;
  int nx, ny, nz;
  glm::dvec3 spacing;
  int lights;
};

const ThinCase ThinCases[] = {
  { "16x12x1, spacing (1, 1, 0.2)", 16, 12, 1, { 1.0, 1.0, 0.2 }, 72 },
  { "64x64x2, spacing (1, 1, 0.1)", 64, 64, 2, { 1.0, 1.0, 0.1 }, 72 },
  { "5x9x7, spacing (50, 50, 0.1), 300 lights", 5, 9, 7, { 50.0, 50.0, 0.1 }, 300 },
  { "11x12x13, spacing (50, 50, 0.1), 2 lights", 11, 12, 13, { 50.0, 50.0, 0.1 }, 2 },
  { "16x12x7, spacing (1, 1, 1e-12)", 16, 12, 7, { 1.0, 1.0, 1e-12 }, 72 },
};

// A slab of the case's shape classified by `table`: uniform (every scalar 1), or with
// F0 > 0 striped along x (scalars 0 and 1 in alternate pairs of columns), so that it has
// interfaces whose reflected rays travel along the slab.
AmbientField slabField(const ThinCase& c, const TransferTable& table, double radius, double f0 = 0.0)
{
  Phantom p(c.nx, c.ny, c.nz, c.spacing);
  for (int k = 0; k < c.nz; ++k)
    for (int j = 0; j < c.ny; ++j)
      for (int i = 0; i < c.nx; ++i)
      {
        p.at(i, j, k) = f0 > 0.0 ? static_cast<float>((i / 2) % 2) : 1.0f;
      }
  AmbientFieldParams params = fieldParams(c.lights);
  params.discRadiusScale = radius;
  params.f0 = f0;
  params.energyAudit = true;
  return computeAmbientField(p.view, table, params);
}

struct Stats
{
  bool finite = true;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
};

Stats stats(const AmbientField& f)
{
  Stats s;
  for (float v : f.toFloat32())
  {
    s.finite = s.finite && std::isfinite(v);
    s.lo = std::min<double>(s.lo, v);
    s.hi = std::max<double>(s.hi, v);
  }
  return s;
}

void collapsesToOneCell()
{
  for (const ThinCase& c : ThinCases)
  {
    Phantom p(c.nx, c.ny, c.nz, c.spacing);
    const FieldGrid g = FieldGrid::forVolume(p.view, 1);
    check(g.dims[2] == 1 && std::abs(g.spacing.z - c.nz * c.spacing.z) <= 1e-12 * g.spacing.z,
      fmt("%s: the field is %dx%dx%d, one cell of the volume's thickness %g along z", c.name, g.dims[0],
        g.dims[1], g.dims[2], g.spacing.z));
  }
}

void boundedAndClosing()
{
  for (const ThinCase& c : ThinCases)
    for (double radius : { limits::DiscRadiusScaleDefault, 0.5 })
    {
      const AmbientField f = slabField(c, constantTable(0.5), radius);
      const Stats s = stats(f);
      const double closure = f.audit.relativeClosureError();
      check(s.finite && s.lo >= 0.0 && s.hi <= 1.0 && closure < 1e-6,
        fmt("%s, disc radius %.3g: finite, %.4f <= V <= %.4f, audit closes to %.1e", c.name, radius, s.lo, s.hi,
          closure));
    }
}

void transparentSlab()
{
  for (const ThinCase& c : ThinCases)
  {
    const Stats s = stats(slabField(c, constantTable(1e-9), limits::DiscRadiusScaleDefault));
    check(s.finite && s.lo > 1.0 - 1e-5 && s.hi <= 1.0,
      fmt("%s, transparent: V = 1 everywhere (%.7f ... %.7f)", c.name, s.lo, s.hi));
  }
}

// The field of an opaque slab one cell thick along z, away from its in-plane border, when
// light reaches a cell only from outside, through the slab's faces. A light whose beam
// crosses cells fastest along z (|w_z| / h_z the largest of |w_a| / h_a) meets each cell
// unattenuated; a grazing light's upstream point lies a fraction (|w_z| / h_z) /
// (|w_a| / h_a) of a cell outside the slab, the rest in the opaque neighbour upstream.
// The field records that light by its rule (the default's, FieldSampling), the slab
// being opaque (nothing leaves it).
double opaqueSlabInterior(const FieldGrid& g, const LightRig& rig)
{
  double sum = 0.0;
  for (const DiscLight& l : rig.lights())
  {
    const glm::dvec3 rate = glm::abs(l.omega) / g.spacing;
    const double entering = rate.z / std::max({ rate.x, rate.y, rate.z });
    double out = 0.0;
    sum += detail::recordLight(AmbientFieldParams{}.sampling, entering, -1e30, 1.0, out,
      [](double v) { return std::exp(v); });
  }
  return sum / rig.count();
}

void opaqueSlab()
{
  for (const ThinCase& c : ThinCases)
  {
    const AmbientField f = slabField(c, constantTable(1.0), limits::DiscRadiusScaleDefault);
    const FieldGrid& g = f.grid();
    const LightRig rig(c.lights, LightSet::Antipodal, limits::DiscRadiusScaleDefault, g.box(), glm::dmat3(1.0));
    const double expected = opaqueSlabInterior(g, rig);
    double worst = 0.0;
    for (int j = 2; j < g.dims[1] - 2; ++j)
      for (int i = 2; i < g.dims[0] - 2; ++i)
      {
        worst = std::max(worst, std::abs(f.at(i, j, 0) - expected));
      }
    check(worst < 1e-5,
      fmt("%s, opaque: V = %.5f inside the rim, light through the faces only (worst difference %.1e)", c.name,
        expected, worst));
  }
}

void reflectionsInThinSlabs()
{
  for (const ThinCase& c : ThinCases)
  {
    const AmbientField f = slabField(c, stepTable(0.5, 1.0), limits::DiscRadiusScaleDefault, 0.5);
    const double closure = f.audit.relativeClosureError();
    check(stats(f).finite && f.audit.reflectedRays > 0 && closure < 1e-6,
      fmt("%s, opaque stripes, F0 = 0.5: finite, %llu reflected rays, audit closes to %.1e", c.name,
        static_cast<unsigned long long>(f.audit.reflectedRays), closure));
  }
}

void spacingLimits()
{
  Phantom p(6, 6, 6);
  const double inf = std::numeric_limits<double>::infinity();
  struct Bad
  {
    double value;
    const char* message;
  };
  for (const Bad& b : { Bad{ 0.0, "spacing z is 0" }, Bad{ -1.0, "spacing z is -1" },
         Bad{ std::nan(""), "spacing z is nan" }, Bad{ inf, "spacing z is inf" },
         Bad{ limits::GridSpacingMin / 10, "spacing z is 1e-21" }, Bad{ limits::GridSpacingMax * 10, "spacing z is 1e+21" } })
  {
    VolumeView v = p.view;
    v.spacing.z = b.value;
    expectInvalid([&] { FieldGrid::forVolume(v, 1); }, b.message, fmt("the field grid refuses spacing z %g", b.value));
  }
  VolumeView v = p.view;
  v.spacing = glm::dvec3(1.0, 1.0, limits::GridSpacingMin / 10);
  expectInvalid([&] { computeAmbientField(v, constantTable(0.5), fieldParams(6)); },
    "it must be finite and in [1e-20, 1e+20]", "and so does the precompute, naming the limits");
}

// Opacity is per unit distance: a volume in other units, with the unit distance in the
// same units, is the same medium, and must give the same field.
void unitsDoNotMatter()
{
  Phantom ball = ballPhantom(16, 5.0);
  TransferFunction tf;
  tf.opacity = { { 0.0, 0.0 }, { 1.0, 0.5 } };
  const std::vector<float> base =
    computeAmbientField(ball.view, TransferTable(tf, 0.0, 1.0), fieldParams(24)).toFloat32();
  auto all = [](std::size_t) { return true; };
  for (double unit : { 1e-12, 1e12 })
  {
    Phantom scaled = ball;
    scaled.view.spacing = glm::dvec3(unit);
    tf.unitDistance = unit;
    const AmbientField f = computeAmbientField(scaled.view, TransferTable(tf, 0.0, 1.0), fieldParams(24));
    const double e = relativeL2(f.toFloat32(), base, all);
    check(e < 1e-5, fmt("spacing and unit distance %g: the unit-spacing field (relative L2 %.1e)", unit, e));
  }
}
} // namespace

int main()
{
  return runTests("TestThinAxes",
    { { "a thin axis collapses to one cell", collapsesToOneCell },
      { "bounded, finite and closing", boundedAndClosing }, { "transparent thin slabs", transparentSlab },
      { "opaque thin slabs: light from outside", opaqueSlab },
      { "reflections in thin slabs", reflectionsInThinSlabs }, { "spacing limits", spacingLimits },
      { "units do not matter", unitsDoNotMatter } });
}
