// FuzzCore: a seeded random driver over the core API (docs/reliability.md, "Fuzzing").
//
//   FuzzCore [--seed S] [--cases N] [--seconds T] [--profile ci|full] [--case K] [--verbose]
//
// Runs cases 0 .. N-1 of seed S (stopping early once T seconds have passed, when T > 0),
// checks the invariants of each (checkCase) and ends with the line
// "fuzz: N cases, M failures"; exits 1 when M > 0. Every failure prints the case, what
// failed and the command that replays it alone (--case K). A crash or a case that runs
// past CaseTimeoutSeconds prints the same before the process dies.
// Defaults come from SHADOWLESS_FUZZ_SEED, SHADOWLESS_FUZZ_CASES, SHADOWLESS_FUZZ_SECONDS
// and SHADOWLESS_FUZZ_PROFILE when set (scripts/sanitize.sh), else seed 1, 10,000 cases,
// no time limit, profile ci.

#include "FuzzCase.h"

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/common_interface_defs.h>
#endif

using namespace shadowless;
using namespace shadowless_fuzz;

#if defined(__SANITIZE_ADDRESS__)
// UBSan ends a report with exit(), which skips the death callback; abort() reaches the
// SIGABRT handler, which prints the case's replay line. (The sanitizer tree builds ASan and
// UBSan together; GCC defines no macro for UBSan alone.)
extern "C" const char* __ubsan_default_options()
{
  return "abort_on_error=1:print_stacktrace=1";
}
#endif

namespace
{
constexpr unsigned CaseTimeoutSeconds = 120;

// Energy closure of the sweep's audit, as TestFieldPhysics requires of a 32^3 ball; the
// worst of 10,000 CI cases (seed 1) is 8e-7 (docs/reliability.md, "Fuzzing").
constexpr double ClosureTolerance = 1e-5;

struct Options
{
  std::uint64_t seed = 1;
  long cases = 10000;
  double seconds = 0.0;
  const Profile* profile = &ciProfile();
  long only = -1;
  bool verbose = false;
};

// ---- failure reporting, also from a signal handler --------------------------------

char CrashReport[512]; // the current case's replay line, written before it runs
long CasesDone = 0, FailuresSoFar = 0;
double WorstClosure = 0.0; // the largest energy closure error seen, for the summary
long WorstClosureCase = -1;

void writeAll(const char* s)
{
  std::size_t n = std::strlen(s);
  while (n > 0)
  {
    const ssize_t w = write(STDERR_FILENO, s, n);
    if (w <= 0)
    {
      return;
    }
    s += w;
    n -= static_cast<std::size_t>(w);
  }
}

void writeNumber(long v)
{
  char buf[24];
  int i = sizeof(buf) - 1;
  buf[i] = '\0';
  do
  {
    buf[--i] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v > 0 && i > 0);
  writeAll(buf + i);
}

// Async-signal-safe: the case's replay line and the summary, counting it as failed.
void reportDeath(const char* why)
{
  writeAll("\nFuzzCore: ");
  writeAll(why);
  writeAll(" in ");
  writeAll(CrashReport);
  writeAll("fuzz: ");
  writeNumber(CasesDone + 1);
  writeAll(" cases, ");
  writeNumber(FailuresSoFar + 1);
  writeAll(" failures\n");
}

const char* signalName(int sig)
{
  switch (sig)
  {
    case SIGSEGV:
      return "segmentation fault";
    case SIGBUS:
      return "bus error";
    case SIGFPE:
      return "floating-point exception";
    case SIGILL:
      return "illegal instruction";
    case SIGABRT:
      return "abort";
    default:
      return "a case ran past the time limit (hang?)";
  }
}

void onSignal(int sig)
{
  reportDeath(signalName(sig));
  std::signal(sig, SIG_DFL);
  std::raise(sig == SIGALRM ? SIGABRT : sig);
}

void installCrashReporting()
{
#if defined(__SANITIZE_ADDRESS__)
  // ASan handles the faults itself, prints its report and then calls this; UBSan reports
  // end in abort() (__ubsan_default_options below), caught as SIGABRT.
  __sanitizer_set_death_callback([] { reportDeath("sanitizer error"); });
  const int signals[] = { SIGABRT, SIGALRM };
#else
  const int signals[] = { SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGALRM };
#endif
  for (int sig : signals)
  {
    std::signal(sig, onSignal);
  }
}

std::string replayCommand(const FuzzCase& c, const Options& o)
{
  std::string cmd = "FuzzCore --seed " + std::to_string(c.seed) + " --case " + std::to_string(c.index);
  if (o.profile != &ciProfile())
  {
    cmd += std::string(" --profile ") + o.profile->name;
  }
  return cmd;
}

// ---- the invariants ---------------------------------------------------------------

struct Verdict
{
  std::vector<std::string> failures;
  void expect(bool ok, const std::string& what)
  {
    if (!ok)
    {
      this->failures.push_back(what);
    }
  }
};

std::string num(double v)
{
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

bool sameBits(const AmbientField& a, const AmbientField& b)
{
  return a.precision() == b.precision() && a.float32Data() == b.float32Data() && a.float16Data() == b.float16Data();
}

// Finite, >= 0, 0 exactly where the classified opacity is 0, and at F0 = 0 at most 1
// (the incident light of Eq 11 is a mean of transmittances, AmbientField.h).
void checkFieldValues(const FuzzCase& c, const TransferTable& table, const AmbientField& f, Verdict& v)
{
  // Classified on the whole grid (the field may be its crop, FieldCrop.h): a crop grid's
  // own origin rounds its sub-sample positions differently, which flips cells of
  // degenerate tables (a one-point range) and is not what the field promises.
  const FieldGrid& whole = f.wholeGrid;
  const ClassifiedMedium medium = classifyMedium(c.volume.view, table, whole, c.field.resolutionDivisor, 1);
  std::array<int, 3> offset{};
  for (int a = 0; a < 3; ++a)
  {
    offset[a] = static_cast<int>(std::lround((f.grid().origin[a] - whole.origin[a]) / whole.spacing[a]));
  }
  const std::vector<float> values = f.toFloat32();
  const std::array<int, 3> d = f.grid().dims;
  std::size_t bad = 0, unmasked = 0, above = 0;
  float vmax = 0.0f;
  for (std::size_t i = 0; i < values.size(); ++i)
  {
    const int x = static_cast<int>(i % d[0]) + offset[0], y = static_cast<int>(i / d[0] % d[1]) + offset[1],
              z = static_cast<int>(i / d[0] / d[1]) + offset[2];
    const std::size_t w = (static_cast<std::size_t>(z) * whole.dims[1] + y) * whole.dims[0] + x;
    const float value = values[i];
    bad += !(std::isfinite(value) && value >= 0.0f);
    unmasked += !medium.mask[w] && value != 0.0f;
    above += c.field.f0 == 0.0 && value > 1.0f;
    vmax = std::isfinite(value) && value > vmax ? value : vmax;
  }
  v.expect(bad == 0, "field: " + std::to_string(bad) + " values NaN, Inf or negative");
  v.expect(unmasked == 0, "field: " + std::to_string(unmasked) + " non-zero values where the opacity is 0");
  v.expect(above == 0, "field: " + std::to_string(above) + " values above 1 at F0 = 0 (max " + num(vmax) + ")");
}

// With F0 > 0 the reflected fluence adds to the incident light, so V may exceed 1; it is
// bounded by the audit instead (algorithm.md 5.2): every cell is at least its F0 = 0
// value, and the reflected share integrated over the grid is at most the flux that can be
// reflected (generations x emitted) carried across the grid's diagonal (plus one step),
// shared by the N lights. Rounding: half an ulp of the stored value per cell.
void checkReflectedShare(const FuzzCase& c, const AmbientField& withF0, const AmbientField& without, Verdict& v)
{
  const FieldGrid& g = withF0.grid();
  const std::vector<float> a = withF0.toFloat32(), b = without.toFloat32();
  const double cellVolume = g.spacing.x * g.spacing.y * g.spacing.z;
  const double ulp = c.field.precision == FieldPrecision::Float16 ? 0x1p-11 : 0x1p-23;
  const double h = std::min({ g.spacing.x, g.spacing.y, g.spacing.z });
  std::size_t below = 0;
  double share = 0.0, rounding = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    below += a[i] < b[i];
    share += (static_cast<double>(a[i]) - b[i]) * cellVolume;
    rounding += (ulp * a[i] + 1e-6) * cellVolume;
  }
  const double bound = c.field.reflectionGenerations * withF0.audit.emitted *
    (2.0 * g.box().radius() + h) / withF0.lights;
  v.expect(below == 0, "reflection: " + std::to_string(below) + " cells darker than with F0 = 0");
  v.expect(share <= bound * (1.0 + 1e-6) + rounding,
    "reflection: reflected share " + num(share) + " exceeds its bound " + num(bound));
}

void checkRender(const FuzzCase& c, const TransferTable& table, const AmbientField& field, Verdict& v)
{
  RenderParams r = c.render;
  r.threads = 1;
  const Image one = renderFusion(c.volume.view, table, &field, c.camera, r);
  r.threads = 2;
  const Image two = renderFusion(c.volume.view, table, &field, c.camera, r);
  std::size_t bad = 0;
  for (float x : one.rgba)
  {
    bad += !(std::isfinite(x) && x >= 0.0f && x <= 1.0f);
  }
  v.expect(bad == 0, "render: " + std::to_string(bad) + " channel values NaN, Inf or outside [0, 1]");
  v.expect(one.rgba == two.rgba, "render: the image differs between 1 and 2 threads");
}

void checkClosure(const FuzzCase& c, const EnergyAudit& audit, Verdict& v)
{
  const double closure = audit.relativeClosureError();
  if (closure > WorstClosure)
  {
    WorstClosure = closure;
    WorstClosureCase = c.index;
  }
  v.expect(closure <= ClosureTolerance, "audit: energy closure error " + num(closure) + " above " +
    num(ClosureTolerance) + " (emitted " + num(audit.emitted) + ", accounted " + num(audit.accounted()) + ")");
}

void checkCase(const FuzzCase& c, Verdict& v)
{
  const TransferTable table(c.tf, c.tableRange[0], c.tableRange[1], c.tableWidth);
  AmbientFieldParams p = c.field;
  p.threads = 1;
  const AmbientField one = computeAmbientField(c.volume.view, table, p);
  checkFieldValues(c, table, one, v);
  checkClosure(c, one.audit, v);
  // The audit is serial bookkeeping beside the sweep (and most of a small case's time):
  // the second run leaves it off, which also checks that it does not change the field.
  p.threads = 2;
  p.energyAudit = false;
  v.expect(sameBits(one, computeAmbientField(c.volume.view, table, p)),
    "threads: the field differs between 1 and 2 threads (the second run without the audit)");
  if (p.f0 > 0.0)
  {
    // Cell by cell on one grid: the whole one (a crop with F0 > 0 is aligned to the
    // tracer's blocks, one with F0 = 0 is not; TestFieldCrop compares crops with it).
    p.threads = 1;
    p.crop = false;
    p.energyAudit = true; // the bound on the reflected share is the audit's
    const AmbientField withF0 = computeAmbientField(c.volume.view, table, p);
    p.f0 = 0.0;
    checkReflectedShare(c, withF0, computeAmbientField(c.volume.view, table, p), v);
  }
  checkRender(c, table, one, v);
}

// Runs one case; prints and returns its failures.
long runCase(std::uint64_t seed, long index, const Options& o)
{
  const FuzzCase c = generateCase(seed, index, *o.profile);
  const std::string replay = replayCommand(c, o);
  std::snprintf(CrashReport, sizeof(CrashReport), "seed %llu case %ld\nreplay: %s\n",
    static_cast<unsigned long long>(seed), index, replay.c_str());
  if (o.verbose)
  {
    std::printf("case %ld: %s\n", index, c.describe().c_str());
    std::fflush(stdout);
  }
  Verdict v;
  alarm(CaseTimeoutSeconds);
  try
  {
    checkCase(c, v);
  }
  catch (const std::exception& e)
  {
    v.failures.push_back(std::string("unexpected exception: ") + e.what());
  }
  alarm(0);
  for (const std::string& f : v.failures)
  {
    std::printf("FAIL seed %llu case %ld: %s\n", static_cast<unsigned long long>(seed), index, f.c_str());
  }
  if (!v.failures.empty())
  {
    std::printf("  case: %s\n  replay: %s\n", c.describe().c_str(), replay.c_str());
  }
  std::fflush(stdout);
  return static_cast<long>(v.failures.size());
}

// ---- the command line ---------------------------------------------------------------

[[noreturn]] void usage(const char* why)
{
  std::fprintf(stderr,
    "FuzzCore: %s\nusage: FuzzCore [--seed S] [--cases N] [--seconds T] [--profile ci|full] [--case K] "
    "[--verbose]\n",
    why);
  std::exit(2);
}

const Profile* profileNamed(const std::string& name)
{
  if (name == "ci")
  {
    return &ciProfile();
  }
  if (name == "full")
  {
    return &fullProfile();
  }
  usage(("unknown profile '" + name + "'; known: ci, full").c_str());
}

double number(const char* text, const char* what)
{
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(v >= 0.0))
  {
    usage((std::string(what) + " '" + text + "' is not a non-negative number").c_str());
  }
  return v;
}

std::uint64_t seedNumber(const char* text, const char* what)
{
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (end == text || *end != '\0' || text[0] == '-')
  {
    usage((std::string(what) + " '" + text + "' is not a seed (a non-negative integer)").c_str());
  }
  return static_cast<std::uint64_t>(v);
}

Options parseOptions(int argc, char** argv)
{
  Options o;
  auto env = [](const char* name) { return std::getenv(name); };
  if (const char* s = env("SHADOWLESS_FUZZ_SEED"))
    o.seed = seedNumber(s, "SHADOWLESS_FUZZ_SEED");
  if (const char* s = env("SHADOWLESS_FUZZ_CASES"))
    o.cases = static_cast<long>(number(s, "SHADOWLESS_FUZZ_CASES"));
  if (const char* s = env("SHADOWLESS_FUZZ_SECONDS"))
    o.seconds = number(s, "SHADOWLESS_FUZZ_SECONDS");
  if (const char* s = env("SHADOWLESS_FUZZ_PROFILE"))
    o.profile = profileNamed(s);
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--verbose")
    {
      o.verbose = true;
      continue;
    }
    if (i + 1 >= argc)
    {
      usage(("missing value after " + a).c_str());
    }
    const char* value = argv[++i];
    if (a == "--seed")
      o.seed = seedNumber(value, "--seed");
    else if (a == "--cases")
      o.cases = static_cast<long>(number(value, "--cases"));
    else if (a == "--seconds")
      o.seconds = number(value, "--seconds");
    else if (a == "--profile")
      o.profile = profileNamed(value);
    else if (a == "--case")
      o.only = static_cast<long>(number(value, "--case"));
    else
      usage(("unknown argument " + a).c_str());
  }
  o.verbose = o.verbose || o.only >= 0; // a replay describes its case
  return o;
}
} // namespace

int main(int argc, char** argv)
{
  const Options o = parseOptions(argc, argv);
  installCrashReporting();
  const auto start = std::chrono::steady_clock::now();
  const long first = o.only >= 0 ? o.only : 0;
  const long last = o.only >= 0 ? o.only + 1 : o.cases;
  for (long i = first; i < last; ++i)
  {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (o.seconds > 0.0 && elapsed > o.seconds)
    {
      std::printf("FuzzCore: stopping after %.0f s (--seconds %g)\n", elapsed, o.seconds);
      break;
    }
    FailuresSoFar += runCase(o.seed, i, o) > 0 ? 1 : 0;
    ++CasesDone;
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("FuzzCore: seed %llu, profile %s, %.1f s, %.1f cases/s; worst energy closure error %.2e (case %ld)\n",
    static_cast<unsigned long long>(o.seed), o.profile->name, elapsed, CasesDone / std::max(elapsed, 1e-9),
    WorstClosure, WorstClosureCase);
  std::printf("fuzz: %ld cases, %ld failures\n", CasesDone, FailuresSoFar);
  return FailuresSoFar > 0 ? 1 : 0;
}
