#include "shadowless/Interpolation.h"
#include "shadowless/Enums.h"

#include <glm/geometric.hpp>

#include <cmath>

namespace shadowless
{
const char* interpolationName(AmbientInterpolation m)
{
  return ambientInterpolationSpec().nameOf(static_cast<int>(m));
}

AmbientInterpolation interpolationFromName(const std::string& name)
{
  return static_cast<AmbientInterpolation>(ambientInterpolationSpec().valueOf(name));
}

namespace
{
inline double cornerDistance(const CornerValues& c, int corner)
{
  const glm::dvec3 b((corner & 1) ? 1.0 : 0.0, (corner & 2) ? 1.0 : 0.0, (corner & 4) ? 1.0 : 0.0);
  return glm::length((b - c.f) * c.h);
}

inline double trilinearWeight(const CornerValues& c, int corner)
{
  const double wx = (corner & 1) ? c.f.x : 1.0 - c.f.x;
  const double wy = (corner & 2) ? c.f.y : 1.0 - c.f.y;
  const double wz = (corner & 4) ? c.f.z : 1.0 - c.f.z;
  return wx * wy * wz;
}
} // namespace

float interpolateInverseDistance(const CornerValues& c, float zeroThreshold, double power)
{
  // Eq 13: L(P) = sum_S L_i / D_i^p / sum_S 1 / D_i^p over the non-zero corners S.
  const double hmin = std::min({ c.h.x, c.h.y, c.h.z });
  double num = 0.0, den = 0.0;
  for (int q = 0; q < 8; ++q)
  {
    if (!(c.L[q] > zeroThreshold))
    {
      continue;
    }
    const double d = cornerDistance(c, q);
    if (d < 1e-6 * hmin)
    {
      return c.L[q];
    }
    const double w = power == 1.0 ? 1.0 / d : 1.0 / std::pow(d, power);
    num += w * c.L[q];
    den += w;
  }
  return den > 0.0 ? static_cast<float>(num / den) : 0.0f;
}

float interpolateMaskedTrilinear(const CornerValues& c, float zeroThreshold)
{
  double num = 0.0, den = 0.0;
  bool any = false;
  for (int q = 0; q < 8; ++q)
  {
    if (!(c.L[q] > zeroThreshold))
    {
      continue;
    }
    any = true;
    const double w = trilinearWeight(c, q);
    num += w * c.L[q];
    den += w;
  }
  if (!any)
  {
    return 0.0f;
  }
  if (den <= 1e-12)
  {
    // P lies on the face of the lattice cell opposite every non-zero corner, where
    // their trilinear weights vanish: Eq 13 gives the limit value there.
    return interpolateInverseDistance(c, zeroThreshold);
  }
  return static_cast<float>(num / den);
}

float interpolateTrilinear(const CornerValues& c)
{
  double v = 0.0;
  for (int q = 0; q < 8; ++q)
  {
    v += trilinearWeight(c, q) * c.L[q];
  }
  return static_cast<float>(v);
}

CornerValues gatherCorners(const AmbientField& field, const glm::dvec3& p)
{
  const FieldGrid& g = field.grid();
  const glm::dvec3 ci = g.continuousIndex(p);
  CornerValues c;
  c.h = g.spacing;
  int i0[3];
  for (int a = 0; a < 3; ++a)
  {
    const double fl = std::floor(ci[a]);
    i0[a] = static_cast<int>(fl);
    c.f[a] = ci[a] - fl;
  }
  for (int q = 0; q < 8; ++q)
  {
    int idx[3];
    for (int a = 0; a < 3; ++a)
    {
      int ii = i0[a] + ((q >> a) & 1);
      idx[a] = ii < 0 ? 0 : (ii >= g.dims[a] ? g.dims[a] - 1 : ii);
    }
    c.L[q] = field.at(idx[0], idx[1], idx[2]);
  }
  return c;
}

float interpolateField(const AmbientField& field, const glm::dvec3& p, AmbientInterpolation mode,
  float zeroThreshold)
{
  const CornerValues c = gatherCorners(field, p);
  switch (mode)
  {
    case AmbientInterpolation::InverseDistance:
      return interpolateInverseDistance(c, zeroThreshold);
    case AmbientInterpolation::MaskedTrilinear:
      return interpolateMaskedTrilinear(c, zeroThreshold);
    case AmbientInterpolation::Trilinear:
    default:
      return interpolateTrilinear(c);
  }
}

AmbientField dilateField(const AmbientField& field, float zeroThreshold)
{
  const FieldGrid& g = field.grid();
  std::vector<float> src = field.toFloat32();
  std::vector<float> out = src;
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
      {
        const std::size_t idx = field.index(i, j, k);
        if (src[idx] > zeroThreshold)
        {
          continue;
        }
        double num = 0.0, den = 0.0;
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
            {
              const int x = i + dx, y = j + dy, z = k + dz;
              if ((dx | dy | dz) == 0 || x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz)
              {
                continue;
              }
              const float v = src[field.index(x, y, z)];
              if (v > zeroThreshold)
              {
                const double w = 1.0 / glm::length(glm::dvec3(dx, dy, dz) * g.spacing);
                num += w * v;
                den += w;
              }
            }
        if (den > 0.0)
        {
          out[idx] = static_cast<float>(num / den);
        }
      }
  AmbientField d = AmbientField::fromValues(g, std::move(out), field.precision());
  d.lights = field.lights;
  return d;
}
} // namespace shadowless
