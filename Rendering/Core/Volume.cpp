#include "shadowless/Volume.h"

#include "shadowless/Limits.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <algorithm>

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
const char* scalarTypeName(ScalarType type)
{
  switch (type)
  {
    case ScalarType::UInt8:
      return "uint8";
    case ScalarType::Int16:
      return "int16";
    case ScalarType::UInt16:
      return "uint16";
    case ScalarType::Int32:
      return "int32";
    case ScalarType::Float32:
      return "float32";
    case ScalarType::Float64:
      return "float64";
  }
  return "unknown";
}

double Box::radius() const
{
  return 0.5 * glm::length(this->max - this->min);
}

void VolumeView::validateGrid() const
{
  static const char* axis[3] = { "x", "y", "z" };
  for (int a = 0; a < 3; ++a)
  {
    if (this->dims[a] < 1)
    {
      std::ostringstream msg;
      msg << "volume dimension " << axis[a] << " is " << this->dims[a] << "; it must be at least 1";
      throw std::invalid_argument(msg.str());
    }
    if (!(this->spacing[a] >= limits::GridSpacingMin && this->spacing[a] <= limits::GridSpacingMax))
    {
      std::ostringstream msg;
      msg << "volume spacing " << axis[a] << " is " << this->spacing[a] << "; it must be finite and in ["
          << limits::GridSpacingMin << ", " << limits::GridSpacingMax << "]";
      throw std::invalid_argument(msg.str());
    }
    if (!std::isfinite(this->origin[a]))
    {
      std::ostringstream msg;
      msg << "volume origin " << axis[a] << " is " << this->origin[a] << "; it must be finite";
      throw std::invalid_argument(msg.str());
    }
  }
  // A direction matrix maps the index axes into the world: a rotation, possibly with a
  // reflection. One that folds the axes together (|det| near 0) or holds NaN has no inverse.
  constexpr double DeterminantMin = 1e-6;
  const double det = glm::determinant(this->direction);
  if (!(std::abs(det) >= DeterminantMin))
  {
    std::ostringstream msg;
    msg << "volume direction matrix has determinant " << det << "; it must be finite with |det| >= "
        << DeterminantMin << " (a rotation, or a rotation with a reflection)";
    throw std::invalid_argument(msg.str());
  }
}

std::array<int, 3> VolumeView::nearestWorldAxes() const
{
  std::array<int, 3> world{ 0, 1, 2 };
  bool taken[3] = { false, false, false };
  for (int a = 0; a < 3; ++a)
  {
    const glm::dvec3& column = this->direction[a]; // glm is column-major: index axis a
    int w = 0;
    for (int r = 1; r < 3; ++r)
    {
      w = std::abs(column[r]) > std::abs(column[w]) ? r : w;
    }
    if (taken[w])
    {
      return { 0, 1, 2 }; // two index axes nearest one world axis: no clear assignment
    }
    taken[w] = true;
    world[a] = w;
  }
  return world;
}

double VolumeView::inPlaneSpacing() const
{
  const std::array<int, 3> world = this->nearestWorldAxes();
  double ps = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
  {
    ps = world[a] != 2 ? std::min(ps, this->spacing[a]) : ps;
  }
  return ps;
}

void VolumeView::validate() const
{
  this->validateGrid();
  if (this->data == nullptr)
  {
    throw std::invalid_argument("volume has no scalar data (null pointer)");
  }
  // 2^35 points (128 GiB as float32, e.g. 4096 x 4096 x 2048): a bound on sizes, not on
  // memory (that is the precompute's MemoryLimitGiB); counted exactly, no rounding.
  const std::uint64_t maxPoints = std::uint64_t(1) << 35;
  const std::uint64_t points = static_cast<std::uint64_t>(this->dims[0]) *
    static_cast<std::uint64_t>(this->dims[1]) * static_cast<std::uint64_t>(this->dims[2]);
  if (points > maxPoints)
  {
    std::ostringstream msg;
    msg << "volume " << dims[0] << "x" << dims[1] << "x" << dims[2] << " has " << points
        << " points; the limit is " << maxPoints << " (2^35)";
    throw std::invalid_argument(msg.str());
  }
}

void checkSpacing(const glm::dvec3& spacing)
{
  static const char* axis = "xyz";
  int thinnest = 0;
  int widest = 0;
  for (int a = 0; a < 3; ++a)
  {
    const double s = spacing[a];
    if (!(s >= limits::SpacingMin && s <= limits::SpacingMax))
    {
      const bool units = s > 0.0 && std::isfinite(s); // a scale the data's units could fix
      throw std::invalid_argument(
        rangeMessage(std::string("spacing ") + axis[a], s, limits::SpacingMin, limits::SpacingMax) +
        (units ? " (give the data in other units)" : ""));
    }
    thinnest = s < spacing[thinnest] ? a : thinnest;
    widest = s > spacing[widest] ? a : widest;
  }
  const double ratio = spacing[widest] / spacing[thinnest];
  if (ratio > limits::SpacingRatioMax)
  {
    std::ostringstream msg;
    msg.precision(10); // as rangeMessage
    msg << "spacing (" << spacing.x << ", " << spacing.y << ", " << spacing.z << ") is "
        << ratio << " times wider along " << axis[widest] << " than along " << axis[thinnest]
        << "; the limit is " << limits::SpacingRatioMax << " (resample the volume)";
    throw std::invalid_argument(msg.str());
  }
}

double VolumeView::value(std::size_t index) const
{
  return dispatchScalars(*this, [index](const auto* p) { return static_cast<double>(p[index]); });
}

std::array<double, 2> VolumeView::finiteRange() const
{
  return dispatchScalars(*this,
    [n = this->pointCount()](const auto* p)
    {
      double lo = std::numeric_limits<double>::infinity();
      double hi = -lo;
      for (std::size_t i = 0; i < n; ++i)
      {
        const double v = static_cast<double>(p[i]);
        if (std::isfinite(v))
        {
          lo = v < lo ? v : lo;
          hi = v > hi ? v : hi;
        }
      }
      if (lo > hi)
      {
        return std::array<double, 2>{ 0.0, 0.0 };
      }
      return std::array<double, 2>{ lo, hi };
    });
}

Box VolumeView::pointBox() const
{
  Box b;
  for (int a = 0; a < 3; ++a)
  {
    if (this->dims[a] > 1)
    {
      b.min[a] = this->origin[a];
      b.max[a] = this->origin[a] + (this->dims[a] - 1) * this->spacing[a];
    }
    else
    {
      b.min[a] = this->origin[a] - 0.5 * this->spacing[a];
      b.max[a] = this->origin[a] + 0.5 * this->spacing[a];
    }
  }
  return b;
}

Box VolumeView::cellBox() const
{
  Box b;
  for (int a = 0; a < 3; ++a)
  {
    b.min[a] = this->origin[a] - 0.5 * this->spacing[a];
    b.max[a] = this->origin[a] + (this->dims[a] - 0.5) * this->spacing[a];
  }
  return b;
}
bool clipRayToBox(const Box& b, const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1)
{
  t0 = -std::numeric_limits<double>::infinity();
  t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
  {
    if (d[a] == 0.0)
    {
      if (o[a] < b.min[a] || o[a] > b.max[a])
      {
        return false;
      }
      continue;
    }
    double ta = (b.min[a] - o[a]) / d[a], tb = (b.max[a] - o[a]) / d[a];
    if (ta > tb)
    {
      std::swap(ta, tb);
    }
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0;
}
} // namespace shadowless
