#include "shadowless/GradientOpacity.h"

#include "Parallel.h"
#include "SweepInternal.h"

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

std::vector<float> gradientOpacityVolume(const VolumeView& volume, const GradientOpacityTable& table, int threads)
{
  std::vector<float> out(volume.pointCount(), 1.0f);
  if (!table.enabled())
  {
    return out;
  }
  const GradientStencil stencil = GradientStencil::forVolume(volume);
  const int nx = volume.dims[0], ny = volume.dims[1];
  dispatchScalars(volume,
    [&](const auto* data)
    {
      const auto sample = detail::makeSampler(volume, data);
      detail::parallelFor(detail::resolveThreads(threads), static_cast<std::size_t>(volume.dims[2]) * ny, 4,
        [&](std::size_t b, std::size_t e)
        {
          for (std::size_t row = b; row < e; ++row)
          {
            const int j = static_cast<int>(row % ny), k = static_cast<int>(row / ny);
            for (int i = 0; i < nx; ++i)
            {
              const glm::dvec3 p = volume.origin + glm::dvec3(i, j, k) * volume.spacing;
              out[row * nx + i] = gradientOpacityAt(sample, p, stencil, table, true);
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
