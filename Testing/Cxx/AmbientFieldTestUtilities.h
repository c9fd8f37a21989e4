// Shared pieces of the C++ regression tests: the synthetic phantom, its transfer
// functions, a small off-screen scene, read-back and argument helpers. Header-only:
// every test source of the one driver executable includes it.
#ifndef AmbientFieldTestUtilities_h
#define AmbientFieldTestUtilities_h

#include "vtkAmbientFieldVolumeMapper.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace shadowless_test
{

/// Window size of every test: small, so the suite stays fast on llvmpipe.
constexpr int WindowSize = 200;

/**
 * Image-comparison threshold for vtkRegressionTestImageThreshold. VTK 9.2's default
 * (0.15, vtkRegressionTestImage) accepts the vertically flipped phantom image, whose
 * error is about 0.097: the phantom is smooth and most of it is symmetric, so only the
 * core's position differs. 0.05 rejects that; identical renders score 0.
 */
constexpr double ImageThreshold = 0.05;

/**
 * A soft spherical shell (peak 400 at radius 0.36 n) around a dense core (peak 1000)
 * that sits off centre in x, y and z, so that no view of it is symmetric. Point data,
 * float, spacing 1, origin 0: the same phantom as Testing/Python's shell_phantom.
 */
inline vtkSmartPointer<vtkImageData> MakeShellPhantom(int n)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(n, n, n);
  image->SetSpacing(1.0, 1.0, 1.0);
  image->SetOrigin(0.0, 0.0, 0.0);
  vtkNew<vtkFloatArray> values;
  values->SetName("density");
  values->SetNumberOfTuples(static_cast<vtkIdType>(n) * n * n);
  const double c = 0.5 * (n - 1);
  const double core[3] = { c + 0.12 * n, c + 0.08 * n, c - 0.05 * n };
  vtkIdType i = 0;
  for (int z = 0; z < n; ++z)
  {
    for (int y = 0; y < n; ++y)
    {
      for (int x = 0; x < n; ++x, ++i)
      {
        const double r = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c));
        const double shell = 400.0 * std::exp(-std::pow((r - 0.36 * n) / (0.06 * n), 2));
        const double rc = std::sqrt((x - core[0]) * (x - core[0]) + (y - core[1]) * (y - core[1]) +
          (z - core[2]) * (z - core[2]));
        const double dense = 1000.0 * std::exp(-std::pow(rc / (0.15 * n), 2));
        values->SetValue(i, static_cast<float>(std::max(shell, dense)));
      }
    }
  }
  image->GetPointData()->SetScalars(values);
  return image;
}

/// Warm colours; the shell (peak 400) is translucent, the core (peak 1000) nearly opaque.
inline vtkSmartPointer<vtkVolumeProperty> MakePhantomProperty()
{
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(250.0, 0.0);
  opacity->AddPoint(400.0, 0.05);
  opacity->AddPoint(700.0, 0.4);
  opacity->AddPoint(1000.0, 0.9);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 0.9, 0.6, 0.5);
  color->AddRGBPoint(400.0, 1.0, 0.8, 0.6);
  color->AddRGBPoint(1000.0, 1.0, 1.0, 0.95);
  auto prop = vtkSmartPointer<vtkVolumeProperty>::New();
  prop->SetScalarOpacity(opacity);
  prop->SetColor(color);
  prop->SetInterpolationTypeToLinear();
  prop->SetScalarOpacityUnitDistance(1.0);
  return prop;
}

/// A mapper as the tests use it: fewer lights than the default keep the precompute short.
inline vtkSmartPointer<vtkAmbientFieldVolumeMapper> MakeMapper(int lights = 48)
{
  auto mapper = vtkSmartPointer<vtkAmbientFieldVolumeMapper>::New();
  if (mapper)
  {
    mapper->SetNumberOfLights(lights);
  }
  return mapper;
}

/**
 * New() must return the OpenGL override once the driver was built with
 * vtk_module_autoinit for Shadowless::RenderingVolumeOpenGL2. Prints why not.
 */
inline bool IsOpenGLMapper(vtkAmbientFieldVolumeMapper* mapper)
{
  if (!mapper)
  {
    std::fprintf(stderr, "vtkAmbientFieldVolumeMapper::New() returned nullptr: no override is "
                         "registered (vtk_module_autoinit missing?)\n");
    return false;
  }
  if (!mapper->IsA("vtkOpenGLAmbientFieldVolumeMapper"))
  {
    std::fprintf(stderr, "vtkAmbientFieldVolumeMapper::New() returned %s, expected "
                         "vtkOpenGLAmbientFieldVolumeMapper\n", mapper->GetClassName());
    return false;
  }
  return true;
}

/// The mapper of TestAmbientFieldPhantom (and of the EGL window's test, which compares with
/// its baseline): the 48^3 shell phantom, FUSION, GPU backend. nullptr (with a message on
/// stderr) unless New() gave the OpenGL override.
inline vtkSmartPointer<vtkAmbientFieldVolumeMapper> MakePhantomFusionMapper()
{
  auto mapper = MakeMapper();
  if (!IsOpenGLMapper(mapper))
  {
    return nullptr;
  }
  mapper->SetInputData(MakeShellPhantom(48));
  mapper->SetShadingMode(vtkAmbientFieldVolumeMapper::FUSION);
  mapper->SetRenderBackendToGPU();
  return mapper;
}

/// The camera of TestAmbientFieldPhantom's baseline.
constexpr double PhantomAzimuth = 30.0, PhantomElevation = 20.0, PhantomZoom = 1.8;

/// An off-screen window of WindowSize^2 without multisampling, holding one renderer.
struct Scene
{
  vtkNew<vtkRenderer> Renderer;
  vtkSmartPointer<vtkRenderWindow> Window; // vtkRenderWindow::New() unless one is given
  vtkNew<vtkVolume> Volume;

  Scene(vtkAmbientFieldVolumeMapper* mapper, vtkVolumeProperty* prop, int width = WindowSize,
    int height = WindowSize, vtkRenderWindow* window = nullptr)
    : Window(window ? vtkSmartPointer<vtkRenderWindow>(window)
                    : vtkSmartPointer<vtkRenderWindow>::New())
  {
    this->Volume->SetMapper(mapper);
    this->Volume->SetProperty(prop);
    this->Renderer->AddVolume(this->Volume);
    this->Renderer->SetBackground(0.1, 0.1, 0.15);
    this->Window->SetSize(width, height);
    this->Window->SetMultiSamples(0);
    this->Window->OffScreenRenderingOn();
    this->Window->AddRenderer(this->Renderer);
  }

  /// ResetCamera, then Azimuth/Elevation and OrthogonalizeViewUp.
  void View(double azimuth, double elevation, double zoom = 1.0)
  {
    this->Renderer->ResetCamera();
    vtkCamera* cam = this->Renderer->GetActiveCamera();
    cam->Azimuth(azimuth);
    cam->Elevation(elevation);
    cam->OrthogonalizeViewUp();
    cam->Zoom(zoom);
    this->Renderer->ResetCameraClippingRange();
  }
};

/// RGB pixels of the window's back buffer, rows bottom to top, after a Render().
struct RGBImage
{
  int Width = 0;
  int Height = 0;
  std::vector<unsigned char> Pixels; // 3 per pixel

  const unsigned char* At(int x, int y) const { return &this->Pixels[3 * (static_cast<std::size_t>(y) * this->Width + x)]; }
};

inline RGBImage Grab(vtkRenderWindow* window)
{
  window->Render();
  vtkNew<vtkWindowToImageFilter> w2i;
  w2i->SetInput(window);
  w2i->SetInputBufferTypeToRGB();
  w2i->ReadFrontBufferOff();
  w2i->ShouldRerenderOff();
  w2i->Update();
  vtkImageData* out = w2i->GetOutput();
  int dims[3];
  out->GetDimensions(dims);
  vtkUnsignedCharArray* a = vtkUnsignedCharArray::SafeDownCast(out->GetPointData()->GetScalars());
  RGBImage img;
  img.Width = dims[0];
  img.Height = dims[1];
  if (a && a->GetNumberOfComponents() == 3)
  {
    img.Pixels.assign(a->GetPointer(0), a->GetPointer(0) + 3 * static_cast<std::size_t>(dims[0]) * dims[1]);
  }
  return img;
}

/// Pixels that differ from the background (any channel more than 2 levels off).
inline std::size_t CountForeground(const RGBImage& img, const double background[3])
{
  std::size_t count = 0;
  for (std::size_t i = 0; i + 2 < img.Pixels.size(); i += 3)
  {
    for (int k = 0; k < 3; ++k)
    {
      if (std::abs(img.Pixels[i + k] - 255.0 * background[k]) > 2.5)
      {
        ++count;
        break;
      }
    }
  }
  return count;
}

/// The value after `name` on the command line, or `fallback`.
inline std::string ArgValue(int argc, char* argv[], const char* name, const char* fallback = "")
{
  for (int i = 0; i + 1 < argc; ++i)
  {
    if (std::strcmp(argv[i], name) == 0)
    {
      return argv[i + 1];
    }
  }
  return fallback;
}

} // namespace shadowless_test

#endif
