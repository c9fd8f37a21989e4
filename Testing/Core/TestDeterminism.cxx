// Results do not depend on the thread count (the sweep partitions rows, reflected rays
// splat in fixed point, the ray caster owns its pixels), nor on the run.

#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/FusionRayCaster.h"

#include <cstring>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
bool sameBits(const std::vector<float>& a, const std::vector<float>& b)
{
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

void fieldAcrossThreads()
{
  Phantom ball = ballPhantom(26, 8.0);
  const TransferTable t = rampTable(0.6);
  struct Case
  {
    const char* name;
    double f0, radius;
  };
  for (const Case& c : { Case{ "F0 = 0", 0.0, 1.001 }, Case{ "F0 = 0.04 (reflected rays)", 0.04, 1.001 },
         Case{ "disc radius 0.7 (rim)", 0.0, 0.7 } })
  {
    AmbientFieldParams p = fieldParams(72);
    p.f0 = c.f0;
    p.discRadiusScale = c.radius;
    p.threads = 1;
    const std::vector<float> one = computeAmbientField(ball.view, t, p).toFloat32();
    p.threads = 2;
    const std::vector<float> two = computeAmbientField(ball.view, t, p).toFloat32();
    p.threads = 3;
    const std::vector<float> three = computeAmbientField(ball.view, t, p).toFloat32();
    const std::vector<float> again = computeAmbientField(ball.view, t, p).toFloat32();
    check(sameBits(one, two) && sameBits(one, three), fmt("%s: the field is bit-identical with 1, 2 and 3 threads", c.name));
    check(sameBits(three, again), fmt("%s: and between runs", c.name));
  }
}

// With every reflection parameter at its extreme the ray budget is in force (it drops
// rays); what it keeps must not depend on the threads.
void budgetAcrossThreads()
{
  Phantom ball = ballPhantom(12, 4.0);
  AmbientFieldParams p = extremeReflectionParams(72);
  p.threads = 1;
  const AmbientField one = computeAmbientField(ball.view, rampTable(0.6), p);
  p.threads = 2;
  const AmbientField two = computeAmbientField(ball.view, rampTable(0.6), p);
  check(one.audit.budgetDroppedRays > 0 && sameBits(one.toFloat32(), two.toFloat32()) &&
      one.audit.reflectedRays == two.audit.reflectedRays &&
      one.audit.budgetDroppedRays == two.audit.budgetDroppedRays && one.audit.terminated == two.audit.terminated,
    fmt("F0 = 1, 4 generations, the budget dropping %llu rays: the field, the %llu rays traced and the audit are "
        "the same with 1 and 2 threads",
      static_cast<unsigned long long>(one.audit.budgetDroppedRays),
      static_cast<unsigned long long>(one.audit.reflectedRays)));
}

void renderAcrossThreads()
{
  Phantom ball = ballPhantom(24, 8.0);
  const TransferTable t = rampTable(0.6);
  const AmbientField f = computeAmbientField(ball.view, t, fieldParams(24));
  RenderParams rp;
  rp.width = rp.height = 40;
  const Camera cam = Camera::framing(ball.view.pointBox(), 35, 20);
  rp.threads = 1;
  const Image a = renderFusion(ball.view, t, &f, cam, rp);
  rp.threads = 2;
  const Image b = renderFusion(ball.view, t, &f, cam, rp);
  check(sameBits(a.rgba, b.rgba), "the CPU render is bit-identical with 1 and 2 threads");
}
} // namespace

int main()
{
  return runTests("TestDeterminism",
    { { "field", fieldAcrossThreads }, { "ray budget", budgetAcrossThreads }, { "render", renderAcrossThreads } });
}
