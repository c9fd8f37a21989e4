// The real CT (LUNG1, .cache/data/lung1_image.nrrd; scripts/fetch_data.sh obtains it),
// read with vtkNrrdReader, shrunk 4x in-plane (128 x 128 x 48, 2.28 x 2.28 x 5 mm), fusion
// shading, anterior view, against one baseline per preset:
//   --ct FILE --preset bone   opacity 150:0 300:0.15 700:0.6 3071:0.9 per mm, white-orange
//   --ct FILE --preset skin   opacity -600:0 -400:0.1 -100:0.6 3071:0.6 per mm, skin tones
#include "AmbientFieldTestUtilities.h"

#include "vtkImageShrink3D.h"
#include "vtkNrrdReader.h"
#include "vtkRegressionTestImage.h"

#include <chrono>

namespace
{
struct Point
{
  double Value, Opacity, R, G, B;
};

vtkSmartPointer<vtkVolumeProperty> MakeCTProperty(const std::vector<Point>& points)
{
  vtkNew<vtkPiecewiseFunction> opacity;
  vtkNew<vtkColorTransferFunction> color;
  for (const Point& p : points)
  {
    opacity->AddPoint(p.Value, p.Opacity);
    color->AddRGBPoint(p.Value, p.R, p.G, p.B);
  }
  auto prop = vtkSmartPointer<vtkVolumeProperty>::New();
  prop->SetScalarOpacity(opacity);
  prop->SetColor(color);
  prop->SetInterpolationTypeToLinear();
  prop->SetScalarOpacityUnitDistance(1.0); // opacities are per mm
  return prop;
}

std::vector<Point> BonePreset()
{
  return { { 150, 0.0, 0.90, 0.55, 0.30 }, { 300, 0.15, 1.0, 0.75, 0.50 }, { 700, 0.6, 1.0, 0.95, 0.85 },
    { 3071, 0.9, 1.0, 1.0, 1.0 } };
}

std::vector<Point> SkinPreset()
{
  return { { -600, 0.0, 0.55, 0.30, 0.20 }, { -400, 0.1, 0.85, 0.55, 0.45 }, { -100, 0.6, 1.0, 0.80, 0.70 },
    { 3071, 0.6, 1.0, 1.0, 1.0 } };
}
} // namespace

int TestAmbientFieldCT(int argc, char* argv[])
{
  using namespace shadowless_test;
  const std::string file = ArgValue(argc, argv, "--ct");
  const std::string preset = ArgValue(argc, argv, "--preset", "bone");
  if (preset != "bone" && preset != "skin")
  {
    std::fprintf(stderr, "--preset must be bone or skin, not '%s'\n", preset.c_str());
    return EXIT_FAILURE;
  }
  const std::vector<Point> points = preset == "bone" ? BonePreset() : SkinPreset();
  vtkNew<vtkNrrdReader> reader;
  if (file.empty() || !reader->CanReadFile(file.c_str()))
  {
    std::fprintf(stderr, "cannot read the CT '%s' (pass --ct FILE; scripts/fetch_data.sh obtains it)\n",
      file.c_str());
    return EXIT_FAILURE;
  }
  const auto t0 = std::chrono::steady_clock::now();
  reader->SetFileName(file.c_str());
  vtkNew<vtkImageShrink3D> shrink;
  shrink->SetInputConnection(reader->GetOutputPort());
  shrink->SetShrinkFactors(4, 4, 1);
  shrink->AveragingOn();
  shrink->Update();
  const double readSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int dims[3];
  shrink->GetOutput()->GetDimensions(dims);

  auto mapper = MakeMapper();
  if (!IsOpenGLMapper(mapper))
  {
    return EXIT_FAILURE;
  }
  mapper->SetInputConnection(shrink->GetOutputPort());
  auto prop = MakeCTProperty(points);
  Scene scene(mapper, prop);
  scene.Renderer->SetBackground(0.0, 0.0, 0.0);
  scene.View(0.0, -90.0, 1.5); // anterior view, head up

  const RGBImage img = Grab(scene.Window);
  const std::size_t covered = CountForeground(img, scene.Renderer->GetBackground());
  std::printf("%s: read + shrink %.2f s -> %d x %d x %d; precompute %.3f s; %zu pixels covered\n",
    preset.c_str(), readSeconds, dims[0], dims[1], dims[2], mapper->GetLastPrecomputeSeconds(), covered);
  if (*mapper->GetLastErrorText())
  {
    std::fprintf(stderr, "render failed: %s\n", mapper->GetLastErrorText());
    return EXIT_FAILURE;
  }
  if (mapper->GetPrecomputeCount() != 1 || covered < static_cast<std::size_t>(img.Width * img.Height / 10))
  {
    std::fprintf(stderr, "expected one precompute and a visible body, got %d and %zu pixels\n",
      mapper->GetPrecomputeCount(), covered);
    return EXIT_FAILURE;
  }

  int retVal = vtkRegressionTestImageThreshold(scene.Window, ImageThreshold);
  return !retVal;
}
