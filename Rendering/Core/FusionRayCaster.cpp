#include "shadowless/FusionRayCaster.h"
#include "shadowless/Enums.h"

#include "Parallel.h"
#include "SweepInternal.h"

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat4x4.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

glm::dvec3 rotate(const glm::dvec3& v, const glm::dvec3& axis, double degrees)
{
  const double a = degrees * Pi / 180.0;
  const glm::dvec3 k = glm::normalize(axis);
  return v * std::cos(a) + glm::cross(k, v) * std::sin(a) + k * glm::dot(k, v) * (1.0 - std::cos(a));
}
} // namespace

const char* shadingModeName(ShadingMode m)
{
  return shadingModeSpec().nameOf(static_cast<int>(m));
}

ShadingMode shadingModeFromName(const std::string& name)
{
  return static_cast<ShadingMode>(shadingModeSpec().valueOf(name));
}

Camera Camera::framing(const Box& box, double azimuth, double elevation, double viewAngle)
{
  // vtkRenderer::ResetCamera: look down -z at the centre from radius / sin(angle / 2).
  Camera c;
  c.viewAngle = viewAngle;
  c.focalPoint = box.center();
  const double radius = std::max(box.radius(), 1e-12);
  const double distance = radius / std::sin(viewAngle * Pi / 360.0);
  c.position = c.focalPoint + glm::dvec3(0.0, 0.0, distance);
  c.viewUp = glm::dvec3(0.0, 1.0, 0.0);
  c.parallelScale = radius;
  // vtkCamera::Azimuth: rotate the position about the view up through the focal point.
  c.position = c.focalPoint + rotate(c.position - c.focalPoint, c.viewUp, azimuth);
  // vtkCamera::Elevation: rotate about the axis (direction of projection x view up)
  // through the focal point. The view up turns with the position, so that +-90 degrees
  // (looking straight down the up axis) stays well defined; this equals VTK's Elevation
  // followed by OrthogonalizeViewUp wherever that is defined.
  const glm::dvec3 dop = glm::normalize(c.focalPoint - c.position);
  const glm::dvec3 axis = glm::cross(dop, c.viewUp);
  if (glm::length(axis) > 1e-12)
  {
    c.position = c.focalPoint + rotate(c.position - c.focalPoint, -axis, elevation);
    c.viewUp = glm::normalize(rotate(c.viewUp, -axis, elevation));
  }
  return c;
}

glm::dmat4 Camera::viewMatrix() const
{
  return glm::lookAt(this->position, this->focalPoint, this->viewUp);
}

glm::dmat4 Camera::projectionMatrix(double aspect, double nearZ, double farZ) const
{
  if (this->parallel)
  {
    const double h = this->parallelScale;
    return glm::ortho(-h * aspect, h * aspect, -h, h, nearZ, farZ);
  }
  return glm::perspective(this->viewAngle * Pi / 180.0, aspect, nearZ, farZ);
}

void RenderParams::validate() const
{
  std::ostringstream msg;
  if (this->width < 1 || this->height < 1 || this->width > 16384 || this->height > 16384)
  {
    msg << "image size " << this->width << "x" << this->height << " is outside 1x1 to 16384x16384";
    throw std::invalid_argument(msg.str());
  }
  checkParameter("Dim1", this->dim1);
  checkParameter("Dim2", this->dim2);
  checkParameter("SampleDistance", this->sampleDistance);
  checkParameter("EarlyTerminationThreshold", this->earlyTermination);
  for (int a = 0; a < 3; ++a)
  {
    checkRange("background", this->background[a], 0.0, 1.0);
  }
}

double resolveSampleDistance(const VolumeView& volume, double requested)
{
  if (requested > 0.0)
  {
    return requested;
  }
  // Dr = h/2 (algorithm.md 2.0), but a few samples across the thinnest extent of the
  // ray caster's domain: a slab thinner than h/2 would otherwise get none and be blank.
  const glm::dvec3 extent = volume.pointBox().size();
  const double thinnest = std::min({ extent.x, extent.y, extent.z });
  return std::min(0.5 * std::min(volume.spacing.x, volume.spacing.y),
    thinnest / limits::SamplesAcrossThinnestExtent);
}

bool shadingReadsField(ShadingMode mode, double dim1)
{
  return (mode == ShadingMode::Fusion || mode == ShadingMode::AmbientOnly) && dim1 > 0.0;
}

namespace
{
// TF lookups with GL texel-centre addressing, linear or nearest, on the step-corrected
// opacity table and the colour table (what the GPU shader samples).
struct Tables
{
  const std::vector<float>* alpha;
  const std::vector<float>* rgb;
  double r0, invRange;
  int w;
  bool linear;

  void lookup(double v, float& a, glm::vec3& c) const
  {
    const double s = (v - r0) * invRange;
    if (linear)
    {
      const double x = texelCoordinate(s, w);
      const int i = static_cast<int>(x);
      const int j = i + 1 < w ? i + 1 : w - 1;
      const float f = static_cast<float>(x - i);
      a = (*alpha)[i] + f * ((*alpha)[j] - (*alpha)[i]);
      if (a > 0.0f)
      {
        const float* ci = &(*rgb)[3 * i];
        const float* cj = &(*rgb)[3 * j];
        c = glm::vec3(ci[0] + f * (cj[0] - ci[0]), ci[1] + f * (cj[1] - ci[1]), ci[2] + f * (cj[2] - ci[2]));
      }
    }
    else
    {
      int i = static_cast<int>(std::floor(s * w));
      i = i < 0 ? 0 : (i > w - 1 ? w - 1 : i);
      a = (*alpha)[i];
      c = glm::vec3((*rgb)[3 * i], (*rgb)[3 * i + 1], (*rgb)[3 * i + 2]);
    }
  }
};

template <typename T>
double sampleNearest(const VolumeView& v, const T* data, const glm::dvec3& p)
{
  int idx[3];
  for (int a = 0; a < 3; ++a)
  {
    const double c = (p[a] - v.origin[a]) / v.spacing[a];
    int i = static_cast<int>(std::floor(c + 0.5));
    idx[a] = i < 0 ? 0 : (i >= v.dims[a] ? v.dims[a] - 1 : i);
  }
  return static_cast<double>(data[(static_cast<std::size_t>(idx[2]) * v.dims[1] + idx[1]) * v.dims[0] + idx[0]]);
}

// Slab intersection of a ray with a box; returns false on a miss.
bool intersectBox(const Box& b, const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1)
{
  t0 = -std::numeric_limits<double>::infinity();
  t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
  {
    if (std::abs(d[a]) < 1e-300)
    {
      if (o[a] < b.min[a] || o[a] > b.max[a])
      {
        return false;
      }
      continue;
    }
    double ta = (b.min[a] - o[a]) / d[a];
    double tb = (b.max[a] - o[a]) / d[a];
    if (ta > tb)
    {
      std::swap(ta, tb);
    }
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0;
}
} // namespace

glm::dmat4 matrixFromRowMajor(const double* rowMajor)
{
  glm::dmat4 m;
  for (int r = 0; r < 4; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      m[c][r] = rowMajor[4 * r + c];
    }
  }
  return m;
}

glm::dmat4 ndcToDataMatrix(const Box& box, const Camera& camera, const RenderParams& params)
{
  const double aspect = static_cast<double>(params.width) / params.height;
  const glm::dmat4 view = camera.viewMatrix();
  double nearZ = camera.nearPlane, farZ = camera.farPlane;
  if (camera.useWorldToNdc)
  {
    nearZ = 1.0;
    farZ = 2.0; // only their ratio to the ray length matters below; the matrix is used as is
  }
  else if (!(nearZ > 0.0 && farZ > nearZ))
  {
    // vtkRenderer::ResetCameraClippingRange-like: the box's depth range, widened.
    double dmin = std::numeric_limits<double>::infinity(), dmax = -dmin;
    const glm::dmat4 toData = params.worldToData;
    const glm::dmat4 toWorld = glm::inverse(toData);
    for (int q = 0; q < 8; ++q)
    {
      const glm::dvec3 pd((q & 1) ? box.max.x : box.min.x, (q & 2) ? box.max.y : box.min.y,
        (q & 4) ? box.max.z : box.min.z);
      const glm::dvec4 pw = toWorld * glm::dvec4(pd, 1.0);
      const double depth = -(view * pw).z;
      dmin = std::min(dmin, depth);
      dmax = std::max(dmax, depth);
    }
    farZ = std::max(dmax * 1.01, 1e-6);
    nearZ = std::max(dmin * 0.99, farZ * 1e-3);
  }
  const glm::dmat4 worldToNdc =
    camera.useWorldToNdc ? camera.worldToNdc : camera.projectionMatrix(aspect, nearZ, farZ) * view;
  return params.worldToData * glm::inverse(worldToNdc);
}

Image renderFusion(const VolumeView& volume, const TransferTable& table, const AmbientField* field,
  const Camera& camera, const RenderParams& params, RenderStats* stats)
{
  const auto start = std::chrono::steady_clock::now();
  volume.validate();
  params.validate();
  const bool useAmbient = shadingReadsField(params.mode, params.dim1);
  if (useAmbient && field == nullptr)
  {
    throw std::invalid_argument(
      std::string("shading mode '") + shadingModeName(params.mode) + "' with dim1 > 0 needs an ambient field");
  }
  if (table.width() < 2)
  {
    throw std::invalid_argument("transfer table is empty");
  }
  const double sd = resolveSampleDistance(volume, params.sampleDistance);
  const Box box = volume.pointBox();
  const std::vector<float> alpha = table.correctedOpacityTable(sd);
  const Tables tables{ &alpha, &table.colorTable(), table.rangeMin(), 1.0 / (table.rangeMax() - table.rangeMin()),
    table.width(), params.linearScalars };

  double dim1 = params.dim1, dim2 = params.dim2;
  if (params.mode == ShadingMode::AmbientOnly)
  {
    dim2 = 0.0;
  }
  else if (params.mode == ShadingMode::TransmittedOnly)
  {
    dim1 = 0.0;
  }
  const bool plain = params.mode == ShadingMode::PlainDVR;
  const double invNorm = 1.0 / limits::AmbientNormalisation;

  // Rays: unproject pixel centres at NDC z = -1 and 1, world -> dataset.
  const glm::dmat4 ndcToData = ndcToDataMatrix(box, camera, params);
  const bool withDepth = !params.depth.empty();
  if (withDepth && params.depth.size() != static_cast<std::size_t>(params.width) * params.height)
  {
    std::ostringstream msg;
    msg << "depth image has " << params.depth.size() << " values; the image has "
        << static_cast<std::size_t>(params.width) * params.height << " pixels";
    throw std::invalid_argument(msg.str());
  }

  Image img;
  img.width = params.width;
  img.height = params.height;
  img.rgba.assign(4 * static_cast<std::size_t>(params.width) * params.height, 0.0f);
  std::atomic<std::uint64_t> totalSamples{ 0 };
  const double threshold = params.earlyTermination;

  dispatchScalars(volume,
    [&](const auto* data)
    {
      const auto trilinear = detail::makeSampler(volume, data);
      detail::parallelFor(detail::resolveThreads(params.threads), static_cast<std::size_t>(params.height), 4,
        [&](std::size_t yb, std::size_t ye)
        {
          std::uint64_t samples = 0;
          for (std::size_t y = yb; y < ye; ++y)
          {
            for (int x = 0; x < params.width; ++x)
            {
              const double nx = (x + 0.5) * 2.0 / params.width - 1.0;
              const double ny = (y + 0.5) * 2.0 / params.height - 1.0;
              glm::dvec4 a4 = ndcToData * glm::dvec4(nx, ny, -1.0, 1.0);
              glm::dvec4 b4 = ndcToData * glm::dvec4(nx, ny, 1.0, 1.0);
              const glm::dvec3 a = glm::dvec3(a4) / a4.w;
              const glm::dvec3 b = glm::dvec3(b4) / b4.w;
              const glm::dvec3 dir = glm::normalize(b - a);
              double t0, t1;
              glm::dvec3 C(0.0);
              double A = 0.0;
              const double tmax = glm::length(b - a);
              if (intersectBox(box, a, dir, t0, t1) && t1 > 0.0)
              {
                if (t0 < 0.0)
                {
                  // Camera near plane inside the box: start on the near plane, pushed in
                  // by 0.1% of the clipping range as VTK does.
                  // (the ray is (far - near) / cos long between the planes).
                  t0 = 1e-3 * tmax;
                }
                t1 = std::min(t1, tmax);
                // Clipping planes shorten the segment; sampling restarts at the cut.
                bool clippedAway = false;
                for (const glm::dvec4& pl : params.clipPlanes)
                {
                  const double f0 = pl.x * a.x + pl.y * a.y + pl.z * a.z + pl.w;
                  const double fd = pl.x * dir.x + pl.y * dir.y + pl.z * dir.z;
                  if (fd > 0.0)
                  {
                    t0 = std::max(t0, -f0 / fd);
                  }
                  else if (fd < 0.0)
                  {
                    t1 = std::min(t1, -f0 / fd);
                  }
                  else if (f0 < 0.0)
                  {
                    clippedAway = true;
                  }
                }
                if (clippedAway)
                {
                  t1 = t0 - 1.0;
                }
                if (withDepth)
                {
                  // Opaque geometry: stop where the pixel's depth unprojects to.
                  const float dz = params.depth[y * params.width + x];
                  if (dz < 1.0f)
                  {
                    glm::dvec4 g4 = ndcToData * glm::dvec4(nx, ny, 2.0 * dz - 1.0, 1.0);
                    const glm::dvec3 g = glm::dvec3(g4) / g4.w;
                    t1 = std::min(t1, glm::dot(g - a, dir));
                  }
                }
                // First sample one full step inside (VTK), then every sd; t from the
                // step count, as the shader computes it, so both take the same samples.
                for (long k = 1;; ++k)
                {
                  const double t = t0 + static_cast<double>(k) * sd;
                  if (t > t1)
                  {
                    break;
                  }
                  const glm::dvec3 p = a + t * dir;
                  const double s = params.linearScalars ? trilinear(p) : sampleNearest(volume, data, p);
                  ++samples;
                  if (!std::isfinite(s))
                  {
                    continue; // NaN/Inf scalars are transparent
                  }
                  float alpha = 0.0f;
                  glm::vec3 c(0.0f);
                  tables.lookup(s, alpha, c);
                  if (!(alpha > 0.0f))
                  {
                    continue;
                  }
                  glm::dvec3 rgb = glm::clamp(glm::dvec3(c), 0.0, 1.0);
                  if (!plain)
                  {
                    // Eq 13 (ambient) and Eq 14 (headlight transmittance), fused by Eq 15.
                    const double ambient = useAmbient
                      ? interpolateField(*field, p, params.interpolation) * invNorm
                      : 0.0;
                    const double transmitted = 1.0 - A;
                    rgb *= dim1 * ambient + dim2 * transmitted;
                  }
                  // Eq 16, premultiplied front to back.
                  C += (1.0 - A) * alpha * rgb;
                  A += (1.0 - A) * alpha;
                  if (A > threshold)
                  {
                    break;
                  }
                }
              }
              float* px = img.pixel(x, static_cast<int>(y));
              for (int ch = 0; ch < 3; ++ch)
              {
                const double v = C[ch] + (1.0 - A) * params.background[ch];
                px[ch] = static_cast<float>(v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v));
              }
              px[3] = static_cast<float>(A);
            }
          }
          totalSamples += samples;
        });
    });
  if (stats)
  {
    stats->samples = totalSamples;
    stats->sampleDistance = sd;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return img;
}
} // namespace shadowless
