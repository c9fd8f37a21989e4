#include "vtkHeadlessEGLRenderWindow.h"

#include "vtkHeadlessEGLObjectFactory.h"

#include "vtkObjectFactory.h"
#include "vtkRendererCollection.h"
#include "vtkVersionMacros.h"
#include "vtk_glew.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <sstream>
#include <vector>

namespace
{
// ---------------------------------------------------------------------------------------
constexpr const char* kInstallHint =
  "install the EGL runtime: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri "
  "(and the NVIDIA driver's EGL library for a GPU), or run under an X server (xvfb-run)";

std::string EGLErrorName(EGLint code)
{
  switch (code)
  {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    default:
    {
      std::ostringstream s;
      s << "0x" << std::hex << code;
      return s.str();
    }
  }
}

bool HasExtension(const char* list, const char* name)
{
  if (!list)
  {
    return false;
  }
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
  {
    const bool startOk = p == list || p[-1] == ' ';
    const bool endOk = p[n] == '\0' || p[n] == ' ';
    if (startOk && endOk)
    {
      return true;
    }
  }
  return false;
}

// The EGL entry points, resolved from libEGL.so.1 at run time.
struct EGLApi
{
  void* Library = nullptr;
  PFNEGLGETPROCADDRESSPROC GetProcAddress = nullptr;
  PFNEGLQUERYSTRINGPROC QueryString = nullptr;
  PFNEGLGETERRORPROC GetError = nullptr;
  PFNEGLINITIALIZEPROC Initialize = nullptr;
  PFNEGLTERMINATEPROC Terminate = nullptr;
  PFNEGLCHOOSECONFIGPROC ChooseConfig = nullptr;
  PFNEGLBINDAPIPROC BindAPI = nullptr;
  PFNEGLCREATECONTEXTPROC CreateContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC DestroyContext = nullptr;
  PFNEGLCREATEPBUFFERSURFACEPROC CreatePbufferSurface = nullptr;
  PFNEGLDESTROYSURFACEPROC DestroySurface = nullptr;
  PFNEGLMAKECURRENTPROC MakeCurrent = nullptr;
  PFNEGLGETCURRENTCONTEXTPROC GetCurrentContext = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC GetPlatformDisplay = nullptr;
  PFNEGLQUERYDEVICESEXTPROC QueryDevices = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC QueryDeviceString = nullptr;

  // Loads libEGL once per process; returns "" or why it failed.
  static const EGLApi& Get(std::string& error)
  {
    static EGLApi api;
    static std::string loadError = api.Load();
    error = loadError;
    return api;
  }

private:
  template <typename T>
  bool Sym(T& fn, const char* name)
  {
    fn = reinterpret_cast<T>(dlsym(this->Library, name));
    return fn != nullptr;
  }

  std::string Load()
  {
    const char* override = std::getenv("SHADOWLESS_LIBEGL"); // tests: simulate a missing lib
    const char* name = (override && *override) ? override : "libEGL.so.1";
    this->Library = dlopen(name, RTLD_NOW | RTLD_LOCAL);
    if (!this->Library)
    {
      const char* why = dlerror();
      return std::string("cannot load ") + name + " (" + (why ? why : "dlopen failed") +
        "); " + kInstallHint;
    }
    const bool ok = this->Sym(this->GetProcAddress, "eglGetProcAddress") &&
      this->Sym(this->QueryString, "eglQueryString") && this->Sym(this->GetError, "eglGetError") &&
      this->Sym(this->Initialize, "eglInitialize") && this->Sym(this->Terminate, "eglTerminate") &&
      this->Sym(this->ChooseConfig, "eglChooseConfig") && this->Sym(this->BindAPI, "eglBindAPI") &&
      this->Sym(this->CreateContext, "eglCreateContext") &&
      this->Sym(this->DestroyContext, "eglDestroyContext") &&
      this->Sym(this->CreatePbufferSurface, "eglCreatePbufferSurface") &&
      this->Sym(this->DestroySurface, "eglDestroySurface") &&
      this->Sym(this->MakeCurrent, "eglMakeCurrent") &&
      this->Sym(this->GetCurrentContext, "eglGetCurrentContext");
    if (!ok)
    {
      return std::string(name) + " lacks EGL 1.4 entry points; " + kInstallHint;
    }
    this->GetPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      this->GetProcAddress("eglGetPlatformDisplayEXT"));
    this->QueryDevices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(this->GetProcAddress("eglQueryDevicesEXT"));
    this->QueryDeviceString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      this->GetProcAddress("eglQueryDeviceStringEXT"));
    return std::string();
  }
};
}

// ---------------------------------------------------------------------------------------
struct vtkHeadlessEGLRenderWindow::EGLState
{
  const EGLApi* Api = nullptr;
  EGLDisplay Display = EGL_NO_DISPLAY;
  EGLConfig Config = nullptr;
  EGLContext Context = EGL_NO_CONTEXT;
  EGLSurface Surface = EGL_NO_SURFACE;
  int SurfaceSize[2] = { 0, 0 };
  bool Failed = false; // creation failed once: do not retry on every render
};

vtkStandardNewMacro(vtkHeadlessEGLRenderWindow);

//------------------------------------------------------------------------------
vtkHeadlessEGLRenderWindow::vtkHeadlessEGLRenderWindow()
  : DeviceIndex(-1)
  , EGL(new EGLState)
{
  this->ShowWindow = false;
  this->UseOffScreenBuffers = true;
  this->ReadyForRendering = false;
  this->OwnContext = 1;
  this->SetWindowName("Shadowless headless EGL");
}

//------------------------------------------------------------------------------
vtkHeadlessEGLRenderWindow::~vtkHeadlessEGLRenderWindow()
{
  this->Finalize();
  // vtkRenderWindow's destructor releases the renderers; they must not touch GL then.
  vtkRenderer* ren;
  vtkCollectionSimpleIterator rit;
  this->Renderers->InitTraversal(rit);
  while ((ren = this->Renderers->GetNextRenderer(rit)))
  {
    ren->SetRenderWindow(nullptr);
  }
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::IsDefaultForThisProcess()
{
  const char* force = std::getenv("SHADOWLESS_EGL");
  if (force && *force)
  {
    return std::strcmp(force, "0") != 0;
  }
  const char* display = std::getenv("DISPLAY");
  return display == nullptr || *display == '\0';
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::InstallAsDefault()
{
  vtkHeadlessEGLObjectFactory::Install();
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Fail(const std::string& message)
{
  this->LastErrorText = message;
  this->EGL->Failed = true;
  this->ReadyForRendering = false;
  vtkErrorMacro(<< message);
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::CreateContext()
{
  std::string error;
  const EGLApi& egl = EGLApi::Get(error);
  if (!error.empty())
  {
    this->Fail("headless EGL window: " + error);
    return false;
  }
  this->EGL->Api = &egl;

  const char* clientExtensions = egl.QueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!egl.GetPlatformDisplay || !HasExtension(clientExtensions, "EGL_EXT_platform_base"))
  {
    this->Fail(std::string("headless EGL window: libEGL has no EGL_EXT_platform_base, so no "
                           "display without X (client extensions: ") +
      (clientExtensions ? clientExtensions : "none") + "); " + kInstallHint);
    return false;
  }

  // Candidate displays, best first: hardware devices, software devices, surfaceless.
  struct Candidate
  {
    EGLenum Platform;
    void* Native;
    std::string Description;
  };
  std::vector<Candidate> candidates;
  std::vector<std::string> notes;
  if (egl.QueryDevices && HasExtension(clientExtensions, "EGL_EXT_platform_device"))
  {
    EGLint count = 0;
    if (egl.QueryDevices(0, nullptr, &count) && count > 0)
    {
      std::vector<EGLDeviceEXT> devices(static_cast<size_t>(count));
      egl.QueryDevices(count, devices.data(), &count);
      std::vector<Candidate> hardware, software;
      for (EGLint i = 0; i < count; ++i)
      {
        const char* ext =
          egl.QueryDeviceString ? egl.QueryDeviceString(devices[i], EGL_EXTENSIONS) : nullptr;
        const bool isSoftware = HasExtension(ext, "EGL_MESA_device_software");
        std::ostringstream d;
        d << "EGL device " << i << " of " << count << " ("
          << (isSoftware ? "Mesa software" : "hardware")
          << (ext && *ext ? std::string(": ") + ext : std::string()) << ")";
        Candidate c{ EGL_PLATFORM_DEVICE_EXT, devices[i], d.str() };
        if (this->DeviceIndex >= 0)
        {
          if (i == this->DeviceIndex)
          {
            hardware.push_back(c);
          }
          continue;
        }
        (isSoftware ? software : hardware).push_back(c);
      }
      if (this->DeviceIndex >= count)
      {
        this->Fail("headless EGL window: DeviceIndex " + std::to_string(this->DeviceIndex) +
          " is out of range: this machine has " + std::to_string(count) +
          " EGL device(s), valid indices 0 to " + std::to_string(count - 1) +
          " (or -1 for automatic)");
        return false;
      }
      candidates.insert(candidates.end(), hardware.begin(), hardware.end());
      candidates.insert(candidates.end(), software.begin(), software.end());
    }
    else
    {
      notes.push_back("eglQueryDevicesEXT found no device");
    }
  }
  if (this->DeviceIndex < 0 && HasExtension(clientExtensions, "EGL_MESA_platform_surfaceless"))
  {
    candidates.push_back(
      { EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, "EGL surfaceless (Mesa)" });
  }
  if (candidates.empty())
  {
    this->Fail(std::string("headless EGL window: libEGL offers neither the device nor the "
                           "surfaceless platform (client extensions: ") +
      (clientExtensions ? clientExtensions : "none") + "); " + kInstallHint);
    return false;
  }

  const EGLint configAttributes[] = { EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
    EGL_OPENGL_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
    EGL_DEPTH_SIZE, 24, EGL_NONE };
  // 4.5 core first (what Mesa and NVIDIA give); 3.2 core is VTK 9.2's minimum.
  const EGLint versions[][2] = { { 4, 5 }, { 3, 2 } };

  for (const Candidate& c : candidates)
  {
    EGLDisplay display = egl.GetPlatformDisplay(c.Platform, c.Native, nullptr);
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !egl.Initialize(display, &major, &minor))
    {
      notes.push_back(c.Description + ": eglInitialize failed (" + EGLErrorName(egl.GetError()) +
        ")");
      continue;
    }
    EGLConfig config = nullptr;
    EGLint numConfigs = 0;
    if (!egl.ChooseConfig(display, configAttributes, &config, 1, &numConfigs) || numConfigs < 1)
    {
      notes.push_back(c.Description + ": no pbuffer RGBA8 + depth 24 OpenGL config");
      egl.Terminate(display);
      continue;
    }
    if (!egl.BindAPI(EGL_OPENGL_API))
    {
      notes.push_back(c.Description + ": eglBindAPI(EGL_OPENGL_API) failed (" +
        EGLErrorName(egl.GetError()) + ")");
      egl.Terminate(display);
      continue;
    }
    EGLContext context = EGL_NO_CONTEXT;
    int gotMajor = 0, gotMinor = 0;
    for (const auto& v : versions)
    {
      const EGLint contextAttributes[] = { EGL_CONTEXT_MAJOR_VERSION, v[0],
        EGL_CONTEXT_MINOR_VERSION, v[1], EGL_CONTEXT_OPENGL_PROFILE_MASK,
        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE };
      context = egl.CreateContext(display, config, EGL_NO_CONTEXT, contextAttributes);
      if (context != EGL_NO_CONTEXT)
      {
        gotMajor = v[0];
        gotMinor = v[1];
        break;
      }
    }
    if (context == EGL_NO_CONTEXT)
    {
      notes.push_back(c.Description + ": no OpenGL 3.2+ core context (" +
        EGLErrorName(egl.GetError()) + ")");
      egl.Terminate(display);
      continue;
    }
    this->EGL->Display = display;
    this->EGL->Config = config;
    this->EGL->Context = context;
    if (!this->ResizePbuffer(this->Size[0] > 0 ? this->Size[0] : 300,
          this->Size[1] > 0 ? this->Size[1] : 300))
    {
      notes.push_back(c.Description + ": " + this->LastErrorText);
      egl.DestroyContext(display, context);
      egl.Terminate(display);
      this->EGL->Display = EGL_NO_DISPLAY;
      this->EGL->Context = EGL_NO_CONTEXT;
      this->LastErrorText.clear();
      continue;
    }
    std::ostringstream d;
    d << c.Description << ", EGL " << major << "." << minor << ", OpenGL " << gotMajor << "."
      << gotMinor << " core";
    this->ContextDescription = d.str();
    this->LastErrorText.clear();
    return true;
  }

  std::ostringstream why;
  why << "headless EGL window: no usable EGL display";
  for (const std::string& n : notes)
  {
    why << "; " << n;
  }
  why << "; " << kInstallHint;
  this->Fail(why.str());
  return false;
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::ResizePbuffer(int width, int height)
{
  EGLState& s = *this->EGL;
  if (s.Surface != EGL_NO_SURFACE && s.SurfaceSize[0] == width && s.SurfaceSize[1] == height)
  {
    return true;
  }
  const EGLApi& egl = *s.Api;
  const bool wasCurrent = s.Surface != EGL_NO_SURFACE && egl.GetCurrentContext() == s.Context;
  const EGLint attributes[] = { EGL_WIDTH, width, EGL_HEIGHT, height, EGL_NONE };
  EGLSurface surface = egl.CreatePbufferSurface(s.Display, s.Config, attributes);
  if (surface == EGL_NO_SURFACE)
  {
    this->LastErrorText = "eglCreatePbufferSurface(" + std::to_string(width) + "x" +
      std::to_string(height) + ") failed (" + EGLErrorName(egl.GetError()) + ")";
    return false;
  }
  if (!egl.MakeCurrent(s.Display, surface, surface, s.Context))
  {
    this->LastErrorText = "eglMakeCurrent failed (" + EGLErrorName(egl.GetError()) + ")";
    egl.DestroySurface(s.Display, surface);
    return false;
  }
  (void)wasCurrent; // the new surface is current either way: VTK renders next
  if (s.Surface != EGL_NO_SURFACE)
  {
    egl.DestroySurface(s.Display, s.Surface);
  }
  s.Surface = surface;
  s.SurfaceSize[0] = width;
  s.SurfaceSize[1] = height;
  return true;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::DestroyContext()
{
  EGLState& s = *this->EGL;
  if (s.Display == EGL_NO_DISPLAY)
  {
    return;
  }
  const EGLApi& egl = *s.Api;
  if (egl.GetCurrentContext() == s.Context)
  {
    egl.MakeCurrent(s.Display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  if (s.Surface != EGL_NO_SURFACE)
  {
    egl.DestroySurface(s.Display, s.Surface);
  }
  if (s.Context != EGL_NO_CONTEXT)
  {
    egl.DestroyContext(s.Display, s.Context);
  }
  // No eglTerminate: EGL displays are per process and shared by every window on the
  // same device; terminating one would destroy the other windows' contexts.
  s.Display = EGL_NO_DISPLAY;
  s.Context = EGL_NO_CONTEXT;
  s.Surface = EGL_NO_SURFACE;
  s.SurfaceSize[0] = s.SurfaceSize[1] = 0;
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::InitializeContext()
{
  this->Initialize();
  return this->EGL->Context != EGL_NO_CONTEXT && this->ReadyForRendering;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Initialize()
{
  if (this->EGL->Context == EGL_NO_CONTEXT)
  {
    if (this->EGL->Failed || !this->CreateContext())
    {
      return;
    }
  }
  this->MakeCurrent();
  if (!this->Initialized)
  {
    this->ReadyForRendering = true;
    this->OpenGLInit();
    if (!this->Initialized)
    {
      this->Fail("headless EGL window: VTK could not initialise OpenGL on " +
        this->ContextDescription + " (see the errors above)");
      this->DestroyContext();
      return;
    }
  }
  this->ReadyForRendering = true;
}

//------------------------------------------------------------------------------
// GLEW under EGL. Debian's libGLEW.so.2.2 is a GLX build: glewInit() first runs
// glewContextInit(), which loads every GL entry point and GLEW_VERSION_x flag (through
// glvnd's dispatch, which reaches whichever vendor's context is current, so EGL's), and
// then glxewInit(), which returns GLEW_ERROR_NO_GLX_DISPLAY because no GLX display is
// current. vtkOpenGLRenderWindow::OpenGLInitContext() treats any glewInit() failure as
// fatal: it logs "GLEW could not be initialized: Unknown error" on every render, leaves
// Initialized false (GetOpenGLVersion() says 2.0) and skips the line-width query.
//
// This override does what VTK 9.2's OpenGLInitContext() does when the context is new
// (read from vtkOpenGLRenderWindow.cxx 9.2 and its disassembly in ParaView 5.11's
// library: glewInit, the 3.1/3.2 check, Initialized = true, the line-width range query),
// accepting GLEW_ERROR_NO_GLX_DISPLAY as the GLX-only step it is, then lets the
// superclass do the rest (with Initialized set, that is only the context time stamp).
// An interposed glewInit() cannot do this in Python: extension modules are loaded with
// RTLD_NOW, so libvtkRenderingOpenGL2 binds libGLEW's glewInit before this library loads.
#if !(VTK_MAJOR_VERSION == 9 && VTK_MINOR_VERSION == 2)
#error "vtkHeadlessEGLRenderWindow::OpenGLInitContext mirrors VTK 9.2; check it against this VTK"
#endif
void vtkHeadlessEGLRenderWindow::OpenGLInitContext()
{
  if (!this->Initialized && this->IsCurrent())
  {
    constexpr GLenum kGlewErrorNoGLXDisplay = 4; // GLEW_ERROR_NO_GLX_DISPLAY (glew.h 2.x)
    const GLenum result = glewInit();
    this->GlewInitValid = result == GLEW_OK || result == kGlewErrorNoGLXDisplay;
    if (!this->GlewInitValid)
    {
      vtkErrorMacro("GLEW could not be initialized on " << this->ContextDescription << ": "
                                                        << glewGetErrorString(result));
      return;
    }
    if (!GLEW_VERSION_3_2 && !GLEW_VERSION_3_1)
    {
      vtkErrorMacro("the EGL context (" << this->ContextDescription
                                        << ") has no OpenGL 3.2: VTK 9.2 needs 3.2 or later");
      return;
    }
    this->Initialized = true;
    this->MaximumHardwareLineWidth = 1.0f;
    GLfloat range[2] = { 1.0f, 1.0f };
    glGetFloatv(this->LineSmoothing ? GL_SMOOTH_LINE_WIDTH_RANGE : GL_ALIASED_LINE_WIDTH_RANGE,
      range);
    if (glGetError() == GL_NO_ERROR)
    {
      this->MaximumHardwareLineWidth = range[1];
    }
  }
  this->Superclass::OpenGLInitContext();
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Finalize()
{
  if (this->EGL->Context != EGL_NO_CONTEXT)
  {
    this->MakeCurrent();
    if (this->IsCurrent())
    {
      this->ReleaseGraphicsResources(this);
    }
  }
  this->DestroyContext();
  this->ReadyForRendering = false;
  this->Initialized = false;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Render()
{
  if (!this->ReadyForRendering)
  {
    this->Initialize();
    if (!this->ReadyForRendering)
    {
      return; // the error was reported once, when creation failed
    }
  }
  this->Superclass::Render();
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::MakeCurrent()
{
  EGLState& s = *this->EGL;
  if (s.Context == EGL_NO_CONTEXT)
  {
    return;
  }
  if (s.Api->GetCurrentContext() != s.Context &&
    !s.Api->MakeCurrent(s.Display, s.Surface, s.Surface, s.Context))
  {
    vtkErrorMacro("eglMakeCurrent failed (" << EGLErrorName(s.Api->GetError()) << ")");
  }
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::ReleaseCurrent()
{
  EGLState& s = *this->EGL;
  if (s.Context != EGL_NO_CONTEXT && s.Api->GetCurrentContext() == s.Context)
  {
    s.Api->MakeCurrent(s.Display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
}

//------------------------------------------------------------------------------
bool vtkHeadlessEGLRenderWindow::IsCurrent()
{
  EGLState& s = *this->EGL;
  return s.Context != EGL_NO_CONTEXT && s.Api->GetCurrentContext() == s.Context;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::Frame()
{
  // VTK has resolved the frame into its own framebuffers; a pbuffer has nothing to show,
  // so there is no swap. The superclass invokes WindowFrameEvent for observers.
  this->Superclass::Frame();
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::SetSize(int width, int height)
{
  if (width <= 0 || height <= 0)
  {
    vtkErrorMacro("SetSize(" << width << ", " << height
                             << "): both sizes must be at least 1 pixel; size unchanged");
    return;
  }
  if (this->EGL->Context != EGL_NO_CONTEXT && !this->ResizePbuffer(width, height))
  {
    vtkErrorMacro("SetSize(" << width << ", " << height << "): " << this->LastErrorText
                             << "; size unchanged");
    return;
  }
  this->Superclass::SetSize(width, height);
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::SetShowWindow(bool)
{
  // Always off screen: there is no window system to show anything on.
  if (this->ShowWindow)
  {
    this->ShowWindow = false;
    this->Modified();
  }
}

//------------------------------------------------------------------------------
void* vtkHeadlessEGLRenderWindow::GetGenericContext()
{
  return this->EGL->Context;
}

//------------------------------------------------------------------------------
void* vtkHeadlessEGLRenderWindow::GetGenericDisplayId()
{
  return this->EGL->Display;
}

//------------------------------------------------------------------------------
void* vtkHeadlessEGLRenderWindow::GetGenericDrawable()
{
  return this->EGL->Surface;
}

//------------------------------------------------------------------------------
int vtkHeadlessEGLRenderWindow::SupportsOpenGL()
{
  return this->InitializeContext() ? 1 : 0;
}

//------------------------------------------------------------------------------
void vtkHeadlessEGLRenderWindow::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "DeviceIndex: " << this->DeviceIndex << "\n";
  os << indent << "ContextDescription: "
     << (this->ContextDescription.empty() ? "(none)" : this->ContextDescription) << "\n";
  os << indent << "LastErrorText: "
     << (this->LastErrorText.empty() ? "(none)" : this->LastErrorText) << "\n";
}
