// One vtkOpenGLAmbientFieldVolumeMapper drawn once in each of 200 render windows, each
// destroyed after its frame: the mapper's ReleaseGraphicsResources must be called with
// every window as it goes (counted by a subclass), each frame must show the volume, and
// the process's resident memory must stay bounded (a leaked context or texture set per
// window would grow it by megabytes). Figures are printed for docs/reliability.md.
// SHADOWLESS_LONG_TESTS=1 makes it 1000 windows.
#include "../ResidentMemory.h"
#include "AmbientFieldTestUtilities.h"

#include "vtkObjectFactory.h"
#include "vtkOpenGLAmbientFieldVolumeMapper.h"

#include <cstdlib>
#include <string>
#include <vector>

namespace
{
/// Records every window it is asked to release the graphics resources of.
class CountingMapper : public vtkOpenGLAmbientFieldVolumeMapper
{
public:
  static CountingMapper* New();
  vtkTypeMacro(CountingMapper, vtkOpenGLAmbientFieldVolumeMapper);
  void ReleaseGraphicsResources(vtkWindow* window) override
  {
    this->Released.push_back(window);
    this->Superclass::ReleaseGraphicsResources(window);
  }
  std::vector<vtkWindow*> Released;
};
vtkStandardNewMacro(CountingMapper);
} // namespace

int TestAmbientFieldLifetime(int, char*[])
{
  using namespace shadowless_test;
  const char* longRun = std::getenv("SHADOWLESS_LONG_TESTS");
  const int windows = longRun && std::string(longRun) == "1" ? 1000 : 200;
  vtkNew<CountingMapper> mapper;
  mapper->SetNumberOfLights(8);
  mapper->SetInputData(MakeShellPhantom(24));
  auto prop = MakePhantomProperty();

  int failures = 0;
  std::vector<double> rss;
  const int warmUp = windows / 4;
  for (int i = 0; i < windows; ++i)
  {
    vtkWindow* drawn = nullptr;
    std::size_t covered = 0;
    {
      Scene scene(mapper, prop, 32, 32);
      scene.View(30.0, 20.0);
      const RGBImage img = Grab(scene.Window);
      covered = CountForeground(img, scene.Renderer->GetBackground());
      drawn = scene.Window;
      mapper->Released.clear();
    } // the window, its renderer and its context go here
    bool released = false;
    for (vtkWindow* w : mapper->Released)
    {
      released = released || w == drawn;
    }
    if (!released || covered == 0 || *mapper->GetLastErrorText())
    {
      std::fprintf(stderr, "window %d: released with it %d, %zu pixels covered, error '%s'\n", i,
        released ? 1 : 0, covered, mapper->GetLastErrorText());
      ++failures;
    }
    if (i + 1 == 1 || i + 1 == warmUp || (i + 1) % (windows / 4) == 0)
    {
      rss.push_back(ResidentMiB());
      std::printf("after %4d windows: resident %.1f MiB\n", i + 1, rss.back());
    }
  }
  // From the end of the warm-up (index 1) to the last sample.
  const double growth = rss.back() - rss[1];
  std::printf("%d windows, each drawn once and destroyed: ReleaseGraphicsResources called with "
              "each; resident memory grew %.2f MiB after the first %d; precomputes %d\n",
    windows, growth, warmUp, mapper->GetPrecomputeCount());
  if (growth > 16.0)
  {
    std::fprintf(stderr, "resident memory grew %.2f MiB over %d windows\n", growth, windows - warmUp);
    ++failures;
  }
  if (mapper->GetPrecomputeCount() != 1)
  {
    std::fprintf(stderr, "the field was recomputed for new windows (%d precomputes)\n",
      mapper->GetPrecomputeCount());
    ++failures;
  }
  return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
