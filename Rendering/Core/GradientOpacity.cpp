#include "shadowless/GradientOpacity.h"

#include "Parallel.h"
#include "SweepInternal.h"

#include <array>

namespace shadowless
{
GradientStencil GradientStencil::forVolume(const VolumeView& volume)
{
  GradientStencil s;
  const double avg = (volume.spacing.x + volume.spacing.y + volume.spacing.z) / 3.0;
  for (int a = 0; a < 3; ++a)
  {
    const int n = volume.dims[a];
    if (n < 2)
    {
      continue; // one point: both fetches clamp to it, no gradient along this axis
    }
    // VTK's in_cellStep is 1 / (extent_a): N / (N - 1) point spacings for point data,
    // one cell for cell data (vtkVolumeTexture::ComputeBounds).
    s.offset[a] = volume.spacing[a] * (volume.cellCentred ? 1.0 : n / (n - 1.0));
    s.weight[a] = avg / (2.0 * volume.spacing[a]);
  }
  return s;
}

namespace
{
/// The scalar at point (i, j, k) moved by `offset` index units along axis a, as the
/// trilinear sampler (clamped to the edges) gives it: at a point only that axis
/// interpolates, so this is the sampler's value without its other two axes' work.
template <typename T>
double shifted(const T* data, const std::array<int, 3>& dims, const std::size_t index, const int at, int a,
  double offset, std::size_t stride)
{
  const int n = dims[a];
  double c = at + offset;
  c = c < 0.0 ? 0.0 : (c > n - 1 ? n - 1 : c);
  int i0 = static_cast<int>(c);
  i0 = i0 > n - 2 ? n - 2 : i0;
  const double f = c - i0;
  const T* base = data + index - static_cast<std::size_t>(at) * stride + static_cast<std::size_t>(i0) * stride;
  const double v0 = static_cast<double>(base[0]);
  return v0 + f * (static_cast<double>(base[stride]) - v0);
}
} // namespace

std::vector<float> gradientOpacityVolume(const VolumeView& volume, const GradientOpacityTable& table, int threads)
{
  std::vector<float> out(volume.pointCount(), 1.0f);
  if (!table.enabled())
  {
    return out;
  }
  // gradientMagnitude at every point with the trilinear sampler, each axis's two fetches
  // interpolated along that axis alone (the others sit on the point).
  const GradientStencil stencil = GradientStencil::forVolume(volume);
  const std::array<int, 3>& dims = volume.dims;
  const std::size_t strides[3] = { 1, static_cast<std::size_t>(dims[0]),
    static_cast<std::size_t>(dims[0]) * dims[1] };
  const glm::dvec3 steps = stencil.offset / volume.spacing; // index units
  dispatchScalars(volume,
    [&](const auto* data)
    {
      detail::parallelFor(detail::resolveThreads(threads), static_cast<std::size_t>(dims[2]) * dims[1], 4,
        [&](std::size_t b, std::size_t e)
        {
          for (std::size_t row = b; row < e; ++row)
          {
            const int at[3] = { 0, static_cast<int>(row % dims[1]), static_cast<int>(row / dims[1]) };
            for (int i = 0; i < dims[0]; ++i)
            {
              const std::size_t index = row * dims[0] + i;
              const int here[3] = { i, at[1], at[2] };
              glm::dvec3 d(0.0);
              for (int a = 0; a < 3; ++a)
              {
                if (stencil.weight[a] > 0.0)
                {
                  d[a] = (shifted(data, dims, index, here[a], a, steps[a], strides[a]) -
                           shifted(data, dims, index, here[a], a, -steps[a], strides[a])) *
                    stencil.weight[a];
                }
              }
              out[index] = table.factor(glm::length(d), true);
            }
          }
        });
    });
  return out;
}

double gradientOpacityVolumeBytes(const VolumeView& volume)
{
  return static_cast<double>(volume.pointCount()) * sizeof(float);
}
} // namespace shadowless
