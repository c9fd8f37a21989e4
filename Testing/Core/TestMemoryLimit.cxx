// Shadowless core: the precompute's memory limit (MemoryLimitGiB). A volume whose field
// would not fit is refused before anything is allocated or a scalar is read, with a
// message that names the need, the limit and a remedy that really fits; the automatic
// limit is min(8 GiB, half the available memory).
#include "../ResidentMemory.h"
#include "Phantoms.h"
#include "TestHarness.h"

#include "shadowless/AmbientField.h"
#include "shadowless/Limits.h"

#include <cstdlib>
#include <string>

using namespace shadowless;
using namespace shadowless_test;

namespace
{
constexpr double GiB = 1024.0 * 1024.0 * 1024.0;

/// A view of the given size over one float: only the checks that run before any scalar
/// is read may see it (a read past the first would be out of bounds; ASan would say so).
VolumeView hugeView(int nx, int ny, int nz, const float* one)
{
  VolumeView v;
  v.data = one;
  v.type = ScalarType::Float32;
  v.dims = { nx, ny, nz };
  return v;
}

/// The message of the std::invalid_argument that fn throws, "" when it throws none.
template <typename F>
std::string messageOf(F&& fn)
{
  try
  {
    fn();
  }
  catch (const std::invalid_argument& e)
  {
    return e.what();
  }
  return "";
}

/// The number after `key` in `text`, -1 when absent.
double numberAfter(const std::string& text, const std::string& key)
{
  const std::size_t at = text.find(key);
  return at == std::string::npos ? -1.0 : std::atof(text.c_str() + at + key.size());
}

void hugeVolumeIsRefusedBeforeAllocating()
{
  const float one = 0.5f;
  const VolumeView v = hugeView(4096, 4096, 2048, &one);
  AmbientFieldParams p; // the automatic limit, at most 8 GiB
  const double before = ResidentMiB();
  const std::string msg = messageOf([&] { computeAmbientField(v, rampTable(0.5), p); });
  const double grown = ResidentMiB() - before;
  std::printf("        %s\n", msg.c_str());
  check(msg.find("4096x4096x2048 float32 needs") != std::string::npos &&
      msg.find("the memory limit is") != std::string::npos,
    "a 4096x4096x2048 float32 volume (128 GiB, never allocated) is refused by the memory limit");
  check(msg.find("raise MemoryLimitGiB to at least") != std::string::npos &&
      msg.find("lower FieldResolutionScale to 0.25") != std::string::npos,
    "the message says how to fit: no scale fits under 8 GiB, so it names the limit to set");
  check(grown < 64.0, fmt("nothing was allocated for it: resident memory grew %.1f MiB", grown));
}

void tooManyPointsIsRefusedExactly()
{
  const float one = 0.5f;
  const std::string msg = messageOf([&] { hugeView(4096, 4096, 2049, &one).validate(); });
  check(msg.find("34376515584 points; the limit is 34359738368 (2^35)") != std::string::npos,
    "4096x4096x2049 is over the 2^35-point bound, counted exactly: \"" + msg + "\"");
  check(messageOf([&] { hugeView(4096, 4096, 2048, &one).validate(); }).empty(),
    "4096x4096x2048 (exactly 2^35 points) is within it");
}

/// The limit is `limitBytes`: the message must contain `expect`, and each remedy it gives
/// ("lower FieldResolutionScale to S", "raise MemoryLimitGiB to at least X [and lower
/// FieldResolutionScale to S]", "or to Y as it is") must fit when followed.
void remediesFit(int nx, int ny, int nz, double limitBytes, const std::string& expect)
{
  const float one = 0.5f;
  const VolumeView v = hugeView(nx, ny, nz, &one);
  AmbientFieldParams p;
  p.memoryLimitBytes = limitBytes;
  const std::string msg = messageOf([&] { checkPrecomputeMemory(v, p); });
  check(msg.find(expect) != std::string::npos,
    fmt("%dx%dx%d under %.3g GiB: \"%s\"", nx, ny, nz, limitBytes / GiB, msg.c_str()));
  auto fits = [&](double gib, double scale)
  {
    AmbientFieldParams q = p;
    q.memoryLimitBytes = gib > 0.0 ? memoryLimitBytes(gib) : limitBytes;
    q.resolutionDivisor = static_cast<int>(1.0 / scale + 0.5);
    const bool ok = messageOf([&] { checkPrecomputeMemory(v, q); }).empty();
    check(ok, fmt("  followed: MemoryLimitGiB %g at FieldResolutionScale %g fits", gib, scale));
  };
  const double scale = 1.0 / p.resolutionDivisor;
  const double raise = numberAfter(msg, "raise MemoryLimitGiB to at least ");
  const double lowerFirst = numberAfter(msg, "To fit, lower FieldResolutionScale to ");
  const double lowerWith = numberAfter(msg, " and lower FieldResolutionScale to ");
  if (lowerFirst > 0.0)
  {
    fits(0.0, lowerFirst);
    fits(raise, scale);
  }
  else if (lowerWith > 0.0)
  {
    fits(raise, lowerWith);
    fits(numberAfter(msg, ", or to "), scale);
  }
  else
  {
    fits(raise, scale);
  }
}

void remediesAreTrue()
{
  // 1024^3 at scale 0.5: 512^3 cells need about 2.9 GiB, 0.25 about 0.37 GiB.
  remediesFit(1024, 1024, 1024, 1.0 * GiB, "lower FieldResolutionScale to 0.25");
  // Under every scale: only a higher limit helps.
  remediesFit(1024, 1024, 1024, 0.1 * GiB, "raise MemoryLimitGiB to at least");
  // Tiny volume, tiny limit (the case of TestExtremes).
  remediesFit(16, 16, 16, 1024.0, "raise MemoryLimitGiB to at least 0.01");
}

void automaticLimit()
{
  const double available = availableMemoryBytes();
  const double automatic = automaticMemoryLimitBytes();
  std::printf("        available %.2f GiB, automatic limit %.2f GiB\n", available / GiB, automatic / GiB);
  const double cap = limits::MemoryLimitGiBAutomaticMax * GiB;
  const double expected = available < 0.0 ? cap : std::min(cap, limits::MemoryLimitAvailableFraction * available);
  check(automatic > 0.0 && automatic <= cap && std::abs(automatic - expected) <= 0.05 * expected,
    "the automatic limit is min(8 GiB, half the available memory)");
  check(memoryLimitBytes(2.5) == 2.5 * GiB, "MemoryLimitGiB 2.5 is 2.5 GiB");
  check(std::abs(memoryLimitBytes(0.0) - automatic) <= 0.05 * automatic &&
      std::abs(AmbientFieldParams{}.memoryLimitBytes - automatic) <= 0.05 * automatic,
    "MemoryLimitGiB 0 and the params' default are the automatic limit");
  const ParameterSpec& s = parameterSpec("MemoryLimitGiB");
  check(s.min == 0.0 && s.defaultValue == 0.0 && !s.invalidatesField,
    "the parameter table: 0 (automatic) by default, and no field input");
}
} // namespace

int main()
{
  return runTests("TestMemoryLimit",
    { { "a huge volume is refused before allocating", hugeVolumeIsRefusedBeforeAllocating },
      { "the point bound is exact", tooManyPointsIsRefusedExactly },
      { "the message's remedies fit", remediesAreTrue },
      { "the automatic limit", automaticLimit } });
}
