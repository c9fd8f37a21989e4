#include "shadowless/FusionRayCaster.h"
#include "shadowless/Enums.h"
#include "shadowless/GradientOpacity.h"
#include "shadowless/Limits.h"

#include "AmbientSource.h"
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
#include <thread>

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
  if (this->width < 1 || this->height < 1 || this->width > limits::ImageSizeMax || this->height > limits::ImageSizeMax)
  {
    msg << "image size " << this->width << "x" << this->height << " is outside 1x1 to " << limits::ImageSizeMax << "x" << limits::ImageSizeMax;
    throw std::invalid_argument(msg.str());
  }
  checkParameter("Dim1", this->dim1);
  checkParameter("Dim2", this->dim2);
  checkParameter("Exposure", this->exposure);
  checkParameter("SampleDistance", this->sampleDistance);
  checkParameter("EarlyTerminationThreshold", this->earlyTermination);
  for (int a = 0; a < 3; ++a)
  {
    checkRange("background", this->background[a], 0.0, 1.0);
  }
  validateKeyLights(this->keyLights);
  this->material.validate();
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
  return std::min(0.5 * volume.inPlaneSpacing(),
    thinnest / limits::SamplesAcrossThinnestExtent);
}

bool shadingReadsField(ShadingMode mode, double dim1, BlendMode blend)
{
  return blend == BlendMode::Composite && (mode == ShadingMode::Fusion || mode == ShadingMode::AmbientOnly) &&
    dim1 > 0.0;
}

double effectiveExposure(ShadingMode mode, double exposure)
{
  return mode == ShadingMode::PlainDVR ? 1.0 : exposure;
}

namespace
{
// Classification: TF lookups with GL texel-centre addressing, linear or nearest, on the
// step-corrected opacity table and the colour table (what the GPU shader samples).
struct Tables
{
  std::vector<float> alpha;
  const std::vector<float>* rgb;
  double r0, invRange;
  int w;
  bool linear;
  const GradientOpacityTable* gradient; ///< the property's gradient opacity, when enabled
  GradientStencil stencil;

  Tables(const TransferTable& table, const VolumeView& volume, double sampleDistance, bool linearScalars)
    : alpha(table.correctedOpacityTable(sampleDistance))
    , rgb(&table.colorTable())
    , r0(table.rangeMin())
    , invRange(1.0 / (table.rangeMax() - table.rangeMin()))
    , w(table.width())
    , linear(linearScalars)
    , gradient(table.gradientOpacity().enabled() ? &table.gradientOpacity() : nullptr)
    , stencil(GradientStencil::forVolume(volume))
  {
  }

  /// The step opacity a times the gradient opacity at p, as VTK's computeLighting
  /// multiplies it (after the scalar opacity's > 0 test); false when that leaves none.
  template <typename SampleScalar>
  bool applyGradientOpacity(const SampleScalar& sampleScalar, const glm::dvec3& p, float& a) const
  {
    if (this->gradient)
    {
      a *= gradientOpacityAt(sampleScalar, p, this->stencil, *this->gradient, this->linear);
    }
    return a > 0.0f;
  }

  /// The step opacity and the clamped colour of scalar s (the shader's classify); false
  /// for a transparent sample: a NaN or Inf scalar, or no opacity.
  bool classify(double s, float& a, glm::dvec3& color) const
  {
    if (!std::isfinite(s))
    {
      return false;
    }
    glm::vec3 c(0.0f);
    this->lookup(s, a, c);
    if (!(a > 0.0f))
    {
      return false;
    }
    color = glm::clamp(glm::dvec3(c), 0.0, 1.0);
    return true;
  }

  void lookup(double v, float& a, glm::vec3& c) const
  {
    const double s = (v - r0) * invRange;
    if (linear)
    {
      const double x = texelCoordinate(s, w);
      const int i = static_cast<int>(x);
      const int j = i + 1 < w ? i + 1 : w - 1;
      const float f = static_cast<float>(x - i);
      a = alpha[i] + f * (alpha[j] - alpha[i]);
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
      a = alpha[i];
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

namespace
{
// ---- The steps of one ray, named after the hooks of shadowlessFusionFS.glsl --------

/// A ray through a pixel centre in dataset coordinates and the segment of it to sample.
struct Ray
{
  glm::dvec3 origin; ///< on the near plane
  glm::dvec3 dir;    ///< unit length
  double t0 = 0.0;   ///< the segment, as distances from origin
  double t1 = 0.0;
};

/// Entry and exit: the rays through the pixel centres, cut to the box, the clipping
/// planes and the depth of the opaque geometry.
class PixelRays
{
public:
  PixelRays(const Box& box, const Camera& camera, const RenderParams& params)
    : Params(params)
    , Bounds(box)
    , NdcToData(ndcToDataMatrix(box, camera, params))
  {
  }

  /// The ray through pixel (x, y), from the near to the far plane, cut to the volume;
  /// false when it misses the box or a clipping plane cuts all of it away.
  bool entryExit(int x, std::size_t y, Ray& ray) const
  {
    const double nx = (x + 0.5) * 2.0 / this->Params.width - 1.0;
    const double ny = (y + 0.5) * 2.0 / this->Params.height - 1.0;
    const glm::dvec3 a = this->unproject(nx, ny, -1.0);
    const glm::dvec3 b = this->unproject(nx, ny, 1.0);
    ray.origin = a;
    ray.dir = glm::normalize(b - a);
    const double tmax = glm::length(b - a);
    if (!intersectBox(this->Bounds, a, ray.dir, ray.t0, ray.t1) || ray.t1 <= 0.0)
    {
      return false;
    }
    if (ray.t0 < 0.0)
    {
      // Camera near plane inside the box: start on the near plane, pushed in by 0.1% of
      // the clipping range as VTK does (the ray is (far - near) / cos long between the planes).
      ray.t0 = 1e-3 * tmax;
    }
    ray.t1 = std::min(ray.t1, tmax);
    if (!this->clipRay(ray))
    {
      return false;
    }
    if (!this->Params.depth.empty())
    {
      this->stopAtDepth(nx, ny, this->Params.depth[y * this->Params.width + x], ray);
    }
    return true;
  }

private:
  glm::dvec3 unproject(double nx, double ny, double nz) const
  {
    const glm::dvec4 p = this->NdcToData * glm::dvec4(nx, ny, nz, 1.0);
    return glm::dvec3(p) / p.w;
  }

  /// Clipping planes shorten the segment (sampling restarts at the cut), keeping the side
  /// each normal points to; false when the ray runs parallel to a plane on its cut side.
  bool clipRay(Ray& ray) const
  {
    for (const glm::dvec4& pl : this->Params.clipPlanes)
    {
      const double f0 = pl.x * ray.origin.x + pl.y * ray.origin.y + pl.z * ray.origin.z + pl.w;
      const double fd = pl.x * ray.dir.x + pl.y * ray.dir.y + pl.z * ray.dir.z;
      if (fd > 0.0)
      {
        ray.t0 = std::max(ray.t0, -f0 / fd);
      }
      else if (fd < 0.0)
      {
        ray.t1 = std::min(ray.t1, -f0 / fd);
      }
      else if (f0 < 0.0)
      {
        return false;
      }
    }
    return true;
  }

  /// Opaque geometry: the ray stops where the pixel's window depth dz unprojects to.
  void stopAtDepth(double nx, double ny, float dz, Ray& ray) const
  {
    if (dz < 1.0f)
    {
      const glm::dvec3 g = this->unproject(nx, ny, 2.0 * dz - 1.0);
      ray.t1 = std::min(ray.t1, glm::dot(g - ray.origin, ray.dir));
    }
  }

  const RenderParams& Params;
  Box Bounds;
  glm::dmat4 NdcToData;
};

/// The field lookup: V at p over its normalisation (Eq 13, or the interpolation asked for).
class FieldAmbient : public detail::AmbientSource
{
public:
  FieldAmbient(const AmbientField& field, AmbientInterpolation interpolation)
    : Field(field)
    , Interpolation(interpolation)
  {
  }
  double ambient(const glm::dvec3& p) const override
  {
    constexpr double invNorm = 1.0 / limits::AmbientNormalisation;
    return interpolateField(this->Field, p, this->Interpolation) * invNorm;
  }

private:
  const AmbientField& Field;
  AmbientInterpolation Interpolation;
};

/// What the shading reads of a sample's neighbourhood beyond its position: the direction
/// towards the eye and, when the key lights shade or the transmitted reading needs a
/// normal, the scalar gradient.
struct SampleGeometry
{
  glm::dvec3 toEye;
  SurfacePoint surface;
};

/// The key lights' term of the fusion (KeyLights.h): sum_l col_l T_l s_l, and the
/// specular sum_l col_l T_l spec_l added outside the albedo.
struct KeyLighting
{
  const std::vector<KeyLight>* lights = nullptr;
  bool shade = false;
  Material material;

  bool any() const { return this->lights && !this->lights->empty(); }

  glm::dvec3 light(const glm::dvec3& p, double A, const SampleGeometry& g, glm::dvec3& specular) const
  {
    glm::dvec3 sum(0.0);
    for (const KeyLight& l : *this->lights)
    {
      // A headlight's shadow along the view ray is the ray's own transmittance.
      const double T = l.headlight ? 1.0 - A : l.shadow->at(p);
      const glm::dvec3 toLight = l.headlight ? g.toEye : glm::normalize(l.direction);
      const LightResponse r = keyLightResponse(this->shade, this->material, g.surface, toLight, g.toEye);
      sum += l.color * (T * r.diffuse);
      specular += l.color * (T * r.specular);
    }
    return sum;
  }
};

/// Shading: the fusion of the ambient and the transmitted light (Eqs 13 to 15), with the
/// weights the shading mode leaves, and the key lights.
struct Shading
{
  double dim1; ///< weight of the ambient light
  double dim2; ///< weight of the transmitted light
  bool plain;  ///< emission-absorption only
  const detail::AmbientSource* source; ///< null: no ambient term (shadingReadsField is false)
  TransmittedReading transmitted;
  KeyLighting keys;
  InterfaceWeight interfaceWeight;

  static Shading forParams(
    const RenderParams& params, const detail::AmbientSource* source, const InterfaceWeight& weight)
  {
    Shading s;
    s.dim1 = params.mode == ShadingMode::TransmittedOnly ? 0.0 : params.dim1;
    s.dim2 = params.mode == ShadingMode::AmbientOnly ? 0.0 : params.dim2;
    s.plain = params.mode == ShadingMode::PlainDVR;
    s.source = shadingReadsField(params.mode, params.dim1) ? source : nullptr;
    s.transmitted = params.transmitted;
    s.keys = KeyLighting{ &params.keyLights, params.shade, params.material };
    s.interfaceWeight = weight;
    return s;
  }

  /// Whether shade() reads the scalar gradient (SampleGeometry::surface).
  bool needsGradient() const
  {
    return !this->plain &&
      ((this->keys.any() && this->keys.shade) || (this->dim2 > 0.0 && this->transmitted != TransmittedReading::Headlight));
  }

  /// The ambient term Ahat at p: the source's, 0 without one.
  double ambient(const glm::dvec3& p) const { return this->source ? this->source->ambient(p) : 0.0; }

  /// The colour of the sample at p lit by the fusion (Eq 15), A being the opacity in
  /// front of it, so that 1 - A is the transmitted headlight (Eq 14).
  glm::dvec3 shade(glm::dvec3 rgb, const glm::dvec3& p, double A, const SampleGeometry& g) const
  {
    if (this->plain)
    {
      return rgb;
    }
    const double transmitted = (1.0 - A) * transmittedFactor(this->transmitted, g.surface, g.toEye);
    glm::dvec3 specular(0.0);
    const glm::dvec3 keys = this->keys.any() ? this->keys.light(p, A, g, specular) : glm::dvec3(0.0);
    return rgb * (this->dim1 * this->ambient(p) + this->dim2 * transmitted + keys) + specular;
  }
};

/// The scalar gradient at p by central differences one point spacing apart (what the
/// shader computes from its scalar texture).
template <typename SampleScalar>
glm::dvec3 scalarGradient(const SampleScalar& sampleScalar, const glm::dvec3& p, const glm::dvec3& spacing)
{
  glm::dvec3 grad;
  for (int a = 0; a < 3; ++a)
  {
    glm::dvec3 o(0.0);
    o[a] = spacing[a];
    grad[a] = (sampleScalar(p + o) - sampleScalar(p - o)) / (2.0 * spacing[a]);
  }
  return grad;
}

/// Exposure: the ray's premultiplied colour scaled once, after the ray and before the
/// background, so that A and the background stay as they are (the shader's expose()).
glm::dvec3 expose(const glm::dvec3& C, double exposure)
{
  return exposure * C;
}

/// Compositing: premultiplied front to back (Eq 16).
void composite(const glm::dvec3& rgb, float alpha, glm::dvec3& C, double& A)
{
  C += (1.0 - A) * alpha * rgb;
  A += (1.0 - A) * alpha;
}

/// The pixel: C composited over the background, clamped to [0, 1], and A.
void writePixel(const glm::dvec3& C, double A, const glm::dvec3& background, float* px)
{
  for (int ch = 0; ch < 3; ++ch)
  {
    const double v = C[ch] + (1.0 - A) * background[ch];
    px[ch] = static_cast<float>(v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v));
  }
  px[3] = static_cast<float>(A);
}

/// One render's fixed inputs and the ray loop over them.
struct FusionCaster
{
  PixelRays rays;
  Tables tables;
  Shading shading;
  double sampleDistance;
  double earlyTermination;
  double exposure; ///< effectiveExposure
  glm::dvec3 background;
  CropRegion crop; ///< samples in a region it removes are skipped (the shader's cropKeeps)
  glm::dvec3 spacing; ///< the volume's, for the gradient

  /// Samples one ray into C and A; returns the number of samples taken. The first sample
  /// is one full step inside (VTK), then every step, t from the step count as the shader
  /// computes it, so that both take the same samples; the ray terminates early once A
  /// exceeds the threshold.
  template <typename SampleScalar>
  std::uint64_t castRay(const Ray& ray, const SampleScalar& sampleScalar, glm::dvec3& C, double& A) const
  {
    std::uint64_t samples = 0;
    for (long k = 1;; ++k)
    {
      const double t = ray.t0 + static_cast<double>(k) * this->sampleDistance;
      if (t > ray.t1)
      {
        break;
      }
      const glm::dvec3 p = ray.origin + t * ray.dir;
      ++samples;
      if (!this->crop.keeps(p))
      {
        continue;
      }
      float alpha = 0.0f;
      glm::dvec3 rgb;
      if (!this->tables.classify(sampleScalar(p), alpha, rgb) ||
        !this->tables.applyGradientOpacity(sampleScalar, p, alpha))
      {
        continue;
      }
      SampleGeometry geometry{ -ray.dir, SurfacePoint{} };
      if (this->shading.needsGradient())
      {
        geometry.surface = surfacePoint(scalarGradient(sampleScalar, p, this->spacing), this->shading.interfaceWeight);
      }
      composite(this->shading.shade(rgb, p, A, geometry), alpha, C, A);
      if (A > this->earlyTermination)
      {
        break;
      }
    }
    return samples;
  }

  /// Renders image rows [yb, ye); returns the number of samples taken.
  template <typename SampleScalar>
  std::uint64_t renderRows(std::size_t yb, std::size_t ye, const SampleScalar& sampleScalar, Image& img) const
  {
    std::uint64_t samples = 0;
    for (std::size_t y = yb; y < ye; ++y)
    {
      for (int x = 0; x < img.width; ++x)
      {
        glm::dvec3 C(0.0);
        double A = 0.0;
        Ray ray;
        if (this->rays.entryExit(x, y, ray))
        {
          samples += this->castRay(ray, sampleScalar, C, A);
        }
        writePixel(expose(C, this->exposure), A, this->background, img.pixel(x, static_cast<int>(y)));
      }
    }
    return samples;
  }
};
} // namespace

void checkRenderInputs(const VolumeView& volume, const TransferTable& table, const AmbientField* field,
  const RenderParams& params)
{
  detail::checkRenderInputsButField(volume, table, params);
  if (shadingReadsField(params.mode, params.dim1) && field == nullptr)
  {
    throw std::invalid_argument(
      std::string("shading mode '") + shadingModeName(params.mode) + "' with dim1 > 0 needs an ambient field");
  }
}

void detail::checkRenderInputsButField(const VolumeView& volume, const TransferTable& table, const RenderParams& params)
{
  volume.validate();
  params.validate();
  if (table.width() < 2)
  {
    throw std::invalid_argument("transfer table is empty");
  }
  const std::size_t pixels = static_cast<std::size_t>(params.width) * params.height;
  if (!params.depth.empty() && params.depth.size() != pixels)
  {
    std::ostringstream msg;
    msg << "depth image has " << params.depth.size() << " values; the image has " << pixels << " pixels";
    throw std::invalid_argument(msg.str());
  }
}

Image renderFusion(const VolumeView& volume, const TransferTable& table, const AmbientField* field,
  const Camera& camera, const RenderParams& params, RenderStats* stats)
{
  checkRenderInputs(volume, table, field, params);
  if (field == nullptr)
  {
    return detail::renderWithAmbient(volume, table, nullptr, camera, params, stats);
  }
  const FieldAmbient lookup(*field, params.interpolation);
  return detail::renderWithAmbient(volume, table, &lookup, camera, params, stats);
}

Image detail::renderWithAmbient(const VolumeView& volume, const TransferTable& table, const AmbientSource* ambient,
  const Camera& camera, const RenderParams& params, RenderStats* stats, std::size_t rowGrain,
  const ProgressCallback& progress)
{
  const auto start = std::chrono::steady_clock::now();
  const double sd = resolveSampleDistance(volume, params.sampleDistance);
  // Only the Schlick reading reads the interface weight (a pass over the data for the range).
  const InterfaceWeight weight = params.transmitted == TransmittedReading::Schlick
    ? InterfaceWeight::forRange(volume.finiteRange()[1] - volume.finiteRange()[0])
    : InterfaceWeight{};
  const FusionCaster caster{ PixelRays(volume.pointBox(), camera, params), Tables(table, volume, sd, params.linearScalars),
    Shading::forParams(params, ambient, weight), sd, params.earlyTermination,
    effectiveExposure(params.mode, params.exposure), params.background, params.crop, volume.spacing };

  Image img;
  img.width = params.width;
  img.height = params.height;
  img.rgba.assign(4 * static_cast<std::size_t>(params.width) * params.height, 0.0f);
  std::atomic<std::uint64_t> totalSamples{ 0 };
  // Progress: rows done, reported by the calling thread (thread 0 of the team) only.
  std::atomic<std::size_t> rowsDone{ 0 };
  std::atomic<bool> cancelled{ false };
  const std::thread::id caller = std::this_thread::get_id();
  const double rows = static_cast<double>(params.height);
  dispatchScalars(volume,
    [&](const auto* data)
    {
      const auto trilinear = detail::makeSampler(volume, data);
      const auto sampleScalar = [&](const glm::dvec3& p)
      { return params.linearScalars ? trilinear(p) : sampleNearest(volume, data, p); };
      detail::parallelFor(detail::resolveThreads(params.threads), static_cast<std::size_t>(params.height), rowGrain,
        [&](std::size_t yb, std::size_t ye)
        {
          if (!progress)
          {
            totalSamples += caster.renderRows(yb, ye, sampleScalar, img);
            return;
          }
          for (std::size_t y = yb; y < ye && !cancelled.load(std::memory_order_relaxed); ++y)
          {
            totalSamples += caster.renderRows(y, y + 1, sampleScalar, img);
            const std::size_t done = ++rowsDone;
            if (std::this_thread::get_id() == caller && !progress(done / rows))
            {
              cancelled = true;
            }
          }
        });
    });
  if (cancelled || (progress && !progress(1.0)))
  {
    throw Cancelled("render cancelled");
  }
  if (stats)
  {
    stats->samples = totalSamples;
    stats->sampleDistance = sd;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return img;
}
} // namespace shadowless
