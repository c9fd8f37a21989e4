// The reflection pass is bounded (docs/core.md, "Ray budget"): each generation of a
// group's reflected rays holds at most reflectedRayBudget rays, the weakest terminated
// so that energy still closes; the budget fits the memory limit and the estimate
// includes it, so a limit without room for the least budget refuses; and cancellation
// is honoured between waves of rays.

#include "Phantoms.h"
#include "TestHarness.h"

#include "SweepInternal.h"

#include <chrono>
#include <cmath>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
std::vector<detail::ReflectedRay> concatenated(const detail::RayParts& parts)
{
  std::vector<detail::ReflectedRay> all;
  for (const auto& part : parts)
  {
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

detail::ReflectedRay ray(double flux, int light = 0)
{
  detail::ReflectedRay r{ glm::dvec3(0.0), glm::dvec3(0.0, 0.0, 1.0), flux, 1 };
  r.light = light;
  return r;
}

void budgetRule()
{
  detail::RayBudget b(1.0, 8);
  double offered = 0.0;
  for (int i = 0; i < 20; ++i)
  {
    const double flux = 1.0 + 0.25 * i; // 1 ... 5.75
    offered += flux;
    b.add(ray(flux));
  }
  b.add(ray(0.5)); // below the threshold: terminated at once
  offered += 0.5;
  const std::vector<detail::ReflectedRay> kept = concatenated(b.take());
  double keptFlux = 0.0;
  bool ordered = true, aboveThreshold = true;
  for (std::size_t i = 0; i < kept.size(); ++i)
  {
    keptFlux += kept[i].flux;
    ordered = ordered && (i == 0 || kept[i].flux > kept[i - 1].flux);
    aboveThreshold = aboveThreshold && kept[i].flux >= b.threshold();
  }
  check(kept.size() <= 8 && b.threshold() > 1.0 && ordered && aboveThreshold,
    fmt("20 rays into a budget of 8: %zu kept, in arrival order, all at or above the raised threshold %g",
      kept.size(), b.threshold()));
  check(std::abs(keptFlux + b.terminated() - offered) <= 1e-12 * offered,
    fmt("kept %g + terminated %g = offered %g", keptFlux, b.terminated(), offered));

  detail::RayBudget group(1.0, 100, 3), block(1.0, 100);
  for (int i = 0; i < 6; ++i)
  {
    block.add(ray(2.0 + i, 2 - i % 3));
  }
  group.absorb(block);
  const std::vector<detail::ReflectedRay> parts = concatenated(group.take());
  bool byLight = parts.size() == 6;
  for (std::size_t i = 1; byLight && i < parts.size(); ++i)
  {
    byLight = parts[i].light > parts[i - 1].light ||
      (parts[i].light == parts[i - 1].light && parts[i].flux > parts[i - 1].flux);
  }
  check(byLight && block.size() == 0, "absorbed rays go to their light's part, each in arrival order");
}

// The explosive case: a soft ball (every cell an interface) with every reflection
// parameter at its extreme; without the budget a 12^3 grid traced 13.5 million rays.
void extremeCaseIsBounded()
{
  Phantom ball = ballPhantom(12, 4.0);
  const AmbientField f = computeAmbientField(ball.view, rampTable(0.6), extremeReflectionParams(72));
  const std::size_t budget = detail::reflectedRayBudget(f.grid(), extremeReflectionParams(72));
  const std::uint64_t most = 6ull * limits::ReflectionGenerationsMax * budget; // 6 groups
  bool finite = true;
  for (float v : f.toFloat32())
  {
    finite = finite && std::isfinite(v);
  }
  check(f.audit.reflectedRays <= most && f.audit.budgetDroppedRays > 0,
    fmt("F0 = 1, epsilon 1e-6, 4 generations, 72 lights: %llu rays traced, at most 6 groups x 4 x %zu; "
        "%llu dropped by the budget",
      static_cast<unsigned long long>(f.audit.reflectedRays), budget,
      static_cast<unsigned long long>(f.audit.budgetDroppedRays)));
  check(finite && f.audit.relativeClosureError() < 1e-6,
    fmt("and the field is finite, the audit closes (%.1e) with %.3g of %.3g emitted terminated",
      f.audit.relativeClosureError(), f.audit.terminated, f.audit.emitted));
}

void defaultsAreUntouched()
{
  Phantom ball = ballPhantom(24, 8.0);
  AmbientFieldParams p = fieldParams(72);
  p.f0 = 0.04;
  p.energyAudit = true;
  const AmbientField f = computeAmbientField(ball.view, rampTable(0.6), p);
  check(f.audit.reflectedRays > 0 && f.audit.budgetDroppedRays == 0,
    fmt("F0 = 0.04 with the other defaults: %llu rays, none dropped by the budget",
      static_cast<unsigned long long>(f.audit.reflectedRays)));
}

void memoryLimitCountsTheRays()
{
  Phantom ball = ballPhantom(16, 5.0);
  AmbientFieldParams p = extremeReflectionParams(12);
  p.memoryLimitBytes = 0.01 * 1024.0 * 1024.0 * 1024.0;
  const AmbientFieldParams noReflection = [&] { AmbientFieldParams q = p; q.f0 = 0.0; return q; }();
  check(estimatePrecomputeBytes(ball.view, noReflection) < p.memoryLimitBytes &&
      estimatePrecomputeBytes(ball.view, p) > p.memoryLimitBytes,
    fmt("16^3: %.2f MiB without reflections, %.2f MiB with the rays, limit %.2f MiB",
      estimatePrecomputeBytes(ball.view, noReflection) / 1048576.0, estimatePrecomputeBytes(ball.view, p) / 1048576.0,
      p.memoryLimitBytes / 1048576.0));
  expectInvalid([&] { computeAmbientField(ball.view, rampTable(0.6), p); }, "or set F0 to 0 (its reflected rays take",
    "a limit the rays do not fit in: an error naming their memory and the remedy");
}

void budgetFitsTheLimit()
{
  Phantom ball = ballPhantom(48, 16.0);
  AmbientFieldParams p = extremeReflectionParams(72);
  p.threads = 1; // no per-thread fluence grids: the rest of the precompute does not depend on the limit
  const FieldGrid g = FieldGrid::forVolume(ball.view, 1);
  const std::size_t roomy = detail::reflectedRayBudget(g, p);
  p.memoryLimitBytes = detail::fieldWorkingBytes(g, p) + detail::reflectedRayBytes(80000, p.reflectionGenerations);
  const std::size_t tight = detail::reflectedRayBudget(g, p);
  check(roomy == g.cellCount() && tight == 80000 && estimatePrecomputeBytes(ball.view, p) <= p.memoryLimitBytes,
    fmt("48^3: one ray per cell (%zu) under the default limit; %zu under a limit with room for 80000, "
        "and the estimate stays within it",
      roomy, tight));
  p.memoryLimitBytes = detail::fieldWorkingBytes(g, p) + detail::reflectedRayBytes(1 << 16, p.reflectionGenerations) - 1;
  check(detail::reflectedRayBudget(g, p) == (1u << 16) && estimatePrecomputeBytes(ball.view, p) > p.memoryLimitBytes,
    "never below 2^16 rays: under a limit without room for them the estimate exceeds the limit (so the precompute refuses)");
}

void cancelDuringReflections()
{
  Phantom ball = ballPhantom(12, 4.0);
  AmbientFieldParams p = extremeReflectionParams(72);
  // The sweep reports a larger fraction at every step; the reflection pass repeats the
  // fraction it started at. Cancel at the first repeat, and count what follows.
  double last = -1.0;
  int repeats = 0, callsAfterCancel = 0;
  bool cancelRequested = false;
  std::chrono::steady_clock::time_point requested;
  p.progress = [&](double f)
  {
    if (cancelRequested)
    {
      ++callsAfterCancel;
      return false;
    }
    if (f == last)
    {
      ++repeats;
      cancelRequested = true;
      requested = std::chrono::steady_clock::now();
      return false;
    }
    last = f;
    return true;
  };
  bool cancelled = false;
  try
  {
    computeAmbientField(ball.view, rampTable(0.6), p);
  }
  catch (const Cancelled&)
  {
    cancelled = true;
  }
  const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - requested).count();
  check(cancelled && repeats == 1 && last < 1.0 && callsAfterCancel == 0,
    fmt("cancel during the first reflection pass (at %.3f of the sweep): shadowless::Cancelled after %.3f s, "
        "no progress report after it",
      last, latency));
}
} // namespace

int main()
{
  return runTests("TestReflectionBudget",
    { { "the budget rule", budgetRule }, { "the extreme case is bounded", extremeCaseIsBounded },
      { "the defaults are untouched", defaultsAreUntouched },
      { "the memory estimate counts the rays", memoryLimitCountsTheRays },
      { "the budget fits the memory limit", budgetFitsTheLimit },
      { "cancellation during the reflection pass", cancelDuringReflections } });
}
