// Shadowless tests: the resident memory of this process, for the tests that bound it
// (Testing/Core/TestMemoryLimit, Testing/Cxx/TestAmbientFieldLifetime). Header-only.
#pragma once

#include <fstream>
#include <string>

namespace shadowless_test
{
/// VmRSS of this process in MiB (/proc/self/status), 0 where unknown.
inline double ResidentMiB()
{
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key)
  {
    if (key == "VmRSS:")
    {
      double kib = 0.0;
      in >> kib;
      return kib / 1024.0;
    }
    in.ignore(1 << 20, '\n');
  }
  return 0.0;
}
} // namespace shadowless_test
