// vtkHeadlessEGLRenderWindow, created explicitly (whatever DISPLAY says): VTK initialises
// fully on the EGL context (no error or warning logged, GetOpenGLVersion 3.2 or later and
// equal to what the context reports), and the phantom scene of TestAmbientFieldPhantom
// rendered in it matches that test's baseline, which was made on an X server (Xvfb):
// ctest passes -V <TestAmbientFieldPhantom.png>. Also checks the factory default:
// vtkRenderWindow::New() is the headless window exactly when IsDefaultForThisProcess().
#include "AmbientFieldTestUtilities.h"

#include "vtkHeadlessEGLRenderWindow.h"
#include "vtkObjectFactory.h"
#include "vtkOutputWindow.h"
#include "vtkRegressionTestImage.h"

namespace
{
// Counts what VTK logs, and still shows it.
class CountingOutputWindow : public vtkOutputWindow
{
public:
  static CountingOutputWindow* New();
  vtkTypeMacro(CountingOutputWindow, vtkOutputWindow);
  int Errors = 0;
  int Warnings = 0;
  void DisplayText(const char* text) override { std::fprintf(stderr, "%s", text); }
  void DisplayErrorText(const char* text) override
  {
    ++this->Errors;
    std::fprintf(stderr, "ERROR: %s", text);
  }
  void DisplayWarningText(const char* text) override
  {
    ++this->Warnings;
    std::fprintf(stderr, "WARNING: %s", text);
  }
};
vtkStandardNewMacro(CountingOutputWindow);
}

int TestHeadlessEGLRenderWindow(int argc, char* argv[])
{
  using namespace shadowless_test;
  vtkNew<CountingOutputWindow> log;
  vtkOutputWindow::SetInstance(log);

  // The factory's choice for this process.
  auto fromFactory = vtkSmartPointer<vtkRenderWindow>::New();
  const bool headlessDefault = vtkHeadlessEGLRenderWindow::IsDefaultForThisProcess();
  const bool gotHeadless = vtkHeadlessEGLRenderWindow::SafeDownCast(fromFactory) != nullptr;
  std::printf("IsDefaultForThisProcess %d, vtkRenderWindow::New() gives %s\n",
    headlessDefault ? 1 : 0, fromFactory->GetClassName());
  if (headlessDefault != gotHeadless)
  {
    std::fprintf(stderr, "the factory gave %s although IsDefaultForThisProcess() is %d\n",
      fromFactory->GetClassName(), headlessDefault ? 1 : 0);
    return EXIT_FAILURE;
  }

  vtkNew<vtkHeadlessEGLRenderWindow> window;
  window->SetSize(WindowSize, WindowSize);
  if (!window->InitializeContext())
  {
    std::fprintf(stderr, "no EGL context: %s\n", window->GetLastErrorText());
    return EXIT_FAILURE;
  }
  int major = 0, minor = 0;
  window->GetOpenGLVersion(major, minor);
  std::printf("%s; VTK sees OpenGL %d.%d\n", window->GetContextDescription(), major, minor);
  const std::string expected =
    "OpenGL " + std::to_string(major) + "." + std::to_string(minor) + " core";
  if (major * 10 + minor < 32 ||
    std::string(window->GetContextDescription()).find(expected) == std::string::npos)
  {
    std::fprintf(stderr, "GetOpenGLVersion %d.%d does not match the context (%s)\n", major,
      minor, window->GetContextDescription());
    return EXIT_FAILURE;
  }

  auto mapper = MakePhantomFusionMapper();
  if (!mapper)
  {
    return EXIT_FAILURE;
  }
  auto prop = MakePhantomProperty();
  Scene scene(mapper, prop, WindowSize, WindowSize, window);
  scene.View(PhantomAzimuth, PhantomElevation, PhantomZoom);
  const RGBImage img = Grab(scene.Window);
  const std::size_t covered = CountForeground(img, scene.Renderer->GetBackground());
  std::printf("%zu of %d pixels covered\n", covered, img.Width * img.Height);
  if (*mapper->GetLastErrorText() || covered < static_cast<std::size_t>(img.Width * img.Height / 5))
  {
    std::fprintf(stderr, "render failed (%s), %zu pixels covered\n", mapper->GetLastErrorText(),
      covered);
    return EXIT_FAILURE;
  }
  if (log->Errors || log->Warnings)
  {
    std::fprintf(stderr, "VTK logged %d errors and %d warnings on the EGL window\n", log->Errors,
      log->Warnings);
    return EXIT_FAILURE;
  }
  int retVal = vtkRegressionTestImageThreshold(scene.Window, ImageThreshold);
  vtkOutputWindow::SetInstance(nullptr);
  return !retVal;
}
