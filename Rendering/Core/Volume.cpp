#include "shadowless/Volume.h"

#include "shadowless/Limits.h"

#include <glm/geometric.hpp>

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
    if (!(this->spacing[a] >= limits::SpacingMin && this->spacing[a] <= limits::SpacingMax))
    {
      std::ostringstream msg;
      msg << "volume spacing " << axis[a] << " is " << this->spacing[a] << "; it must be finite and in ["
          << limits::SpacingMin << ", " << limits::SpacingMax << "]";
      throw std::invalid_argument(msg.str());
    }
    if (!std::isfinite(this->origin[a]))
    {
      std::ostringstream msg;
      msg << "volume origin " << axis[a] << " is " << this->origin[a] << "; it must be finite";
      throw std::invalid_argument(msg.str());
    }
  }
}

void VolumeView::validate() const
{
  this->validateGrid();
  if (this->data == nullptr)
  {
    throw std::invalid_argument("volume has no scalar data (null pointer)");
  }
  const double maxPoints = static_cast<double>(std::numeric_limits<std::int32_t>::max()) * 16.0;
  const double points = static_cast<double>(this->dims[0]) * this->dims[1] * this->dims[2];
  if (points > maxPoints)
  {
    std::ostringstream msg;
    msg << "volume " << dims[0] << "x" << dims[1] << "x" << dims[2] << " has " << points
        << " points; the limit is " << maxPoints;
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
} // namespace shadowless
