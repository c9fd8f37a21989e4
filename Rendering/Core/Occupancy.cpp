#include "shadowless/Occupancy.h"
#include "shadowless/GradientOpacity.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
namespace
{
/**
 * Whether the gradient opacity is 0 at every sample a block can take: each sample's
 * magnitude reads scalars at most GradientStencil::offset (under 2 spacings) from it, so
 * with the block widened by 3 points the two values of each difference lie in the widened
 * block's [lo, hi] and the magnitude is at most |(hi - lo) weight|. The block is empty
 * when the table is 0 over [0, that bound] (one entry more for the rounding of a float
 * shader and either lookup). A non-finite value in reach bounds nothing.
 */
class GradientEmptiness
{
public:
  GradientEmptiness(const VolumeView& volume, const GradientOpacityTable& table)
    : Table(table)
    , Stencil(GradientStencil::forVolume(volume))
    , Prefix(table.width() + 1, 0)
  {
    for (int i = 0; i < table.width(); ++i)
    {
      this->Prefix[i + 1] = this->Prefix[i] + (table.values()[i] != 0.0f ? 1 : 0);
    }
  }

  /// Is the factor 0 for every magnitude up to the bound of a value spread `spread`?
  bool empties(double spread) const
  {
    const int w = this->Table.width();
    const double bound = std::isfinite(spread) ? glm::length(spread * this->Stencil.weight) : 1e300;
    const double m = std::min(1.0, bound / this->Table.maxMagnitude());
    const int linearLast = static_cast<int>(texelCoordinate(m, w)) + 1;
    const int nearestLast = static_cast<int>(std::floor(m * w));
    const int last = std::min(w - 1, std::max(linearLast, nearestLast) + 1);
    return this->Prefix[last + 1] == 0;
  }

private:
  const GradientOpacityTable& Table;
  GradientStencil Stencil;
  std::vector<int> Prefix;
};

/// The spread hi - lo of the finite values of the points [lo_a, hi_a] (clamped), +inf
/// when one of them is not finite.
template <typename T>
double spreadOf(const T* data, const std::array<int, 3>& dims, const int lo[3], const int hi[3])
{
  double a = std::numeric_limits<double>::infinity(), b = -a;
  for (int k = std::max(0, lo[2]); k <= std::min(dims[2] - 1, hi[2]); ++k)
    for (int j = std::max(0, lo[1]); j <= std::min(dims[1] - 1, hi[1]); ++j)
    {
      const T* row = data + (static_cast<std::size_t>(k) * dims[1] + j) * dims[0];
      for (int i = std::max(0, lo[0]); i <= std::min(dims[0] - 1, hi[0]); ++i)
      {
        const double v = static_cast<double>(static_cast<float>(row[i]));
        if (!std::isfinite(v))
        {
          return std::numeric_limits<double>::infinity();
        }
        a = std::min(a, v);
        b = std::max(b, v);
      }
    }
  return b >= a ? b - a : 0.0;
}

/// Clears the blocks the gradient opacity empties (only called when it is enabled).
void clearGradientEmptyBlocks(const VolumeView& volume, const GradientOpacityTable& table, OccupancyGrid& grid)
{
  const GradientEmptiness rule(volume, table);
  const int B = grid.blockSize;
  dispatchScalars(volume,
    [&](const auto* data)
    {
      for (int bz = 0; bz < grid.dims[2]; ++bz)
        for (int by = 0; by < grid.dims[1]; ++by)
          for (int bx = 0; bx < grid.dims[0]; ++bx)
          {
            std::uint8_t& o = grid.occupied[(static_cast<std::size_t>(bz) * grid.dims[1] + by) * grid.dims[0] + bx];
            const int lo[3] = { bx * B - 3, by * B - 3, bz * B - 3 };
            const int hi[3] = { bx * B + B + 3, by * B + B + 3, bz * B + B + 3 };
            o = o && !rule.empties(spreadOf(data, volume.dims, lo, hi)) ? 1 : 0;
          }
    });
}
} // namespace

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
  if (table.gradientOpacity().enabled())
  {
    clearGradientEmptyBlocks(volume, table.gradientOpacity(), grid);
  }
  return grid;
}
} // namespace shadowless
