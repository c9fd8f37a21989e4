// Shadowless: the part of a volume that clipping planes and cropping leave (docs/mapper.md,
// "Cropping" and "Cut faces are lit"), in the volume's unrotated dataset coordinates.
//
// CropRegion is vtkVolumeMapper's cropping as vtkOpenGLGPUVolumeRayCastMapper (VTK 9.2)
// draws it: two planes per axis split the volume into 27 regions, and a sample is taken
// only when the bit of its region is set in the flags (VTK_CROP_SUBVOLUME, FENCE, CROSS,
// their inversions, or any other of the 2^27 masks). The renderers (the CPU caster and the
// fusion shader) skip the samples it removes; the precompute (classifyMedium) treats the
// region a CutRegion removes as empty, so a cut face is lit as if the data were gone.
#pragma once

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <vector>

namespace shadowless
{
struct CropRegion
{
  bool enabled = false;
  glm::dvec3 lo{ 0.0 }; ///< the lower plane of each axis (VTK's xmin, ymin, zmin)
  glm::dvec3 hi{ 0.0 }; ///< the upper plane of each axis (VTK's xmax, ymax, zmax)
  /// Bit r kept, r = rx + 3 ry + 9 rz with r_a 0 below lo, 1 in [lo, hi), 2 from hi on
  /// (VTK's CroppingRegionFlags: bit r is VTK's region r + 1).
  int flags = 0;

  /// The region of p, 0 to 26, as VTK's shader computes it (computeRegion).
  int region(const glm::dvec3& p) const
  {
    int r = 0;
    int scale = 1;
    for (int a = 0; a < 3; ++a)
    {
      r += scale * (p[a] < lo[a] ? 0 : (p[a] < hi[a] ? 1 : 2));
      scale *= 3;
    }
    return r;
  }
  /// Whether a sample at p is drawn (always, when cropping is off).
  bool keeps(const glm::dvec3& p) const { return !enabled || ((flags >> region(p)) & 1) != 0; }
};

struct CutRegion
{
  /// Clipping planes (a, b, c, d): a x + b y + c z + d >= 0 is kept.
  std::vector<glm::dvec4> planes;
  CropRegion crop;

  bool empty() const { return planes.empty() && !crop.enabled; }
  /// Whether p lies in what the planes and the cropping leave.
  bool keeps(const glm::dvec3& p) const
  {
    for (const glm::dvec4& pl : planes)
    {
      if (pl.x * p.x + pl.y * p.y + pl.z * p.z + pl.w < 0.0)
      {
        return false;
      }
    }
    return crop.keeps(p);
  }
  /// Every number that defines the region, for a cache key (empty when nothing is cut).
  std::vector<double> values() const
  {
    std::vector<double> v;
    for (const glm::dvec4& pl : planes)
    {
      v.insert(v.end(), { pl.x, pl.y, pl.z, pl.w });
    }
    if (crop.enabled)
    {
      v.insert(v.end(), { crop.lo.x, crop.lo.y, crop.lo.z, crop.hi.x, crop.hi.y, crop.hi.z,
                          static_cast<double>(crop.flags) });
    }
    return v;
  }
};
} // namespace shadowless
