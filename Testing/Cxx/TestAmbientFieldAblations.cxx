// The two ablations of the fusion (Eq 15) on the phantom, each against its baseline:
//   --mode ambient      AMBIENT_ONLY: Dim2 treated as 0, only the precomputed field lights
//   --mode transmitted  TRANSMITTED_ONLY: Dim1 treated as 0, no field is computed
#include "AmbientFieldTestUtilities.h"

#include "vtkRegressionTestImage.h"

int TestAmbientFieldAblations(int argc, char* argv[])
{
  using namespace shadowless_test;
  const std::string mode = ArgValue(argc, argv, "--mode", "ambient");
  if (mode != "ambient" && mode != "transmitted")
  {
    std::fprintf(stderr, "--mode must be ambient or transmitted, not '%s'\n", mode.c_str());
    return EXIT_FAILURE;
  }
  const bool ambient = mode == "ambient";
  auto mapper = MakeMapper();
  if (!IsOpenGLMapper(mapper))
  {
    return EXIT_FAILURE;
  }
  mapper->SetInputData(MakeShellPhantom(48));
  mapper->SetShadingMode(
    ambient ? vtkAmbientFieldVolumeMapper::AMBIENT_ONLY : vtkAmbientFieldVolumeMapper::TRANSMITTED_ONLY);
  auto prop = MakePhantomProperty();
  Scene scene(mapper, prop);
  scene.View(30.0, 20.0, 1.8);

  const RGBImage img = Grab(scene.Window);
  const std::size_t covered = CountForeground(img, scene.Renderer->GetBackground());
  std::printf("%s only: precomputes %d, %zu pixels covered\n", mode.c_str(), mapper->GetPrecomputeCount(), covered);
  if (*mapper->GetLastErrorText())
  {
    std::fprintf(stderr, "render failed: %s\n", mapper->GetLastErrorText());
    return EXIT_FAILURE;
  }
  // Only the shading modes that read the field compute it.
  const int expected = ambient ? 1 : 0;
  if (mapper->GetPrecomputeCount() != expected)
  {
    std::fprintf(stderr, "%s only: expected %d precomputes, got %d\n", mode.c_str(), expected,
      mapper->GetPrecomputeCount());
    return EXIT_FAILURE;
  }
  if (covered < static_cast<std::size_t>(img.Width * img.Height / 5))
  {
    std::fprintf(stderr, "the volume covers only %zu pixels\n", covered);
    return EXIT_FAILURE;
  }

  int retVal = vtkRegressionTestImageThreshold(scene.Window, ImageThreshold);
  return !retVal;
}
