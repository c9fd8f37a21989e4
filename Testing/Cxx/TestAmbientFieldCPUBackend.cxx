// RenderBackend CPU (the core's reference ray caster, drawn as an image) against the
// GPU fusion shader on the same scene as TestAmbientFieldPhantom: the mean absolute
// RGB difference must be at most 2/255 and its 99th percentile at most 8/255. Switching
// backends must not recompute the field. The CPU image is compared with its baseline.
#include "AmbientFieldTestUtilities.h"

#include "vtkRegressionTestImage.h"

int TestAmbientFieldCPUBackend(int argc, char* argv[])
{
  using namespace shadowless_test;
  auto mapper = MakeMapper();
  if (!IsOpenGLMapper(mapper))
  {
    return EXIT_FAILURE;
  }
  mapper->SetInputData(MakeShellPhantom(48));
  auto prop = MakePhantomProperty();
  Scene scene(mapper, prop);
  scene.View(30.0, 20.0, 1.8);

  mapper->SetRenderBackendToGPU();
  const RGBImage gpu = Grab(scene.Window);
  mapper->SetRenderBackendToCPU();
  const RGBImage cpu = Grab(scene.Window);
  if (*mapper->GetLastErrorText())
  {
    std::fprintf(stderr, "render failed: %s\n", mapper->GetLastErrorText());
    return EXIT_FAILURE;
  }
  if (gpu.Pixels.size() != cpu.Pixels.size() || gpu.Pixels.empty())
  {
    std::fprintf(stderr, "could not read the two images back\n");
    return EXIT_FAILURE;
  }

  std::vector<int> diff(gpu.Pixels.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < diff.size(); ++i)
  {
    diff[i] = std::abs(int(gpu.Pixels[i]) - int(cpu.Pixels[i]));
    sum += diff[i];
  }
  const double mean = sum / diff.size();
  std::vector<int> sorted = diff;
  const std::size_t k99 = static_cast<std::size_t>(std::ceil(0.99 * sorted.size())) - 1;
  std::nth_element(sorted.begin(), sorted.begin() + k99, sorted.end());
  const int p99 = sorted[k99];
  const int maxDiff = *std::max_element(diff.begin(), diff.end());
  const std::size_t covered = CountForeground(gpu, scene.Renderer->GetBackground());
  std::printf("|GPU - CPU| over RGB of %d x %d pixels (%zu covered): mean %.3f/255, "
              "99th percentile %d/255, max %d/255; precomputes %d\n",
    gpu.Width, gpu.Height, covered, mean, p99, maxDiff, mapper->GetPrecomputeCount());

  int failures = 0;
  if (covered < static_cast<std::size_t>(gpu.Width * gpu.Height / 5))
  {
    std::fprintf(stderr, "the volume covers only %zu pixels\n", covered);
    ++failures;
  }
  if (mean > 2.0)
  {
    std::fprintf(stderr, "mean difference %.3f/255 > 2/255\n", mean);
    ++failures;
  }
  if (p99 > 8)
  {
    std::fprintf(stderr, "99th percentile %d/255 > 8/255\n", p99);
    ++failures;
  }
  if (mapper->GetPrecomputeCount() != 1)
  {
    std::fprintf(stderr, "switching backends recomputed the field (%d precomputes)\n", mapper->GetPrecomputeCount());
    ++failures;
  }
  if (failures)
  {
    return EXIT_FAILURE;
  }

  int retVal = vtkRegressionTestImageThreshold(scene.Window, ImageThreshold);
  return !retVal;
}
