#include "shadowless/FieldCrop.h"

#include "Parallel.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <type_traits>
#include <utility>
#include <vector>

namespace shadowless
{
namespace
{
/// Scalar intervals whose table lookups reach an entry with opacity above 0.
struct OpaqueValues
{
  std::vector<std::pair<double, double>> spans;
  bool reaches(double lo, double hi) const
  {
    for (const auto& s : this->spans)
    {
      if (hi >= s.first && lo <= s.second)
      {
        return true;
      }
    }
    return false;
  }
};

/// classifyMedium reads entries floor(x) and floor(x) + 1 at the texel coordinate
/// x = (v - r0) W / (r1 - r0) - 0.5 (clamped to [0, W - 1]): a run [e0, e1] of opaque
/// entries is reached from x in [e0 - 1, e1 + 1), widened here by one entry each side.
OpaqueValues opaqueValues(const TransferTable& table)
{
  const std::vector<float>& alpha = table.opacityTable();
  const int w = table.width();
  const double r0 = table.rangeMin();
  const double scale = w / (table.rangeMax() - table.rangeMin());
  const double inf = std::numeric_limits<double>::infinity();
  OpaqueValues out;
  for (int e = 0; e < w; ++e)
  {
    if (!(alpha[e] > 0.0f))
    {
      continue;
    }
    int e1 = e;
    while (e1 + 1 < w && alpha[e1 + 1] > 0.0f)
    {
      ++e1;
    }
    const double lo = e - 2 <= 0 ? -inf : r0 + (e - 2 + 0.5) / scale;
    const double hi = e1 + 2 >= w - 1 ? inf : r0 + (e1 + 2 + 0.5) / scale;
    out.spans.emplace_back(lo, hi);
    e = e1;
  }
  return out;
}

/// Bounding box of the volume's cells that can be opaque, in cell indices (inclusive).
struct CellBox
{
  std::array<int, 3> lo{ std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
    std::numeric_limits<int>::max() };
  std::array<int, 3> hi{ -1, -1, -1 };
  bool nonFinite = false; ///< a NaN or an infinity was seen: the scan bounds nothing
  bool empty() const { return this->hi[0] < this->lo[0]; }
  void add(int x0, int x1, int j, int k)
  {
    this->lo = { std::min(this->lo[0], x0), std::min(this->lo[1], j), std::min(this->lo[2], k) };
    this->hi = { std::max(this->hi[0], x1), std::max(this->hi[1], j), std::max(this->hi[2], k) };
  }
  void merge(const CellBox& o)
  {
    this->nonFinite = this->nonFinite || o.nonFinite;
    if (!o.empty())
    {
      this->add(o.lo[0], o.hi[0], o.lo[1], o.lo[2]);
      this->add(o.lo[0], o.hi[0], o.hi[1], o.hi[2]);
    }
  }
};

/// The volume's cells (corners i, i + 1 clamped to the points) that can be opaque: per
/// row of cells, the first and the last whose corners' finite range reaches `values`.
template <typename T>
CellBox scanCells(const VolumeView& v, const T* data, const OpaqueValues& values, int threads)
{
  const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
  const int cx = std::max(1, nx - 1), cy = std::max(1, ny - 1), cz = std::max(1, nz - 1);
  CellBox box;
  std::mutex merge;
  detail::parallelFor(detail::resolveThreads(threads), static_cast<std::size_t>(cz) * cy, 16,
    [&](std::size_t b, std::size_t e)
    {
      CellBox local;
      std::vector<float> lo(nx), hi(nx);
      for (std::size_t row = b; row < e; ++row)
      {
        const int j = static_cast<int>(row % cy), k = static_cast<int>(row / cy);
        const int j1 = std::min(j + 1, ny - 1), k1 = std::min(k + 1, nz - 1);
        const T* r[4] = { data + (static_cast<std::size_t>(k) * ny + j) * nx,
          data + (static_cast<std::size_t>(k) * ny + j1) * nx, data + (static_cast<std::size_t>(k1) * ny + j) * nx,
          data + (static_cast<std::size_t>(k1) * ny + j1) * nx };
        for (int x = 0; x < nx; ++x)
        {
          float a = std::numeric_limits<float>::infinity(), z = -a;
          for (const T* p : r)
          {
            const float s = static_cast<float>(p[x]);
            if (!std::is_floating_point_v<T> || std::isfinite(s))
            {
              a = std::min(a, s);
              z = std::max(z, s);
            }
            else
            {
              local.nonFinite = true;
            }
          }
          lo[x] = a;
          hi[x] = z;
        }
        auto opaque = [&](int x)
        {
          const int x1 = std::min(x + 1, nx - 1);
          const float a = std::min(lo[x], lo[x1]), z = std::max(hi[x], hi[x1]);
          return a <= z && values.reaches(a, z);
        };
        int first = 0, last = cx - 1;
        while (first < cx && !opaque(first))
        {
          ++first;
        }
        if (first == cx)
        {
          continue;
        }
        while (!opaque(last))
        {
          --last;
        }
        local.add(first, last, j, k);
      }
      std::lock_guard<std::mutex> lock(merge);
      box.merge(local);
    });
  return box;
}
} // namespace

CellRange possiblyOpaqueCells(const VolumeView& volume, const TransferTable& table, const FieldGrid& whole,
  int threads)
{
  const OpaqueValues values = opaqueValues(table);
  if (values.spans.empty())
  {
    return CellRange{};
  }
  const CellBox cells =
    dispatchScalars(volume, [&](const auto* data) { return scanCells(volume, data, values, threads); });
  if (cells.nonFinite)
  {
    // Non-finite samples: the fuzz run (seed 1, cases 2341 and 9497) found crops whose
    // cells differ from the whole grid's classification there, so such volumes keep the
    // whole grid.
    CellRange all;
    all.hi = whole.dims;
    return all;
  }
  if (cells.empty())
  {
    return CellRange{};
  }
  // Dataset extent of those cells; a cell at the end of an axis reaches the cell box's
  // face (its sub-samples there clamp to the end points).
  const Box cellBox = volume.cellBox();
  Box region;
  for (int a = 0; a < 3; ++a)
  {
    const int n = volume.dims[a];
    region.min[a] = cells.lo[a] == 0 ? cellBox.min[a] : volume.origin[a] + cells.lo[a] * volume.spacing[a];
    region.max[a] = cells.hi[a] >= n - 2 ? cellBox.max[a] : volume.origin[a] + (cells.hi[a] + 1) * volume.spacing[a];
  }
  CellRange r;
  for (int a = 0; a < 3; ++a)
  {
    // Field cells meeting the region, and one more for rounding.
    const double first = std::floor((region.min[a] - whole.origin[a]) / whole.spacing[a]) - 1;
    const double last = std::floor((region.max[a] - whole.origin[a]) / whole.spacing[a]) + 1;
    r.lo[a] = static_cast<int>(std::clamp(first, 0.0, whole.dims[a] - 1.0));
    r.hi[a] = static_cast<int>(std::clamp(last, 0.0, whole.dims[a] - 1.0)) + 1;
  }
  return r;
}

CellRange maskBounds(const std::vector<std::uint8_t>& mask, const std::array<int, 3>& dims)
{
  CellBox box;
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
    {
      const std::uint8_t* row = mask.data() + (static_cast<std::size_t>(k) * dims[1] + j) * dims[0];
      const std::uint8_t* first = std::find(row, row + dims[0], 1);
      if (first == row + dims[0])
      {
        continue;
      }
      int last = dims[0] - 1;
      while (!row[last])
      {
        --last;
      }
      box.add(static_cast<int>(first - row), last, j, k);
    }
  CellRange r;
  if (!box.empty())
  {
    for (int a = 0; a < 3; ++a)
    {
      r.lo[a] = box.lo[a];
      r.hi[a] = box.hi[a] + 1;
    }
  }
  return r;
}

CellRange fieldCrop(const CellRange& bounds, const FieldGrid& whole, bool blockAlign)
{
  CellRange r;
  if (bounds.empty())
  {
    r.hi = { 1, 1, 1 };
    return r;
  }
  constexpr int Block = 8; // TraceContext::B
  for (int a = 0; a < 3; ++a)
  {
    r.lo[a] = std::max(0, bounds.lo[a] - FieldCropPadding);
    r.hi[a] = std::min(whole.dims[a], bounds.hi[a] + FieldCropPadding);
    if (blockAlign)
    {
      r.lo[a] = r.lo[a] / Block * Block;
      r.hi[a] = std::min(whole.dims[a], (r.hi[a] + Block - 1) / Block * Block);
    }
  }
  return r;
}

ClassifiedMedium cropMedium(const ClassifiedMedium& medium, const CellRange& source, const FieldGrid& whole,
  const CellRange& target)
{
  ClassifiedMedium out;
  out.grid = subGrid(whole, target);
  out.logTransmittance.assign(out.grid.cellCount(), 0.0f);
  out.mask.assign(out.grid.cellCount(), 0);
  if (source.empty())
  {
    return out;
  }
  const std::array<int, 3>& sd = medium.grid.dims;
  const std::array<int, 3>& td = out.grid.dims;
  for (int k = std::max(target.lo[2], source.lo[2]); k < std::min(target.hi[2], source.hi[2]); ++k)
    for (int j = std::max(target.lo[1], source.lo[1]); j < std::min(target.hi[1], source.hi[1]); ++j)
    {
      const int i0 = std::max(target.lo[0], source.lo[0]), i1 = std::min(target.hi[0], source.hi[0]);
      if (i1 <= i0)
      {
        continue;
      }
      const std::size_t s =
        (static_cast<std::size_t>(k - source.lo[2]) * sd[1] + (j - source.lo[1])) * sd[0] + (i0 - source.lo[0]);
      const std::size_t t =
        (static_cast<std::size_t>(k - target.lo[2]) * td[1] + (j - target.lo[1])) * td[0] + (i0 - target.lo[0]);
      std::copy_n(medium.logTransmittance.begin() + s, i1 - i0, out.logTransmittance.begin() + t);
      std::copy_n(medium.mask.begin() + s, i1 - i0, out.mask.begin() + t);
    }
  return out;
}
} // namespace shadowless
