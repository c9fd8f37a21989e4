#include "shadowless/Occupancy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
OccupancyGrid computeOccupancy(const VolumeView& volume, const TransferTable& table, int blockSize)
{
  volume.validate();
  if (blockSize < 1)
  {
    std::ostringstream msg;
    msg << "occupancy block size is " << blockSize << "; it must be at least 1";
    throw std::invalid_argument(msg.str());
  }
  const int w = table.width();
  if (w < 1)
  {
    throw std::invalid_argument("occupancy: the transfer table is empty");
  }
  const int B = blockSize;
  const std::array<int, 3>& dims = volume.dims;
  OccupancyGrid grid;
  grid.blockSize = B;
  for (int a = 0; a < 3; ++a)
  {
    grid.dims[a] = std::max(1, (dims[a] - 1 + B - 1) / B);
  }
  grid.occupied.assign(grid.blockCount(), 0);
  const std::vector<float>& alpha = table.opacityTable();
  // prefix[i] = number of non-zero entries below i: a range is empty iff counts match.
  std::vector<int> prefix(w + 1, 0);
  for (int i = 0; i < w; ++i)
  {
    prefix[i + 1] = prefix[i] + (alpha[i] > 0.0f ? 1 : 0);
  }
  const double r0 = table.rangeMin(), invRange = 1.0 / (table.rangeMax() - table.rangeMin());
  // The linear lookup of a value reads entries floor(c) and floor(c) + 1.
  auto entry = [&](double v) { return static_cast<int>(texelCoordinate((v - r0) * invRange, w)); };
  dispatchScalars(volume,
    [&](const auto* data)
    {
      for (int bz = 0; bz < grid.dims[2]; ++bz)
        for (int by = 0; by < grid.dims[1]; ++by)
          for (int bx = 0; bx < grid.dims[0]; ++bx)
          {
            float lo = std::numeric_limits<float>::infinity(), hi = -lo;
            for (int k = bz * B; k <= std::min(dims[2] - 1, bz * B + B); ++k)
              for (int j = by * B; j <= std::min(dims[1] - 1, by * B + B); ++j)
              {
                const auto* row = data + (static_cast<std::size_t>(k) * dims[1] + j) * dims[0];
                for (int i = bx * B; i <= std::min(dims[0] - 1, bx * B + B); ++i)
                {
                  const float v = static_cast<float>(row[i]);
                  if (std::isfinite(v))
                  {
                    lo = std::min(lo, v);
                    hi = std::max(hi, v);
                  }
                }
              }
            bool occupied = false;
            if (lo <= hi)
            {
              const int i0 = entry(lo), i1 = std::min(w - 1, entry(hi) + 1);
              occupied = prefix[i1 + 1] - prefix[i0] > 0;
            }
            grid.occupied[(static_cast<std::size_t>(bz) * grid.dims[1] + by) * grid.dims[0] + bx] =
              occupied ? 1 : 0;
          }
    });
  return grid;
}
} // namespace shadowless
