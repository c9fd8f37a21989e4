// The light rig of Eq 6 and algorithm.md 2.1: sizes, determinism, antipodal symmetry,
// the shadowless hemisphere property, uniformity, disc geometry, bad input, and the rig
// fixed to the world (a re-ordered file gets the same field).

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/AmbientField.h"
#include "shadowless/LightRig.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cmath>
#include <random>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
// Coefficient of variation of the fraction of lights in the open hemisphere around
// random normals.
double hemisphereCV(const std::vector<glm::dvec3>& d, int samples, double* lo, double* hi)
{
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  double s = 0.0, s2 = 0.0;
  *lo = 1.0;
  *hi = 0.0;
  for (int i = 0; i < samples; ++i)
  {
    const glm::dvec3 n = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
    int count = 0;
    for (const auto& w : d)
    {
      count += glm::dot(w, n) > 0.0 ? 1 : 0;
    }
    const double f = static_cast<double>(count) / d.size();
    s += f;
    s2 += f * f;
    *lo = std::min(*lo, f);
    *hi = std::max(*hi, f);
  }
  const double mean = s / samples;
  return std::sqrt(std::max(0.0, s2 / samples - mean * mean)) / mean;
}

double minNeighbourDegrees(const std::vector<glm::dvec3>& d)
{
  double best = 1e9;
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j)
    {
      best = std::min(best, std::acos(std::clamp(glm::dot(d[i], d[j]), -1.0, 1.0)) * 180.0 / 3.14159265358979);
    }
  return best;
}

void sizesAndUnitVectors()
{
  for (LightSet set : { LightSet::Antipodal, LightSet::Fibonacci })
  {
    for (int n : { 1, 2, 3, 6, 7, 12, 72, 73, 512, 4096 })
    {
      const auto d = sphereDirections(n, set);
      double worst = 0.0;
      for (const auto& w : d)
      {
        worst = std::max(worst, std::abs(glm::length(w) - 1.0));
      }
      check(static_cast<int>(d.size()) == n && worst < 1e-12,
        fmt("%s N=%d: %zu unit vectors (max | |w| - 1 | = %.1e)", lightSetName(set), n, d.size(), worst));
    }
  }
}

void deterministic()
{
  const auto a = sphereDirections(72, LightSet::Antipodal);
  const auto b = sphereDirections(72, LightSet::Antipodal);
  bool same = true;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    same = same && a[i] == b[i];
  }
  check(same, "the antipodal set is bit-identical between calls");
}

void antipodalSymmetry()
{
  for (int n : { 6, 72, 512 })
  {
    const auto d = sphereDirections(n, LightSet::Antipodal);
    bool ok = true;
    for (int i = 0; i < n / 2; ++i)
    {
      ok = ok && d[i + n / 2] == -d[i];
    }
    double lo, hi;
    const double cv = hemisphereCV(d, 20000, &lo, &hi);
    check(ok, fmt("antipodal N=%d: every light has its antipode", n));
    check(cv < 1e-12 && lo == 0.5 && hi == 0.5,
      fmt("antipodal N=%d: every open hemisphere holds exactly N/2 lights (CV %.2e, range %.3f-%.3f)", n, cv, lo, hi));
  }
  double lo, hi;
  const double cvF = hemisphereCV(sphereDirections(72, LightSet::Fibonacci), 20000, &lo, &hi);
  check(cvF > 0.005 && cvF < 0.06,
    fmt("Fibonacci-72 hemisphere counts vary (CV %.2f%%, range %.3f-%.3f; algorithm.md: 2.95%%)", 100 * cvF, lo, hi));
}

void uniformity()
{
  const auto a = sphereDirections(72, LightSet::Antipodal);
  const auto f = sphereDirections(72, LightSet::Fibonacci);
  const double na = minNeighbourDegrees(a), nf = minNeighbourDegrees(f);
  check(na > 18.0, fmt("antipodal-72 nearest-neighbour spacing %.1f deg > 18 (algorithm.md: 22.1-25.0)", na));
  check(nf > 18.0, fmt("Fibonacci-72 nearest-neighbour spacing %.1f deg > 18 (algorithm.md: 21.0-23.7)", nf));
  // The mean direction of a uniform set is close to zero.
  glm::dvec3 m(0.0);
  for (const auto& w : f)
  {
    m += w;
  }
  check(glm::length(m) / 72.0 < 0.02, fmt("Fibonacci-72 mean direction %.3g ~ 0", glm::length(m) / 72.0));
}

void discGeometry()
{
  const Box box{ glm::dvec3(-1, -2, -3), glm::dvec3(3, 2, 1) };
  const LightRig rig(12, LightSet::Antipodal, 1.001, box, glm::dmat3(1.0));
  check(std::abs(rig.boundingRadius() - 0.5 * std::sqrt(16.0 + 16.0 + 16.0)) < 1e-12, "R_radius is half the box diagonal");
  check(std::abs(rig.discRadius() - 1.001 * rig.boundingRadius()) < 1e-12, "disc radius = scale x R_radius");
  bool ok = true;
  for (const auto& l : rig.lights())
  {
    ok = ok && glm::length(l.position - (rig.center() + rig.boundingRadius() * l.omega)) < 1e-12;
    ok = ok && glm::length(l.direction + l.omega) < 1e-15;
    ok = ok && std::abs(glm::dot(l.u, l.omega)) < 1e-12 && std::abs(glm::dot(l.v, l.omega)) < 1e-12 &&
      std::abs(glm::dot(l.u, l.v)) < 1e-12 && std::abs(glm::length(l.u) - 1) < 1e-12;
  }
  check(ok, "P_j = R_center + R_radius omega_j, D_j = -omega_j, (u, v, omega) orthonormal (Eq 6)");
  // Every corner of the box is covered when the disc radius reaches R_radius.
  bool all = true;
  for (int j = 0; j < rig.count(); ++j)
    for (int q = 0; q < 8; ++q)
    {
      const glm::dvec3 p((q & 1) ? box.max.x : box.min.x, (q & 2) ? box.max.y : box.min.y, (q & 4) ? box.max.z : box.min.z);
      all = all && rig.covers(j, p);
    }
  check(all, "every box corner lies in every beam at radius scale 1.001");
  const LightRig small(12, LightSet::Antipodal, 0.5, box, glm::dmat3(1.0));
  // The corner lies at R from the centre, so beam j reaches it only within 30 degrees
  // of the corner's axis (rho = R sin(angle) <= R / 2).
  int missed = 0, expected = 0;
  const glm::dvec3 axis = glm::normalize(box.max - small.center());
  for (int j = 0; j < small.count(); ++j)
  {
    missed += small.covers(j, box.max) ? 0 : 1;
    const double c = std::abs(glm::dot(axis, small.light(j).omega));
    expected += std::sqrt(1.0 - c * c) > 0.5 + 1e-9 ? 1 : 0;
  }
  check(missed == expected && missed > 0,
    fmt("at radius scale 0.5, %d of 12 beams miss the box corner (expected %d)", missed, expected));
}

void badInput()
{
  expectInvalid([] { sphereDirections(0, LightSet::Antipodal); }, "[1, 4096]", "0 lights is refused, naming the range");
  expectInvalid([] { sphereDirections(4097, LightSet::Fibonacci); }, "4097", "4097 lights is refused, naming the value");
  expectInvalid([] { lightSetFromName("latlong"); }, "antipodal, fibonacci", "unknown light set names the known ones");
  const Box box{ glm::dvec3(0.0), glm::dvec3(1.0) };
  expectInvalid([&] { LightRig(6, LightSet::Antipodal, 0.0, box, glm::dmat3(1.0)); }, "disc radius scale", "radius scale 0 is refused");
}

// The sweep orders its slices along a light's dominant axis.
void dominantAxes()
{
  check(dominantAxis(glm::dvec3(0.1, -0.9, 0.3)) == 1 && dominantAxis(glm::dvec3(0.0, 0.0, -1.0)) == 2 &&
      dominantAxis(glm::dvec3(-0.8, 0.6, 0.0)) == 0 && dominantAxis(glm::dvec3(0.6, -0.6, 0.5)) == 0,
    "dominantAxis: the axis of the largest |component|, the first of equal ones");
  const FieldGrid g = FieldGrid::forVolume([] {
    static const float v = 0.0f;
    VolumeView view;
    view.data = &v;
    view.dims = { 1, 1, 1 };
    view.spacing = glm::dvec3(2.0);
    return view;
  }(), 1);
  check(std::abs(slabStep(g, glm::normalize(glm::dvec3(0.2, 0.3, -0.9))) - 2.0 / (0.9 / std::sqrt(0.94))) < 1e-12,
    "slabStep: h_a / |omega_a| along the dominant axis");
}
// worldToDataset: the identity leaves the set alone to the bit; another direction D
// gives directions that D takes back onto the world set.
void worldDirections()
{
  const auto world = sphereDirections(32, LightSet::Antipodal);
  const auto same = worldToDataset(world, glm::dmat3(1.0));
  check(same == world, "the identity direction leaves the directions bit-identical");
  const double c = std::cos(0.5), s = std::sin(0.5);
  const glm::dmat3 oblique = glm::dmat3(c, s, 0, -s, c, 0, 0, 0, 1) * glm::dmat3(-1, 0, 0, 0, 1, 0, 0, 0, 1);
  const auto data = worldToDataset(world, oblique);
  double worst = 0.0;
  for (std::size_t i = 0; i < world.size(); ++i)
  {
    worst = std::max(worst, glm::length(oblique * data[i] - world[i]));
  }
  check(worst < 1e-12, fmt("D x worldToDataset(w, D) = w for a mirrored rotation (worst %.2g)", worst));
}

// The same anatomy stored with its axes flipped or permuted (a signed permutation D) gets
// the same field: every cell of the re-ordered file's field holds the value of the cell
// at the same world position in the axial file's field. The phantom is asymmetric (a
// ball and an off-centre block) and anisotropic, so a rig fixed to the index axes, or a
// grid whose in-plane spacing followed the index axes, would show.
void fieldFollowsTheWorld()
{
  const glm::dvec3 spacing(0.9, 0.7, 1.3);
  Phantom axial(14, 18, 11, spacing);
  axial.fill([](const glm::dvec3& x)
    {
      const double r = glm::length(x - glm::dvec3(5.0, 6.0, 6.5));
      const bool block = x.x > 8.0 && x.x < 11.0 && x.y < 4.0 && x.z < 5.0;
      return block ? 1.0 : 0.5 * (1.0 - std::tanh((r - 3.5) / 1.0));
    });
  const TransferTable table = rampTable(0.6);
  const AmbientField base = computeAmbientField(axial.view, table, fieldParams(16, 1));
  // File axis a runs along world axis axes[a] with sign signs[a]; D's column a is that.
  const int cases[2][3] = { { 0, 1, 2 }, { 2, 0, 1 } };
  const double signs[2][3] = { { -1.0, 1.0, 1.0 }, { 1.0, -1.0, 1.0 } };
  for (int c = 0; c < 2; ++c)
  {
    const int* axes = cases[c];
    glm::dmat3 d(0.0);
    std::array<int, 3> n{};
    glm::dvec3 sp(0.0);
    for (int a = 0; a < 3; ++a)
    {
      d[a][axes[a]] = signs[c][a];
      n[a] = axial.view.dims[axes[a]];
      sp[a] = spacing[axes[a]];
    }
    Phantom file(n[0], n[1], n[2], sp);
    file.view.direction = d;
    auto worldIndex = [&](int i, int j, int k, const std::array<int, 3>& dims)
    {
      const int f[3] = { i, j, k };
      std::array<int, 3> w{};
      for (int a = 0; a < 3; ++a)
      {
        w[axes[a]] = signs[c][a] > 0 ? f[a] : dims[axes[a]] - 1 - f[a];
      }
      return w;
    };
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i)
        {
          const auto w = worldIndex(i, j, k, axial.view.dims);
          file.at(i, j, k) = axial.at(w[0], w[1], w[2]);
        }
    const AmbientField f = computeAmbientField(file.view, table, fieldParams(16, 1));
    const FieldGrid& g = f.grid();
    std::array<int, 3> baseDims = base.grid().dims;
    bool sameGrid = true;
    for (int a = 0; a < 3; ++a)
    {
      sameGrid = sameGrid && g.dims[a] == baseDims[axes[a]];
    }
    check(sameGrid, fmt("case %d: the field grid is the axial one's, re-ordered", c));
    if (!sameGrid)
    {
      continue;
    }
    double worst = 0.0, peak = 0.0;
    for (int k = 0; k < g.dims[2]; ++k)
      for (int j = 0; j < g.dims[1]; ++j)
        for (int i = 0; i < g.dims[0]; ++i)
        {
          const auto w = worldIndex(i, j, k, baseDims);
          const double b = base.at(w[0], w[1], w[2]);
          worst = std::max(worst, std::abs(f.at(i, j, k) - b));
          peak = std::max(peak, b);
        }
    check(peak > 0.3 && worst < 1e-4,
      fmt("case %d (%s): the re-ordered file's field equals the axial one's at every cell (worst %.2g of %.2f)", c,
        c == 0 ? "x flipped" : "permuted and flipped", worst, peak));
  }
}

// A direction matrix without an inverse is refused, naming it.
void singularDirection()
{
  Phantom p(4, 4, 4);
  p.view.direction = glm::dmat3(1, 0, 0, 1, 0, 0, 0, 0, 1);
  expectInvalid([&] { p.view.validate(); }, "direction matrix has determinant 0", "a singular direction is refused");
}
} // namespace

int main()
{
  return runTests("TestLightRig",
    { { "sizes and unit vectors", sizesAndUnitVectors }, { "determinism", deterministic },
      { "antipodal symmetry and the shadowless hemisphere property", antipodalSymmetry },
      { "uniformity", uniformity }, { "disc geometry (Eq 6)", discGeometry }, { "bad input", badInput },
      { "dominant axis", dominantAxes }, { "world directions", worldDirections },
      { "a re-ordered file gets the same field", fieldFollowsTheWorld },
      { "a singular direction is refused", singularDirection } });
}
