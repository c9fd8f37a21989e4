// RenderCT: renders a volume file with vtkAmbientFieldVolumeMapper (fusion shading of a
// precomputed ambient light field, Yuan et al. 2024) and writes a PNG.
//
//   RenderCT INPUT OUTPUT.png [--preset bone|skin|auto] [--size N] [--shrink K]
//            [--lights N] [--elevation DEG] [--azimuth DEG] [--cpu]
//
// INPUT: .nrrd / .nhdr (vtkNrrdReader) or .mha / .mhd (vtkMetaImageReader).
// Presets: bone and skin are CT presets in Hounsfield units (opacities per mm); auto
// (the default for non-CT data) ramps opacity over the upper half of the scalar range.
// The default view is anterior for CT (elevation -90). It needs an X display: run it
// under xvfb-run -a on a headless machine.
#include "vtkAmbientFieldVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkImageData.h"
#include "vtkImageReader2.h"
#include "vtkImageShrink3D.h"
#include "vtkMetaImageReader.h"
#include "vtkNew.h"
#include "vtkNrrdReader.h"
#include "vtkPNGWriter.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace
{
bool EndsWith(const std::string& s, const char* suffix)
{
  const std::size_t n = std::strlen(suffix);
  if (s.size() < n)
  {
    return false;
  }
  for (std::size_t i = 0; i < n; ++i)
  {
    if (std::tolower(static_cast<unsigned char>(s[s.size() - n + i])) != suffix[i])
    {
      return false;
    }
  }
  return true;
}

int Usage(const char* argv0)
{
  std::fprintf(stderr,
    "usage: %s INPUT OUTPUT.png [--preset bone|skin|auto] [--size N] [--shrink K] [--lights N]\n"
    "       [--elevation DEG] [--azimuth DEG] [--cpu]\n"
    "INPUT is .nrrd/.nhdr or .mha/.mhd\n",
    argv0);
  return 2;
}

void AddPoint(vtkPiecewiseFunction* o, vtkColorTransferFunction* c, double x, double a, double r,
  double g, double b)
{
  o->AddPoint(x, a);
  c->AddRGBPoint(x, r, g, b);
}
} // namespace

int main(int argc, char* argv[])
{
  if (argc < 3)
  {
    return Usage(argv[0]);
  }
  const std::string input = argv[1];
  const std::string output = argv[2];
  std::string preset;
  int size = 512, shrinkFactor = 1, lights = 72;
  double elevation = 0.0, azimuth = 0.0;
  bool elevationGiven = false, cpu = false;
  for (int i = 3; i < argc; ++i)
  {
    const std::string a = argv[i];
    const bool hasValue = i + 1 < argc;
    if (a == "--preset" && hasValue)
      preset = argv[++i];
    else if (a == "--size" && hasValue)
      size = std::atoi(argv[++i]);
    else if (a == "--shrink" && hasValue)
      shrinkFactor = std::atoi(argv[++i]);
    else if (a == "--lights" && hasValue)
      lights = std::atoi(argv[++i]);
    else if (a == "--elevation" && hasValue)
    {
      elevation = std::atof(argv[++i]);
      elevationGiven = true;
    }
    else if (a == "--azimuth" && hasValue)
      azimuth = std::atof(argv[++i]);
    else if (a == "--cpu")
      cpu = true;
    else
      return Usage(argv[0]);
  }
  if (size < 16 || size > 4096 || shrinkFactor < 1 || shrinkFactor > 16)
  {
    std::fprintf(stderr, "--size must be 16 to 4096 and --shrink 1 to 16\n");
    return 2;
  }

  // Read.
  vtkSmartPointer<vtkImageReader2> reader;
  if (EndsWith(input, ".nrrd") || EndsWith(input, ".nhdr"))
  {
    reader = vtkSmartPointer<vtkNrrdReader>::New();
  }
  else if (EndsWith(input, ".mha") || EndsWith(input, ".mhd"))
  {
    reader = vtkSmartPointer<vtkMetaImageReader>::New();
  }
  else
  {
    std::fprintf(stderr, "%s: unknown extension (expected .nrrd, .nhdr, .mha or .mhd)\n", input.c_str());
    return 2;
  }
  if (!reader->CanReadFile(input.c_str()))
  {
    std::fprintf(stderr, "%s: cannot read it\n", input.c_str());
    return 1;
  }
  const auto t0 = std::chrono::steady_clock::now();
  reader->SetFileName(input.c_str());
  vtkNew<vtkImageShrink3D> shrink;
  shrink->SetInputConnection(reader->GetOutputPort());
  shrink->SetShrinkFactors(shrinkFactor, shrinkFactor, 1);
  shrink->AveragingOn();
  shrink->Update();
  const double loadSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  vtkImageData* image = shrink->GetOutput();
  if (!image->GetPointData()->GetScalars())
  {
    std::fprintf(stderr, "%s: no scalars\n", input.c_str());
    return 1;
  }
  double range[2];
  image->GetScalarRange(range);
  int dims[3];
  image->GetDimensions(dims);

  // Transfer functions.
  const bool looksLikeCT = range[0] <= -500.0 && range[1] >= 1000.0;
  if (preset.empty())
  {
    preset = looksLikeCT ? "bone" : "auto";
  }
  vtkNew<vtkPiecewiseFunction> opacity;
  vtkNew<vtkColorTransferFunction> color;
  if (preset == "bone")
  {
    AddPoint(opacity, color, 150, 0.0, 0.90, 0.55, 0.30);
    AddPoint(opacity, color, 300, 0.15, 1.0, 0.75, 0.50);
    AddPoint(opacity, color, 700, 0.6, 1.0, 0.95, 0.85);
    AddPoint(opacity, color, 3071, 0.9, 1.0, 1.0, 1.0);
  }
  else if (preset == "skin")
  {
    AddPoint(opacity, color, -600, 0.0, 0.55, 0.30, 0.20);
    AddPoint(opacity, color, -400, 0.1, 0.85, 0.55, 0.45);
    AddPoint(opacity, color, -100, 0.6, 1.0, 0.80, 0.70);
    AddPoint(opacity, color, 3071, 0.6, 1.0, 1.0, 1.0);
  }
  else if (preset == "auto")
  {
    const double lo = range[0], hi = range[1] > range[0] ? range[1] : range[0] + 1.0;
    AddPoint(opacity, color, lo, 0.0, 0.9, 0.6, 0.5);
    AddPoint(opacity, color, lo + 0.25 * (hi - lo), 0.0, 0.9, 0.6, 0.5);
    AddPoint(opacity, color, lo + 0.6 * (hi - lo), 0.2, 1.0, 0.8, 0.6);
    AddPoint(opacity, color, hi, 0.8, 1.0, 1.0, 0.95);
  }
  else
  {
    std::fprintf(stderr, "--preset must be bone, skin or auto, not '%s'\n", preset.c_str());
    return 2;
  }
  vtkNew<vtkVolumeProperty> prop;
  prop->SetScalarOpacity(opacity);
  prop->SetColor(color);
  prop->SetInterpolationTypeToLinear();
  prop->SetScalarOpacityUnitDistance(1.0); // opacities per dataset unit (mm for CT)

  // The mapper: New() gives the OpenGL implementation (vtk_module_autoinit in CMake).
  vtkSmartPointer<vtkAmbientFieldVolumeMapper> mapper = vtkSmartPointer<vtkAmbientFieldVolumeMapper>::New();
  if (!mapper)
  {
    std::fprintf(stderr, "vtkAmbientFieldVolumeMapper::New() returned nullptr: build with "
                         "vtk_module_autoinit(... MODULES Shadowless::RenderingVolumeOpenGL2)\n");
    return 1;
  }
  mapper->SetInputConnection(shrink->GetOutputPort());
  mapper->SetNumberOfLights(lights);
  if (cpu)
  {
    mapper->SetRenderBackendToCPU();
  }
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(prop);

  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(volume);
  renderer->SetBackground(0.0, 0.0, 0.0);
  vtkNew<vtkRenderWindow> window;
  window->SetSize(size, size);
  window->SetMultiSamples(0);
  window->OffScreenRenderingOn();
  window->AddRenderer(renderer);
  renderer->ResetCamera();
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->Azimuth(azimuth);
  camera->Elevation(elevationGiven ? elevation : (looksLikeCT ? -90.0 : 20.0));
  camera->OrthogonalizeViewUp();
  renderer->ResetCameraClippingRange();

  const auto t1 = std::chrono::steady_clock::now();
  window->Render();
  const double firstFrameSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  if (*mapper->GetLastErrorText())
  {
    std::fprintf(stderr, "render failed: %s\n", mapper->GetLastErrorText());
    return 1;
  }

  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->ShouldRerenderOff();
  grab->Update();
  vtkUnsignedCharArray* rgb = vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
  vtkIdType lit = 0;
  for (vtkIdType i = 0; rgb && i < rgb->GetNumberOfTuples(); ++i)
  {
    lit += (rgb->GetValue(3 * i) | rgb->GetValue(3 * i + 1) | rgb->GetValue(3 * i + 2)) > 2 ? 1 : 0;
  }
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputConnection(grab->GetOutputPort());
  writer->SetFileName(output.c_str());
  writer->Write();
  if (writer->GetErrorCode())
  {
    std::fprintf(stderr, "%s: could not write the PNG\n", output.c_str());
    return 1;
  }

  std::printf("mapper: %s, backend %s\n", mapper->GetClassName(), cpu ? "CPU" : "GPU");
  std::printf("input: %s, %d x %d x %d, range %g to %g, preset %s, loaded in %.3f s\n", input.c_str(),
    dims[0], dims[1], dims[2], range[0], range[1], preset.c_str(), loadSeconds);
  std::printf("precompute: %.3f s (%d lights, field %.1f MiB)\n", mapper->GetLastPrecomputeSeconds(),
    mapper->GetNumberOfLights(), mapper->GetFieldMemoryBytes() / (1024.0 * 1024.0));
  std::printf("first frame: %.3f s (precompute included); %lld of %d pixels lit\n", firstFrameSeconds,
    static_cast<long long>(lit), size * size);
  std::printf("wrote %s\n", output.c_str());
  if (lit == 0)
  {
    std::fprintf(stderr, "the image is empty: nothing of the volume is visible\n");
    return 1;
  }
  return 0;
}
