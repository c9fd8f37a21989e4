// Shadowless core tests: a minimal harness. Each test executable proves one group of
// properties from algorithm.md section 5, prints the figures it measured, and returns
// non-zero when any check fails.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace shadowless_test
{
inline int& failures()
{
  static int n = 0;
  return n;
}

inline void check(bool ok, const std::string& what)
{
  std::printf("%s %s\n", ok ? "  ok  " : "  FAIL", what.c_str());
  if (!ok)
  {
    ++failures();
  }
}

template <typename... A>
std::string fmt(const char* f, A... a)
{
  char buf[1024];
  std::snprintf(buf, sizeof(buf), f, a...);
  return buf;
}

/// Expect `fn` to throw std::invalid_argument whose message contains `needle`.
template <typename F>
void expectInvalid(F&& fn, const std::string& needle, const std::string& what)
{
  try
  {
    fn();
    check(false, what + " (no exception)");
  }
  catch (const std::invalid_argument& e)
  {
    const std::string msg = e.what();
    check(msg.find(needle) != std::string::npos, what + ": \"" + msg + "\"");
  }
}

inline int runTests(const char* name, const std::vector<std::pair<std::string, std::function<void()>>>& tests)
{
  for (const auto& t : tests)
  {
    std::printf("[%s] %s\n", name, t.first.c_str());
    try
    {
      t.second();
    }
    catch (const std::exception& e)
    {
      check(false, std::string("unexpected exception: ") + e.what());
    }
  }
  std::printf("%s: %d failure(s)\n", name, failures());
  return failures() == 0 ? 0 : 1;
}

/// Relative L2 difference ||a - b|| / ||b|| over the cells where mask is set.
template <typename M>
double relativeL2(const std::vector<float>& a, const std::vector<float>& b, const M& mask)
{
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    if (mask(i))
    {
      const double d = static_cast<double>(a[i]) - b[i];
      num += d * d;
      den += static_cast<double>(b[i]) * b[i];
    }
  }
  return den > 0.0 ? std::sqrt(num / den) : 0.0;
}
} // namespace shadowless_test
