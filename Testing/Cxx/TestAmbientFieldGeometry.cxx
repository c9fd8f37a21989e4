// Opaque geometry in the same renderer as the volume must hide the volume behind it
// (the mapper clips its rays at the depth buffer). Scene: the phantom seen along -z, a
// blue sphere inside the volume's box whose front cap pokes out of the shell, so along
// the ray through the cap's centre there is only empty space (opacity 0) in front of
// the sphere and the shell's back half plus the dense core behind it.
//
// Checks, at the pixel of the cap's centre:
//   1. the pixel equals the sphere's own shaded colour (rendered without the volume)
//      within 3/255: nothing behind the sphere leaks through;
//   2. the same volume composited without depth (the volume in a second renderer layer,
//      which clears the depth buffer) differs from that colour by at least 40/255, so
//      check 1 would catch a mapper that ignores depth;
// and, far from the sphere, the image equals the volume alone. Plus the baseline image.
#include "AmbientFieldTestUtilities.h"

#include "vtkActor.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRegressionTestImage.h"
#include "vtkSphereSource.h"

namespace
{
int MaxChannelDifference(const unsigned char* a, const unsigned char* b)
{
  int d = 0;
  for (int k = 0; k < 3; ++k)
  {
    d = std::max(d, std::abs(int(a[k]) - int(b[k])));
  }
  return d;
}
} // namespace

int TestAmbientFieldGeometry(int argc, char* argv[])
{
  using namespace shadowless_test;
  const int n = 48;
  const double c = 0.5 * (n - 1);
  const double center[3] = { c, c, c + 0.30 * n };
  const double radius = 0.12 * n;

  auto mapper = MakeMapper();
  if (!IsOpenGLMapper(mapper))
  {
    return EXIT_FAILURE;
  }
  mapper->SetInputData(MakeShellPhantom(n));
  auto prop = MakePhantomProperty();
  Scene scene(mapper, prop);

  vtkNew<vtkSphereSource> sphere;
  sphere->SetCenter(center[0], center[1], center[2]);
  sphere->SetRadius(radius);
  sphere->SetThetaResolution(48);
  sphere->SetPhiResolution(48);
  vtkNew<vtkPolyDataMapper> sphereMapper;
  sphereMapper->SetInputConnection(sphere->GetOutputPort());
  vtkNew<vtkActor> actor;
  actor->SetMapper(sphereMapper);
  actor->GetProperty()->SetColor(0.2, 0.4, 1.0);
  scene.Renderer->AddActor(actor);
  scene.View(0.0, 0.0, 1.8);

  // The pixel of the cap's centre (the point of the sphere nearest the camera).
  scene.Renderer->SetWorldPoint(center[0], center[1], center[2] + radius, 1.0);
  scene.Renderer->WorldToDisplay();
  double display[3];
  scene.Renderer->GetDisplayPoint(display);
  const int px = static_cast<int>(std::floor(display[0]));
  const int py = static_cast<int>(std::floor(display[1]));
  // A pixel on the shell, well outside the sphere's silhouette.
  scene.Renderer->SetWorldPoint(c - 0.30 * n, c, c, 1.0);
  scene.Renderer->WorldToDisplay();
  scene.Renderer->GetDisplayPoint(display);
  const int far[2] = { static_cast<int>(std::floor(display[0])), static_cast<int>(std::floor(display[1])) };

  scene.Volume->VisibilityOff();
  const RGBImage sphereAlone = Grab(scene.Window);
  scene.Volume->VisibilityOn();
  actor->VisibilityOff();
  const RGBImage volumeAlone = Grab(scene.Window);
  actor->VisibilityOn();

  // What a mapper that ignored the depth buffer would draw: the volume composited over
  // the sphere (layer 1 starts with a cleared depth buffer), with the same camera.
  vtkNew<vtkRenderer> overlay;
  overlay->SetLayer(1);
  overlay->SetActiveCamera(scene.Renderer->GetActiveCamera());
  overlay->InteractiveOff();
  scene.Window->SetNumberOfLayers(2);
  scene.Window->AddRenderer(overlay);
  scene.Renderer->RemoveVolume(scene.Volume);
  overlay->AddVolume(scene.Volume);
  const RGBImage noDepth = Grab(scene.Window);
  overlay->RemoveVolume(scene.Volume);
  scene.Window->RemoveRenderer(overlay);
  scene.Window->SetNumberOfLayers(1);
  scene.Renderer->AddVolume(scene.Volume);

  const RGBImage both = Grab(scene.Window);
  if (*mapper->GetLastErrorText())
  {
    std::fprintf(stderr, "render failed: %s\n", mapper->GetLastErrorText());
    return EXIT_FAILURE;
  }

  const unsigned char* s = sphereAlone.At(px, py);
  const unsigned char* b = both.At(px, py);
  const unsigned char* nd = noDepth.At(px, py);
  const int occluded = MaxChannelDifference(b, s);
  const int leaked = MaxChannelDifference(nd, s);
  const int farDiff = MaxChannelDifference(both.At(far[0], far[1]), volumeAlone.At(far[0], far[1]));
  const int farVisible = MaxChannelDifference(volumeAlone.At(far[0], far[1]), sphereAlone.At(far[0], far[1]));
  std::printf("cap centre pixel (%d, %d): sphere alone %d %d %d, with the volume %d %d %d "
              "(max diff %d), volume without depth %d %d %d (max diff %d); shell pixel (%d, %d) diff %d (volume vs background %d)\n",
    px, py, s[0], s[1], s[2], b[0], b[1], b[2], occluded, nd[0], nd[1], nd[2], leaked, far[0], far[1], farDiff, farVisible);

  int failures = 0;
  if (s[2] < 100 || s[2] <= s[0] + 50)
  {
    std::fprintf(stderr, "the sphere is not visible (blue) at its own centre pixel\n");
    ++failures;
  }
  if (occluded > 3)
  {
    std::fprintf(stderr, "the volume behind the opaque sphere shows through (%d/255 > 3/255)\n", occluded);
    ++failures;
  }
  if (leaked < 40)
  {
    std::fprintf(stderr, "the check is not discriminating: without depth the pixel changes only %d/255\n", leaked);
    ++failures;
  }
  if (farVisible < 20)
  {
    std::fprintf(stderr, "the shell pixel (%d, %d) shows no volume\n", far[0], far[1]);
    ++failures;
  }
  if (farDiff > 1)
  {
    std::fprintf(stderr, "away from the sphere the image changed by %d/255\n", farDiff);
    ++failures;
  }
  if (failures)
  {
    return EXIT_FAILURE;
  }

  int retVal = vtkRegressionTestImageThreshold(scene.Window, ImageThreshold);
  return !retVal;
}
