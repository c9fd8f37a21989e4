// Convergence and symmetry of the field with the light set (algorithm.md section 5,
// checks 3, 5 and 9): error against a many-light reference, invariance under the 48
// lattice symmetries of the cube, and the shadowless slab at several orientations.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/AmbientField.h"

#include <algorithm>
#include <array>
#include <cmath>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
std::vector<float> field(const Phantom& p, const TransferTable& t, int lights, LightSet set = LightSet::Antipodal)
{
  AmbientFieldParams params = fieldParams(lights);
  params.lightSet = set;
  return computeAmbientField(p.view, t, params).toFloat32();
}

void convergence()
{
  Phantom ball = ballPhantom(32, 10.0, 1.5);
  struct Case
  {
    const char* name;
    TransferTable table;
    int reference;
    double at72, at512;
  };
  const Case cases[] = { { "soft", rampTable(0.5), 2048, 0.01, 0.001 }, { "opaque", stepTable(0.5, 1.0), 2048, 0.02, 0.002 } };
  for (const Case& c : cases)
  {
    const std::vector<float> ref = field(ball, c.table, c.reference);
    double last = 1e30;
    bool monotone = true;
    std::string row;
    double e72 = 0, e512 = 0;
    for (int n : { 6, 12, 24, 72, 162, 512 })
    {
      const double e = relativeL2(field(ball, c.table, n), ref, [&](std::size_t i) { return ref[i] > 0.0f; });
      row += fmt(" %d:%.3f%%", n, 100 * e);
      monotone = monotone && e < last;
      last = e;
      e72 = n == 72 ? e : e72;
      e512 = n == 512 ? e : e512;
    }
    std::printf("        %s ball, relative L2 vs %d lights:%s\n", c.name, c.reference, row.c_str());
    check(monotone, fmt("%s: the error falls monotonically from 6 to 512 lights", c.name));
    check(e72 <= c.at72, fmt("%s: %.3f%% at 72 lights <= %.1f%%", c.name, 100 * e72, 100 * c.at72));
    check(e512 <= c.at512, fmt("%s: %.3f%% at 512 lights <= %.2f%%", c.name, 100 * e512, 100 * c.at512));
  }
}

// The 48 symmetries of the cube: axis permutations times sign flips.
double worstSymmetryViolation(const std::vector<float>& v, int n)
{
  const int perms[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 }, { 1, 2, 0 }, { 2, 0, 1 }, { 2, 1, 0 } };
  double worst = 0.0;
  std::vector<float> w(v.size());
  for (const auto& p : perms)
    for (int flips = 0; flips < 8; ++flips)
    {
      for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i)
          {
            const int src[3] = { i, j, k };
            int dst[3];
            for (int a = 0; a < 3; ++a)
            {
              const int s = src[p[a]];
              dst[a] = (flips >> a) & 1 ? n - 1 - s : s;
            }
            w[(static_cast<std::size_t>(dst[2]) * n + dst[1]) * n + dst[0]] = v[(static_cast<std::size_t>(k) * n + j) * n + i];
          }
      worst = std::max(worst, relativeL2(w, v, [&](std::size_t i) { return v[i] > 0.0f; }));
    }
  return worst;
}

void latticeSymmetry()
{
  const int n = 32;
  Phantom ball = ballPhantom(n, 10.0, 1.0);
  const TransferTable t = stepTable(0.5, 0.3);
  const double e12 = worstSymmetryViolation(field(ball, t, 12), n);
  const double e72 = worstSymmetryViolation(field(ball, t, 72), n);
  const double e72f = worstSymmetryViolation(field(ball, t, 72, LightSet::Fibonacci), n);
  const double e512 = worstSymmetryViolation(field(ball, t, 512), n);
  std::printf("        worst relative L2 over the 48 symmetries: 12: %.2f%%, 72: %.2f%% (Fibonacci %.2f%%), 512: %.3f%%\n",
    100 * e12, 100 * e72, 100 * e72f, 100 * e512);
  check(e72 < 0.01, fmt("72 antipodal lights: %.2f%% < 1%% (algorithm.md: 0.2-0.3%%)", 100 * e72));
  check(e512 < 0.003, fmt("512 lights: %.3f%% < 0.3%%", 100 * e512));
  check(e12 > e72 && e72 > e512, "the violation shrinks as lights are added");
}

// Mean field over the exposed face of an opaque slab through the box centre.
double slabFaceMean(const glm::dvec3& normal, int lights, LightSet set)
{
  const int n = 40;
  Phantom p(n, n, n);
  const glm::dvec3 c(0.5 * (n - 1));
  const glm::dvec3 nn = glm::normalize(normal);
  p.fill([&](const glm::dvec3& x) { return 0.5 * (1.0 - std::tanh((std::abs(glm::dot(x - c, nn)) - 3.0) / 0.7)); });
  const TransferTable t = stepTable(0.5, 1.0);
  AmbientFieldParams params = fieldParams(lights);
  params.lightSet = set;
  const AmbientField f = computeAmbientField(p.view, t, params);
  const ClassifiedMedium m = classifyMedium(p.view, t, f.grid(), 1, 0);
  double sum = 0.0;
  int count = 0;
  for (int k = 1; k < n - 1; ++k)
    for (int j = 1; j < n - 1; ++j)
      for (int i = 1; i < n - 1; ++i)
      {
        const std::size_t idx = f.index(i, j, k);
        const glm::dvec3 x = f.grid().cellCenter(i, j, k);
        const glm::dvec3 r = (x - c) - glm::dot(x - c, nn) * nn;
        if (!m.mask[idx] || glm::length(r) > 10.0)
          continue; // central part of the face only: away from where the slab meets the box
        const bool exposed = !m.mask[f.index(i - 1, j, k)] || !m.mask[f.index(i + 1, j, k)] ||
          !m.mask[f.index(i, j - 1, k)] || !m.mask[f.index(i, j + 1, k)] || !m.mask[f.index(i, j, k - 1)] ||
          !m.mask[f.index(i, j, k + 1)];
        if (exposed)
        {
          sum += f.at(idx);
          ++count;
        }
      }
  return count ? sum / count : 0.0;
}

void shadowlessSlab()
{
  const glm::dvec3 normals[] = { { 0, 0, 1 }, { 1, 1, 0 }, { 1, 1, 1 }, { 0.3, 0.5, 0.81 }, { 0.9, 0.1, 0.42 } };
  double worstA = 0.0, worstF = 0.0;
  for (const auto& nrm : normals)
  {
    const double ref = slabFaceMean(nrm, 512, LightSet::Antipodal);
    const double a = slabFaceMean(nrm, 72, LightSet::Antipodal);
    const double f = slabFaceMean(nrm, 72, LightSet::Fibonacci);
    std::printf("        normal (%.2f %.2f %.2f): face mean 512 %.4f, antipodal-72 %.4f (%+.2f%%), Fibonacci-72 %.4f (%+.2f%%)\n",
      nrm.x, nrm.y, nrm.z, ref, a, 100 * (a / ref - 1), f, 100 * (f / ref - 1));
    worstA = std::max(worstA, std::abs(a / ref - 1));
    worstF = std::max(worstF, std::abs(f / ref - 1));
  }
  check(worstA < 0.01, fmt("antipodal-72 face mean within 1%% of 512 lights at every orientation (worst %.2f%%)", 100 * worstA));
  check(worstF < 0.04, fmt("Fibonacci-72 within 4%% (worst %.2f%%; algorithm.md: up to ~3%%)", 100 * worstF));
}
} // namespace

int main()
{
  return runTests("TestFieldConvergence",
    { { "convergence with the number of lights", convergence }, { "lattice symmetry", latticeSymmetry },
      { "shadowless slab", shadowlessSlab } });
}
