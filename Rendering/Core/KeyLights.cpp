#include "shadowless/KeyLights.h"
#include "shadowless/Enums.h"
#include "shadowless/LightRig.h"

#include "Parallel.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

bool finite(const glm::dvec3& v)
{
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
} // namespace

const char* transmittedReadingName(TransmittedReading r)
{
  return transmittedReadingSpec().nameOf(static_cast<int>(r));
}

TransmittedReading transmittedReadingFromName(const std::string& name)
{
  return static_cast<TransmittedReading>(transmittedReadingSpec().valueOf(name));
}

SurfacePoint surfacePoint(const glm::dvec3& gradient, const InterfaceWeight& interfaceWeight)
{
  SurfacePoint s;
  const double m = glm::length(gradient);
  if (std::isfinite(m) && m > 0.0)
  {
    s.normal = gradient / m;
    s.hasNormal = true;
    s.weight = interfaceWeight(m);
  }
  return s;
}

double transmittedFactor(TransmittedReading reading, const SurfacePoint& s, const glm::dvec3& toEye)
{
  if (reading == TransmittedReading::Headlight)
  {
    return 1.0;
  }
  const double c = s.hasNormal ? std::min(std::abs(glm::dot(s.normal, toEye)), 1.0) : 1.0;
  if (reading == TransmittedReading::Lambert)
  {
    return c;
  }
  // Schlick at F0 = 0: the share not reflected at the interface, 1 - g (1 - cos)^5.
  return 1.0 - s.weight * schlick(0.0, c);
}

void Material::validate() const
{
  checkRange("ambient", this->ambient, 0.0, 1.0);
  checkRange("diffuse", this->diffuse, 0.0, 1.0);
  checkRange("specular", this->specular, 0.0, 1.0);
  checkRange("specular power", this->specularPower, 0.0, 128.0);
}

LightResponse keyLightResponse(bool shade, const Material& material, const SurfacePoint& s,
  const glm::dvec3& toLight, const glm::dvec3& toEye)
{
  LightResponse r;
  if (!shade)
  {
    return r; // isotropic: every orientation receives the light alike
  }
  if (!s.hasNormal)
  {
    r.diffuse = material.ambient + material.diffuse;
    return r;
  }
  // Two-sided, as VTK lights volumes (the gradient's sign says nothing of the viewer's side).
  r.diffuse = material.ambient + material.diffuse * std::abs(glm::dot(s.normal, toLight));
  const glm::dvec3 h = toLight + toEye;
  const double hl = glm::length(h);
  if (material.specular > 0.0 && hl > 1e-12)
  {
    const double nh = std::min(std::abs(glm::dot(s.normal, h / hl)), 1.0);
    r.specular = material.specular * std::pow(nh, material.specularPower);
  }
  return r;
}

double ShadowVolume::at(const glm::dvec3& p) const
{
  const glm::dvec3 ci = this->grid.continuousIndex(p);
  int i0[3], i1[3];
  double f[3];
  for (int a = 0; a < 3; ++a)
  {
    const int n = this->grid.dims[a];
    // Clamp to edge: beyond the outer cell centres the outer values hold.
    const double c = ci[a] < 0.0 ? 0.0 : (ci[a] > n - 1 ? n - 1 : ci[a]);
    i0[a] = static_cast<int>(c);
    i1[a] = i0[a] + 1 < n ? i0[a] + 1 : n - 1;
    f[a] = c - i0[a];
  }
  const std::size_t nx = this->grid.dims[0], nxy = nx * this->grid.dims[1];
  auto v = [&](int x, int y, int z) { return static_cast<double>(this->transmittance[z * nxy + y * nx + x]); };
  const double c00 = v(i0[0], i0[1], i0[2]) + f[0] * (v(i1[0], i0[1], i0[2]) - v(i0[0], i0[1], i0[2]));
  const double c10 = v(i0[0], i1[1], i0[2]) + f[0] * (v(i1[0], i1[1], i0[2]) - v(i0[0], i1[1], i0[2]));
  const double c01 = v(i0[0], i0[1], i1[2]) + f[0] * (v(i1[0], i0[1], i1[2]) - v(i0[0], i0[1], i1[2]));
  const double c11 = v(i0[0], i1[1], i1[2]) + f[0] * (v(i1[0], i1[1], i1[2]) - v(i0[0], i1[1], i1[2]));
  const double c0 = c00 + f[1] * (c10 - c00);
  const double c1 = c01 + f[1] * (c11 - c01);
  return c0 + f[2] * (c1 - c0);
}

ClassifiedMedium classifyShadowMedium(const VolumeView& volume, const TransferTable& table, int divisor, int threads)
{
  volume.validate();
  if (table.width() < 2)
  {
    throw std::invalid_argument("transfer table is empty");
  }
  const FieldGrid grid = FieldGrid::forVolume(volume, divisor);
  return classifyMedium(volume, table, grid, divisor, detail::resolveThreads(threads));
}

ShadowVolume computeShadowVolume(const ClassifiedMedium& medium, const glm::dvec3& omega, int threads)
{
  const auto start = std::chrono::steady_clock::now();
  const double len = glm::length(omega);
  if (!finite(omega) || !(len > 0.0))
  {
    std::ostringstream msg;
    msg << "key light direction is (" << omega.x << ", " << omega.y << ", " << omega.z
        << "); it must be finite and non-zero";
    throw std::invalid_argument(msg.str());
  }
  ShadowVolume s;
  s.grid = medium.grid;
  s.omega = omega / len;
  // One collimated light whose disc covers the grid: the sweep's incident light is T.
  const LightRig rig(std::vector<glm::dvec3>{ s.omega }, limits::DiscRadiusScaleDefault, medium.grid.box());
  AmbientFieldParams params;
  params.numberOfLights = 1;
  params.f0 = 0.0;
  params.sampling = FieldSampling::SlabEntry; // the rule below, whatever the field's default
  s.transmittance.assign(medium.grid.cellCount(), 0.0f);
  EnergyAudit audit;
  // The sweep records the light entering each cell (T_up at its upstream face), not at its
  // centre: half a slab of bias towards the light, which keeps a lit surface's own cell from
  // shadowing it (measured: a lit opaque slab at 0.85 with it, 0.30 without).
  detail::sweepLights(medium, rig, params, nullptr, s.transmittance, nullptr, audit, detail::resolveThreads(threads));
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

void validateKeyLights(const std::vector<KeyLight>& lights, const FieldGrid* grid)
{
  if (lights.size() > static_cast<std::size_t>(limits::KeyLightsMax))
  {
    throw std::invalid_argument("there are " + std::to_string(lights.size()) + " key lights; at most " +
      std::to_string(limits::KeyLightsMax) + " are taken");
  }
  for (std::size_t i = 0; i < lights.size(); ++i)
  {
    const KeyLight& l = lights[i];
    const std::string name = "key light " + std::to_string(i);
    for (int c = 0; c < 3; ++c)
    {
      checkRange(name + " colour", l.color[c], 0.0, limits::DimMax);
    }
    if (l.headlight)
    {
      continue;
    }
    if (!finite(l.direction) || !(glm::length(l.direction) > 0.0))
    {
      throw std::invalid_argument(name + " has a zero or non-finite direction");
    }
    if (!l.shadow)
    {
      throw std::invalid_argument(name + " is not a headlight and has no shadow volume");
    }
    if (l.shadow->transmittance.size() != l.shadow->grid.cellCount() ||
      (grid && l.shadow->grid.dims != grid->dims))
    {
      throw std::invalid_argument(name + "'s shadow volume does not match the field grid");
    }
  }
}

glm::dvec3 directionFromAngles(double azimuth, double elevation, const glm::dvec3& toEye, const glm::dvec3& up)
{
  const glm::dvec3 e = glm::normalize(toEye);
  const glm::dvec3 u = glm::normalize(up - glm::dot(up, e) * e);
  const glm::dvec3 right = glm::cross(u, e);
  const double az = azimuth * Pi / 180.0, el = elevation * Pi / 180.0;
  return std::cos(el) * (std::cos(az) * e + std::sin(az) * right) + std::sin(el) * u;
}
} // namespace shadowless
