// Shadowless: the memory a precompute may take (MemoryLimitGiB) and its check.
#include "shadowless/AmbientField.h"
#include "shadowless/Limits.h"

#include "SweepInternal.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#endif

namespace shadowless
{
namespace
{
constexpr double GiB = 1024.0 * 1024.0 * 1024.0;
// cgroup files say "max" (v2) or a huge number (v1, 2^63 rounded to a page) for no limit.
constexpr double NoLimitAbove = 1.0e18;

/// The first whitespace-separated number in a file, or -1 when it has none.
double readNumber(const std::string& path)
{
  std::ifstream in(path);
  double value = -1.0;
  if (!(in >> value))
  {
    return -1.0;
  }
  return value;
}

/// MemAvailable of /proc/meminfo in bytes (the kernel's estimate of what can be allocated
/// without swapping, page cache included), or -1 when unknown.
double memAvailableBytes()
{
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kib = 0.0;
  std::string unit;
  while (in >> key >> kib >> unit)
  {
    if (key == "MemAvailable:")
    {
      return kib * 1024.0;
    }
  }
  return -1.0;
}

/// Room left under the memory limits of this process's cgroup and its ancestors (v2 and
/// v1 layouts; a container sees its own limit here, not the host's), or -1 when none.
double cgroupRoomBytes()
{
  std::ifstream in("/proc/self/cgroup");
  std::string line;
  double room = -1.0;
  while (std::getline(in, line))
  {
    // "0::/path" (v2) or "N:memory:/path" (v1; controllers may be listed together).
    const std::size_t a = line.find(':');
    const std::size_t b = a == std::string::npos ? a : line.find(':', a + 1);
    if (b == std::string::npos)
    {
      continue;
    }
    const std::string controllers = line.substr(a + 1, b - a - 1);
    const bool v2 = controllers.empty();
    std::istringstream list(controllers);
    std::string c;
    bool memory = false;
    while (std::getline(list, c, ','))
    {
      memory = memory || c == "memory";
    }
    if (!v2 && !memory)
    {
      continue;
    }
    const std::string root = v2 ? "/sys/fs/cgroup" : "/sys/fs/cgroup/memory";
    const std::string limitFile = v2 ? "/memory.max" : "/memory.limit_in_bytes";
    const std::string usageFile = v2 ? "/memory.current" : "/memory.usage_in_bytes";
    // The cgroup's own directory and every ancestor up to the mount's root.
    for (std::string path = line.substr(b + 1);; path = path.substr(0, path.rfind('/')))
    {
      const double limit = readNumber(root + path + limitFile);
      const double usage = readNumber(root + path + usageFile);
      if (limit > 0.0 && limit < NoLimitAbove && usage >= 0.0)
      {
        const double left = std::max(0.0, limit - usage);
        room = room < 0.0 ? left : std::min(room, left);
      }
      if (path.empty() || path == "/")
      {
        break;
      }
    }
  }
  return room;
}

double physicalMemoryBytes()
{
#if defined(_SC_PHYS_PAGES) && defined(_SC_PAGE_SIZE)
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0)
  {
    return static_cast<double>(pages) * static_cast<double>(page);
  }
#endif
  return -1.0;
}

/// A byte count as GiB rounded up to 0.01, the least limit that holds it.
double gibAtLeast(double bytes)
{
  return std::ceil(bytes / GiB * 100.0) / 100.0;
}
} // namespace

double availableMemoryBytes()
{
  double available = memAvailableBytes();
  if (available < 0.0)
  {
    available = physicalMemoryBytes();
  }
  const double room = cgroupRoomBytes();
  if (room >= 0.0)
  {
    available = available < 0.0 ? room : std::min(available, room);
  }
  return available;
}

double automaticMemoryLimitBytes()
{
  const double cap = limits::MemoryLimitGiBAutomaticMax * GiB;
  const double available = availableMemoryBytes();
  if (available < 0.0)
  {
    return cap; // nothing known about this machine
  }
  return std::min(cap, limits::MemoryLimitAvailableFraction * available);
}

double memoryLimitBytes(double gib)
{
  return gib > 0.0 ? gib * GiB : automaticMemoryLimitBytes();
}

// How to fit a precompute that needs `need` bytes: the first coarser field that fits, else
// the limit to raise to (with the coarsest field, when that asks for less).
static std::string fitRemedy(const VolumeView& volume, const AmbientFieldParams& params, double need)
{
  std::ostringstream msg;
  msg.precision(3);
  AmbientFieldParams coarser = params;
  double coarserNeed = need;
  for (int d = 2 * params.resolutionDivisor; d <= limits::FieldResolutionDivisorMax; d *= 2)
  {
    coarser.resolutionDivisor = d;
    coarserNeed = estimatePrecomputeBytes(volume, coarser);
    if (coarserNeed <= params.memoryLimitBytes)
    {
      msg << "lower FieldResolutionScale to " << 1.0 / d << " (needs " << coarserNeed / GiB
          << " GiB) or raise MemoryLimitGiB to at least " << gibAtLeast(need);
      return msg.str();
    }
  }
  if (gibAtLeast(coarserNeed) < gibAtLeast(need))
  {
    msg << "raise MemoryLimitGiB to at least " << gibAtLeast(coarserNeed)
        << " and lower FieldResolutionScale to " << 1.0 / coarser.resolutionDivisor << ", or to "
        << gibAtLeast(need) << " as it is";
  }
  else
  {
    msg << "raise MemoryLimitGiB to at least " << gibAtLeast(need);
  }
  msg << " (or crop or downsample the volume)";
  return msg.str();
}

double checkPrecomputeMemory(const VolumeView& volume, const AmbientFieldParams& params)
{
  const double need = estimatePrecomputeBytes(volume, params);
  if (need <= params.memoryLimitBytes)
  {
    return need;
  }
  const FieldGrid g = FieldGrid::forVolume(volume, params.resolutionDivisor);
  std::ostringstream msg;
  msg.precision(3);
  msg << "volume " << volume.dims[0] << "x" << volume.dims[1] << "x" << volume.dims[2] << " "
      << scalarTypeName(volume.type) << " needs " << need / GiB << " GiB for its ambient field ("
      << g.dims[0] << "x" << g.dims[1] << "x" << g.dims[2] << " cells at FieldResolutionScale "
      << 1.0 / params.resolutionDivisor << "); the memory limit is " << params.memoryLimitBytes / GiB
      << " GiB. To fit, ";
  msg << fitRemedy(volume, params, need);
  if (params.f0 > 0.0)
  {
    const double rays = detail::reflectedRayBytes(detail::reflectedRayBudget(g, params), params.reflectionGenerations);
    msg << "; or set F0 to 0 (its reflected rays take " << rays / GiB << " GiB at least)";
  }
  throw std::invalid_argument(msg.str());
}
} // namespace shadowless
