#include "shadowless/LightRig.h"
#include "shadowless/Enums.h"

#include "shadowless/Limits.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cmath>

namespace shadowless
{
namespace
{
constexpr double Pi = 3.14159265358979323846;
const double GoldenAngle = Pi * (3.0 - std::sqrt(5.0));

std::vector<glm::dvec3> fibonacci(int n)
{
  std::vector<glm::dvec3> d(n);
  for (int i = 0; i < n; ++i)
  {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = i * GoldenAngle;
    d[i] = glm::dvec3(r * std::cos(phi), r * std::sin(phi), z);
  }
  return d;
}

// N/2 golden-angle points on the upper hemisphere, relaxed by Coulomb repulsion from
// every other point and every antipode (algorithm.md 2.1), then mirrored. Jacobi
// updates in a fixed order keep the result deterministic.
std::vector<glm::dvec3> antipodal(int n)
{
  const int m = n / 2;
  const bool odd = (n % 2) != 0;
  std::vector<glm::dvec3> p(m);
  for (int i = 0; i < m; ++i)
  {
    const double z = 1.0 - (i + 0.5) / m;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = i * GoldenAngle;
    p[i] = glm::dvec3(r * std::cos(phi), r * std::sin(phi), z);
  }
  const glm::dvec3 extra(0.0, 0.0, 1.0);
  if (m > 1)
  {
    // Cost is 4 m^2 per iteration; keep the relaxation under about 1e8 interactions.
    const int iterations = static_cast<int>(std::clamp(1.0e8 / (4.0 * m * m), 8.0, 300.0));
    const double spacing = std::sqrt(4.0 * Pi / n);
    std::vector<glm::dvec3> force(m);
    for (int it = 0; it < iterations; ++it)
    {
      double maxForce = 0.0;
      for (int i = 0; i < m; ++i)
      {
        glm::dvec3 f(0.0);
        auto repel = [&](const glm::dvec3& q)
        {
          const glm::dvec3 d = p[i] - q;
          const double l2 = glm::dot(d, d);
          if (l2 > 1e-24)
          {
            f += d / (l2 * std::sqrt(l2));
          }
        };
        for (int k = 0; k < m; ++k)
        {
          if (k != i)
          {
            repel(p[k]);
          }
          repel(-p[k]);
        }
        if (odd)
        {
          repel(extra);
          repel(-extra);
        }
        f -= glm::dot(f, p[i]) * p[i];
        force[i] = f;
        maxForce = std::max(maxForce, glm::length(f));
      }
      if (maxForce <= 0.0)
      {
        break;
      }
      const double step = 0.1 * spacing * (1.0 - static_cast<double>(it) / iterations) / maxForce;
      for (int i = 0; i < m; ++i)
      {
        p[i] = glm::normalize(p[i] + step * force[i]);
      }
    }
  }
  std::vector<glm::dvec3> d;
  d.reserve(n);
  for (int i = 0; i < m; ++i)
  {
    d.push_back(p[i]);
  }
  for (int i = 0; i < m; ++i)
  {
    d.push_back(-p[i]);
  }
  if (odd)
  {
    d.push_back(extra);
  }
  return d;
}
} // namespace

const char* lightSetName(LightSet set)
{
  return lightSetSpec().nameOf(static_cast<int>(set));
}

LightSet lightSetFromName(const std::string& name)
{
  return static_cast<LightSet>(lightSetSpec().valueOf(name));
}

std::vector<glm::dvec3> sphereDirections(int n, LightSet set)
{
  checkParameter("NumberOfLights", n, "number of lights");
  return set == LightSet::Antipodal ? antipodal(n) : fibonacci(n);
}

std::vector<glm::dvec3> worldToDataset(const std::vector<glm::dvec3>& world, const glm::dmat3& direction)
{
  if (direction == glm::dmat3(1.0))
  {
    return world;
  }
  const glm::dmat3 toData = glm::inverse(direction);
  std::vector<glm::dvec3> d;
  d.reserve(world.size());
  for (const glm::dvec3& w : world)
  {
    d.push_back(glm::normalize(toData * w));
  }
  return d;
}

LightRig::LightRig(int count, LightSet set, double discRadiusScale, const Box& box, const glm::dmat3& direction)
  : LightRig(worldToDataset(sphereDirections(count, set), direction), discRadiusScale, box)
{
  this->Set = set;
}

LightRig::LightRig(const std::vector<glm::dvec3>& omegas, double discRadiusScale, const Box& box)
{
  checkParameter("DiscRadiusScale", discRadiusScale, "disc radius scale");
  this->Center = box.center();
  this->BoundingRadius = box.radius();
  this->DiscRadius = discRadiusScale * this->BoundingRadius;
  for (const glm::dvec3& w : omegas)
  {
    DiscLight l;
    l.omega = w;
    l.direction = -w;
    l.position = this->Center + this->BoundingRadius * w;
    // Disc plane basis: cross with the axis least aligned with omega.
    const glm::dvec3 a = std::abs(w.x) <= std::abs(w.y) && std::abs(w.x) <= std::abs(w.z)
      ? glm::dvec3(1, 0, 0)
      : (std::abs(w.y) <= std::abs(w.z) ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1));
    l.u = glm::normalize(glm::cross(w, a));
    l.v = glm::cross(w, l.u);
    this->Lights.push_back(l);
  }
}

bool LightRig::covers(int j, const glm::dvec3& p) const
{
  const glm::dvec3 d = p - this->Center;
  const glm::dvec3& w = this->Lights[j].omega;
  const glm::dvec3 radial = d - glm::dot(d, w) * w;
  return glm::dot(radial, radial) <= this->DiscRadius * this->DiscRadius;
}
} // namespace shadowless
