// The synthetic phantom (a translucent shell around a dense off-centre core) with the
// fusion shading (Eq 15) on the GPU backend, against a baseline image. Also checks
// that New() gives the OpenGL override and that one render precomputes the field once.
#include "AmbientFieldTestUtilities.h"

#include "vtkRegressionTestImage.h"

int TestAmbientFieldPhantom(int argc, char* argv[])
{
  using namespace shadowless_test;
  auto mapper = MakePhantomFusionMapper();
  if (!mapper)
  {
    return EXIT_FAILURE;
  }
  auto prop = MakePhantomProperty();
  Scene scene(mapper, prop);
  scene.View(PhantomAzimuth, PhantomElevation, PhantomZoom);

  const RGBImage img = Grab(scene.Window);
  const std::size_t covered = CountForeground(img, scene.Renderer->GetBackground());
  std::printf("precomputes %d in %.3f s, field %lld bytes, %zu of %d pixels covered\n",
    mapper->GetPrecomputeCount(), mapper->GetLastPrecomputeSeconds(),
    static_cast<long long>(mapper->GetFieldMemoryBytes()), covered, img.Width * img.Height);
  if (*mapper->GetLastErrorText())
  {
    std::fprintf(stderr, "render failed: %s\n", mapper->GetLastErrorText());
    return EXIT_FAILURE;
  }
  if (mapper->GetPrecomputeCount() != 1)
  {
    std::fprintf(stderr, "expected exactly one precompute, got %d\n", mapper->GetPrecomputeCount());
    return EXIT_FAILURE;
  }
  // The shell's silhouette is a disc of radius about 0.36 n + its width: a fifth of the
  // window at least (guards against an empty or all-background baseline).
  if (covered < static_cast<std::size_t>(img.Width * img.Height / 5))
  {
    std::fprintf(stderr, "the volume covers only %zu pixels\n", covered);
    return EXIT_FAILURE;
  }

  int retVal = vtkRegressionTestImageThreshold(scene.Window, ImageThreshold);
  return !retVal;
}
