#include "shadowless/SubField.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
CellRange cellsCovering(const FieldGrid& grid, const Box& region, int margin)
{
  CellRange r;
  const glm::dvec3 lo = grid.continuousIndex(region.min);
  const glm::dvec3 hi = grid.continuousIndex(region.max);
  for (int a = 0; a < 3; ++a)
  {
    // The stencil of a continuous index g is floor(g) and floor(g) + 1.
    const double first = std::floor(lo[a]) - margin;
    const double last = std::floor(hi[a]) + 1 + margin;
    r.lo[a] = static_cast<int>(std::clamp(first, 0.0, static_cast<double>(grid.dims[a] - 1)));
    r.hi[a] = static_cast<int>(std::clamp(last, 0.0, static_cast<double>(grid.dims[a] - 1))) + 1;
  }
  return r;
}

FieldGrid subGrid(const FieldGrid& grid, const CellRange& r)
{
  FieldGrid g = grid;
  for (int a = 0; a < 3; ++a)
  {
    g.dims[a] = r.hi[a] - r.lo[a];
    g.origin[a] = grid.origin[a] + r.lo[a] * grid.spacing[a];
  }
  return g;
}

AmbientField extractCells(const AmbientField& field, const CellRange& r)
{
  const FieldGrid& g = field.grid();
  for (int a = 0; a < 3; ++a)
  {
    if (r.lo[a] < 0 || r.hi[a] > g.dims[a] || r.hi[a] <= r.lo[a])
    {
      std::ostringstream msg;
      msg << "cell range " << r.lo[a] << " to " << r.hi[a] << " on axis " << "xyz"[a]
          << " is empty or outside the field's " << g.dims[a] << " cells";
      throw std::invalid_argument(msg.str());
    }
  }
  const FieldGrid sub = subGrid(g, r);
  std::vector<float> values(sub.cellCount());
  std::size_t o = 0;
  for (int k = r.lo[2]; k < r.hi[2]; ++k)
    for (int j = r.lo[1]; j < r.hi[1]; ++j)
      for (int i = r.lo[0]; i < r.hi[0]; ++i)
      {
        values[o++] = field.at(i, j, k); // a float16 value converts back exactly
      }
  AmbientField out = AmbientField::fromValues(sub, std::move(values), field.precision());
  out.seconds = field.seconds;
  out.classifySeconds = field.classifySeconds;
  out.sweepSeconds = field.sweepSeconds;
  out.reflectSeconds = field.reflectSeconds;
  out.voxelLightUpdates = field.voxelLightUpdates;
  out.peakWorkingBytes = field.peakWorkingBytes;
  out.wholeGrid = field.wholeGrid;
  out.audit = field.audit;
  out.lights = field.lights;
  return out;
}
} // namespace shadowless
