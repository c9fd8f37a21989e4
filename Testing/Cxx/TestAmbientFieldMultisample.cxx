// The mapper in a multisampled window (vtkRenderWindow's default is 8 samples): the
// geometry scene of TestAmbientFieldGeometry at MultiSamples 8 must match the same scene
// at 0, for both backends (only the sphere's silhouette may differ by antialiasing).
// This caught a real bug: the mapper's depth copy (a float depth texture) failed on the
// multisampled framebuffer ("glBlitFramebuffer(depth attachment format mismatch)") and no
// volume was drawn; the mapper now blits into a depth texture of the framebuffer's format.
#include "AmbientFieldTestUtilities.h"

#include "vtkActor.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkSphereSource.h"

namespace
{
shadowless_test::RGBImage RenderScene(int backend, int samples, std::string& error)
{
  using namespace shadowless_test;
  const int n = 48;
  const double c = 0.5 * (n - 1);
  auto mapper = MakeMapper();
  mapper->SetInputData(MakeShellPhantom(n));
  mapper->SetRenderBackend(backend);
  auto prop = MakePhantomProperty();
  Scene scene(mapper, prop);
  scene.Window->SetMultiSamples(samples);
  vtkNew<vtkSphereSource> sphere;
  sphere->SetCenter(c, c, c + 0.30 * n);
  sphere->SetRadius(0.12 * n);
  sphere->SetThetaResolution(48);
  sphere->SetPhiResolution(48);
  vtkNew<vtkPolyDataMapper> sphereMapper;
  sphereMapper->SetInputConnection(sphere->GetOutputPort());
  vtkNew<vtkActor> actor;
  actor->SetMapper(sphereMapper);
  actor->GetProperty()->SetColor(0.2, 0.4, 1.0);
  scene.Renderer->AddActor(actor);
  scene.View(0.0, 0.0, 1.8);
  RGBImage img = Grab(scene.Window);
  error = mapper->GetLastErrorText();
  return img;
}
} // namespace

int TestAmbientFieldMultisample(int, char*[])
{
  using namespace shadowless_test;
  int failures = 0;
  for (int backend : { vtkAmbientFieldVolumeMapper::GPU, vtkAmbientFieldVolumeMapper::CPU })
  {
    std::string e0, e8;
    const RGBImage single = RenderScene(backend, 0, e0);
    const RGBImage multi = RenderScene(backend, 8, e8);
    if (!e0.empty() || !e8.empty() || single.Pixels.size() != multi.Pixels.size())
    {
      std::fprintf(stderr, "render failed: '%s' '%s'\n", e0.c_str(), e8.c_str());
      return EXIT_FAILURE;
    }
    double sum = 0.0;
    for (std::size_t i = 0; i < single.Pixels.size(); ++i)
    {
      sum += std::abs(int(single.Pixels[i]) - int(multi.Pixels[i]));
    }
    const double mean = sum / single.Pixels.size();
    const double background[3] = { 0.1, 0.1, 0.15 };
    const std::size_t covered0 = CountForeground(single, background);
    const std::size_t covered8 = CountForeground(multi, background);
    std::printf("%s backend: covered %zu (0 samples) vs %zu (8 samples), mean |difference| %.3f/255\n",
      backend == vtkAmbientFieldVolumeMapper::GPU ? "GPU" : "CPU", covered0, covered8, mean);
    if (mean > 1.0 || covered8 + covered0 / 100 < covered0)
    {
      std::fprintf(stderr, "the multisampled render differs from the single-sampled one\n");
      ++failures;
    }
  }
  return failures ? EXIT_FAILURE : EXIT_SUCCESS;
}
