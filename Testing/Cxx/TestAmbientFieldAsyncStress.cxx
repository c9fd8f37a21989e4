// The asynchronous precompute cancelled at random moments (a fixed seed): by a newer
// opacity edit, by an abort from a ProgressEvent observer, by CancelPrecompute() and by
// the mapper's destruction while its worker runs, interleaved with renders, waits and
// timer ticks of a hand-driven interactor (as test_mapper_async.py drives it). Nothing may
// crash or hang, and the last state, once its field arrives, must give the image of a
// synchronous mapper. Built with -fsanitize=thread it is the ThreadSanitizer check of the
// worker (docs/reliability.md). SHADOWLESS_LONG_TESTS=1 runs 500 steps instead of 60.
#include "AmbientFieldTestUtilities.h"

#include "vtkCallbackCommand.h"
#include "vtkCommand.h"
#include "vtkGenericRenderWindowInteractor.h"

#include <chrono>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <thread>

namespace
{
using namespace shadowless_test;
constexpr int PlatformTimer = 42;

/// A mapper with AsynchronousPrecompute in its own window, polled by a generic interactor.
struct AsyncScene
{
  vtkSmartPointer<vtkAmbientFieldVolumeMapper> Mapper;
  std::unique_ptr<Scene> View;
  vtkNew<vtkGenericRenderWindowInteractor> Interactor;
  bool AbortNext = false;
  int Aborts = 0;
  std::vector<std::string> Errors; ///< the mapper's error events (the aborts' are expected)

  AsyncScene(vtkImageData* image, vtkVolumeProperty* prop, int lights)
    : Mapper(MakeMapper(lights))
  {
    this->Mapper->SetInputData(image);
    this->Mapper->AsynchronousPrecomputeOn();
    this->View.reset(new Scene(this->Mapper, prop, 32, 32));
    this->View->View(30.0, 20.0);
    this->Interactor->SetRenderWindow(this->View->Window);
    this->Interactor->Enable();
    vtkNew<vtkCallbackCommand> createTimer;
    createTimer->SetCallback([](vtkObject* caller, unsigned long, void*, void*)
      { static_cast<vtkRenderWindowInteractor*>(caller)->SetTimerEventPlatformId(PlatformTimer); });
    this->Interactor->AddObserver(vtkCommand::CreateTimerEvent, createTimer);
    vtkNew<vtkCallbackCommand> progress;
    progress->SetClientData(this);
    progress->SetCallback([](vtkObject* caller, unsigned long, void* self, void*)
      {
        auto* s = static_cast<AsyncScene*>(self);
        if (s->AbortNext)
        {
          s->AbortNext = false;
          ++s->Aborts;
          static_cast<vtkAlgorithm*>(caller)->SetAbortExecute(1);
        }
      });
    this->Mapper->AddObserver(vtkCommand::ProgressEvent, progress);
    // An observer takes the mapper's errors (VTK then does not print them): each must be
    // an abort's.
    vtkNew<vtkCallbackCommand> errors;
    errors->SetClientData(this);
    errors->SetCallback([](vtkObject*, unsigned long, void* self, void* text)
      { static_cast<AsyncScene*>(self)->Errors.emplace_back(static_cast<const char*>(text)); });
    this->Mapper->AddObserver(vtkCommand::ErrorEvent, errors);
  }

  void Tick()
  {
    this->Interactor->SetTimerEventPlatformId(PlatformTimer);
    this->Interactor->TimerEvent();
  }
};

void SetPeakOpacity(vtkVolumeProperty* prop, double peak)
{
  vtkPiecewiseFunction* op = prop->GetScalarOpacity();
  op->RemoveAllPoints();
  op->AddPoint(0.0, 0.0);
  op->AddPoint(250.0, 0.0);
  op->AddPoint(500.0, peak);
  op->AddPoint(1000.0, 0.9);
}

/// One random action on the scene; returns its name ("+pending" when a precompute was
/// pending as it began). May replace the scene (destruction mid-precompute).
std::string Step(std::unique_ptr<AsyncScene>& s, std::mt19937& rng, vtkImageData* image,
  vtkVolumeProperty* prop, std::vector<std::string>& errors)
{
  static const char* const actions[] = { "edit", "edit", "edit", "tick", "tick", "render",
    "abort", "cancel", "wait", "destroy" };
  const std::string action = actions[std::uniform_int_distribution<int>(0, 9)(rng)];
  const bool pending = s->Mapper->IsPrecomputePending();
  if (action == "edit")
  {
    SetPeakOpacity(prop, std::uniform_real_distribution<double>(0.2, 0.9)(rng));
    s->View->Window->Render();
  }
  else if (action == "tick" || action == "abort")
  {
    s->AbortNext = action == "abort";
    std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 20)(rng)));
    s->Tick();
  }
  else if (action == "render")
  {
    s->View->Window->Render();
  }
  else if (action == "cancel")
  {
    s->Mapper->CancelPrecompute();
  }
  else if (action == "wait")
  {
    s->Mapper->WaitForPrecompute();
  }
  else
  {
    const int lights = std::uniform_int_distribution<int>(1, 4)(rng) * 64;
    errors.insert(errors.end(), s->Errors.begin(), s->Errors.end());
    s.reset(); // whatever its worker is doing
    s.reset(new AsyncScene(image, prop, lights));
  }
  return action + (pending ? "+pending" : "");
}
} // namespace

int TestAmbientFieldAsyncStress(int, char*[])
{
  const char* longRun = std::getenv("SHADOWLESS_LONG_TESTS");
  const int steps = longRun && std::string(longRun) == "1" ? 500 : 60;
  auto image = MakeShellPhantom(32);
  auto prop = MakePhantomProperty();
  std::mt19937 rng(20240611);
  auto s = std::make_unique<AsyncScene>(image, prop, 128);
  if (!IsOpenGLMapper(s->Mapper))
  {
    return EXIT_FAILURE;
  }
  std::map<std::string, int> counts;
  std::vector<std::string> errors;
  int aborts = 0;
  for (int i = 0; i < steps; ++i)
  {
    const int before = s->Aborts;
    ++counts[Step(s, rng, image, prop, errors)];
    aborts += std::max(0, s->Aborts - before);
  }
  // The last state: an edit nothing cancels, polled until its field arrives.
  s->AbortNext = false;
  SetPeakOpacity(prop, 0.5);
  s->View->Window->Render();
  const auto start = std::chrono::steady_clock::now();
  while (s->Mapper->IsPrecomputePending())
  {
    if (std::chrono::steady_clock::now() - start > std::chrono::seconds(120))
    {
      std::fprintf(stderr, "the last precompute never finished\n");
      return EXIT_FAILURE;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    s->Tick();
  }
  const RGBImage last = Grab(s->View->Window);
  const std::string error = s->Mapper->GetLastErrorText();
  errors.insert(errors.end(), s->Errors.begin(), s->Errors.end());
  auto sync = MakeMapper(s->Mapper->GetNumberOfLights());
  sync->SetInputData(image);
  Scene reference(sync, prop, 32, 32);
  reference.View(30.0, 20.0);
  const RGBImage expected = Grab(reference.Window);

  int maxDiff = 0;
  for (std::size_t i = 0; i < last.Pixels.size() && i < expected.Pixels.size(); ++i)
  {
    maxDiff = std::max(maxDiff, std::abs(int(last.Pixels[i]) - int(expected.Pixels[i])));
  }
  std::printf("%d random steps:", steps);
  for (const auto& c : counts)
  {
    std::printf(" %s %d", c.first.c_str(), c.second);
  }
  std::printf("; %d aborts fired; last image vs synchronous: max |difference| %d/255\n", aborts, maxDiff);
  int failures = 0;
  for (const std::string& e : errors)
  {
    if (e.find("the field precompute was cancelled") == std::string::npos)
    {
      std::fprintf(stderr, "an error other than an abort's: %s\n", e.c_str());
      ++failures;
    }
  }
  for (const char* needed : { "edit+pending", "cancel+pending", "destroy+pending" })
  {
    if (counts[needed] == 0)
    {
      std::fprintf(stderr, "the run never did %s: change the seed\n", needed);
      ++failures;
    }
  }
  if (aborts == 0 || !error.empty() || last.Pixels.size() != expected.Pixels.size() || maxDiff > 1)
  {
    std::fprintf(stderr, "aborts %d, error '%s', max difference %d\n", aborts, error.c_str(), maxDiff);
    ++failures;
  }
  return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
