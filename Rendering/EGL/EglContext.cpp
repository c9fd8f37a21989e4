#include "shadowless/gl/EglContext.h"

#define EGL_NO_X11 1 // types only: no X11 headers through eglplatform.h
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <sstream>
#include <vector>

namespace shadowless
{
namespace gl
{
namespace
{
std::string hex(unsigned v)
{
  std::ostringstream s;
  s << "0x" << std::hex << v;
  return s.str();
}

bool hasExtension(const char* list, const char* name)
{
  if (!list)
  {
    return false;
  }
  const std::size_t n = std::strlen(name);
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

template <typename F>
void lookup(void* lib, const char* name, F& f, std::string& missing)
{
  f = reinterpret_cast<F>(dlsym(lib, name));
  if (!f)
  {
    missing += missing.empty() ? name : std::string(", ") + name;
  }
}

/// The EGL entry points, from one dlopen of the library per process (Mesa's drivers do
/// not like being unloaded; EGL displays are per process anyway).
struct EglApi
{
  PFNEGLGETPROCADDRESSPROC GetProcAddress = nullptr;
  PFNEGLQUERYSTRINGPROC QueryString = nullptr;
  PFNEGLGETERRORPROC GetError = nullptr;
  PFNEGLINITIALIZEPROC Initialize = nullptr;
  PFNEGLCHOOSECONFIGPROC ChooseConfig = nullptr;
  PFNEGLBINDAPIPROC BindAPI = nullptr;
  PFNEGLCREATECONTEXTPROC CreateContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC DestroyContext = nullptr;
  PFNEGLCREATEPBUFFERSURFACEPROC CreatePbufferSurface = nullptr;
  PFNEGLDESTROYSURFACEPROC DestroySurface = nullptr;
  PFNEGLMAKECURRENTPROC MakeCurrent = nullptr;
  PFNEGLGETCURRENTCONTEXTPROC GetCurrentContext = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC GetPlatformDisplayEXT = nullptr;
  PFNEGLQUERYDEVICESEXTPROC QueryDevicesEXT = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC QueryDeviceStringEXT = nullptr;
  std::string ClientExtensions;

  /// The loaded API for `library`, or throws UnavailableError. Cached per library name
  /// (tests override it through SHADOWLESS_LIBEGL in child processes only).
  static const EglApi& get(const std::string& library)
  {
    static std::string cachedName;
    static EglApi cached;
    static std::string cachedError;
    if (cachedName != library)
    {
      cachedName = library;
      cachedError.clear();
      cached = EglApi();
      try
      {
        cached.load(library);
      }
      catch (const UnavailableError& e)
      {
        cachedError = e.what();
      }
    }
    if (!cachedError.empty())
    {
      throw UnavailableError(cachedError);
    }
    return cached;
  }

private:
  void load(const std::string& library)
  {
    dlerror();
    void* lib = dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib)
    {
      const char* e = dlerror();
      throwUnavailable(Backend::Egl, library,
        "dlopen(" + library + ") failed: " + (e ? e : "unknown error"));
    }
    std::string missing;
    lookup(lib, "eglGetProcAddress", this->GetProcAddress, missing);
    lookup(lib, "eglQueryString", this->QueryString, missing);
    lookup(lib, "eglGetError", this->GetError, missing);
    lookup(lib, "eglInitialize", this->Initialize, missing);
    lookup(lib, "eglChooseConfig", this->ChooseConfig, missing);
    lookup(lib, "eglBindAPI", this->BindAPI, missing);
    lookup(lib, "eglCreateContext", this->CreateContext, missing);
    lookup(lib, "eglDestroyContext", this->DestroyContext, missing);
    lookup(lib, "eglCreatePbufferSurface", this->CreatePbufferSurface, missing);
    lookup(lib, "eglDestroySurface", this->DestroySurface, missing);
    lookup(lib, "eglMakeCurrent", this->MakeCurrent, missing);
    lookup(lib, "eglGetCurrentContext", this->GetCurrentContext, missing);
    if (!missing.empty())
    {
      throwUnavailable(Backend::Egl, library, "it lacks " + missing);
    }
    const char* clientExt = this->QueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!clientExt)
    {
      throwUnavailable(Backend::Egl, library,
        "no client extensions (EGL error " + hex(this->GetError()) +
          "; is an EGL vendor library installed?)");
    }
    this->ClientExtensions = clientExt;
    this->GetPlatformDisplayEXT = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      this->GetProcAddress("eglGetPlatformDisplayEXT"));
    if (!this->GetPlatformDisplayEXT || !hasExtension(clientExt, "EGL_EXT_platform_base"))
    {
      throwUnavailable(Backend::Egl, library,
        std::string("no EGL_EXT_platform_base, so no display without X (client extensions: ") +
          clientExt + ")");
    }
    this->QueryDevicesEXT =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(this->GetProcAddress("eglQueryDevicesEXT"));
    this->QueryDeviceStringEXT = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      this->GetProcAddress("eglQueryDeviceStringEXT"));
  }
};

/// The checks of EglContext::create's options, before any EGL call.
void checkOptions(const EglContextOptions& o)
{
  if (o.deviceIndex < -1)
  {
    throw std::invalid_argument("EGL deviceIndex " + std::to_string(o.deviceIndex) +
      " is invalid: use -1 (automatic) or a device index from 0");
  }
  if ((o.pbufferWidth > 0) != (o.pbufferHeight > 0) || o.pbufferWidth < 0 || o.pbufferHeight < 0)
  {
    throw std::invalid_argument("EGL pbuffer size " + std::to_string(o.pbufferWidth) + "x" +
      std::to_string(o.pbufferHeight) + " is invalid: both at least 1, or both 0 for no surface");
  }
  if (o.depthBits < 0 || o.depthBits > 32)
  {
    throw std::invalid_argument(
      "EGL depthBits " + std::to_string(o.depthBits) + " is outside [0, 32]");
  }
}

/// SHADOWLESS_EGL_PLATFORM=device or surfaceless restricts the search (tests, diagnosis);
/// "" when unset.
std::string platformRestriction()
{
  const char* only = std::getenv("SHADOWLESS_EGL_PLATFORM");
  const std::string platform = only ? only : "";
  if (!platform.empty() && platform != "device" && platform != "surfaceless")
  {
    throw std::invalid_argument("SHADOWLESS_EGL_PLATFORM='" + platform +
      "' is not one of device, surfaceless (or unset for both)");
  }
  return platform;
}

/// The devices of eglQueryDevicesEXT with their extension strings.
struct DeviceList
{
  std::vector<EGLDeviceEXT> devices;
  std::vector<std::string> extensions;

  static DeviceList query(const EglApi& e)
  {
    DeviceList list;
    EGLint n = 0;
    if (e.QueryDevicesEXT(0, nullptr, &n) && n > 0)
    {
      list.devices.resize(static_cast<std::size_t>(n));
      e.QueryDevicesEXT(n, list.devices.data(), &n);
      list.devices.resize(static_cast<std::size_t>(n));
    }
    for (EGLDeviceEXT d : list.devices)
    {
      const char* de = e.QueryDeviceStringEXT ? e.QueryDeviceStringEXT(d, EGL_EXTENSIONS) : nullptr;
      list.extensions.push_back(de ? de : "");
    }
    return list;
  }

  int count() const { return static_cast<int>(this->devices.size()); }
  bool software(int i) const
  {
    return hasExtension(this->extensions[i].c_str(), "EGL_MESA_device_software");
  }

  /// The devices to try: hardware ones first, then software ones; only `deviceIndex`
  /// when it is not -1.
  std::vector<int> searchOrder(int deviceIndex) const
  {
    std::vector<int> order;
    for (int pass = 0; pass < 2; ++pass)
    {
      for (int i = 0; i < this->count(); ++i)
      {
        if (this->software(i) == (pass == 1) && (deviceIndex < 0 || deviceIndex == i))
        {
          order.push_back(i);
        }
      }
    }
    return order;
  }
};

std::string joinAttempts(const std::vector<std::string>& tried)
{
  std::string all;
  for (const std::string& t : tried)
  {
    all += (all.empty() ? "" : "; ") + t;
  }
  return all;
}
} // namespace

struct EglContext::Impl
{
  const EglApi* Egl = nullptr;
  EGLDisplay Display = EGL_NO_DISPLAY;
  EGLConfig Config = nullptr;
  EGLContext Context = EGL_NO_CONTEXT;
  EGLSurface Surface = EGL_NO_SURFACE;

  /// The device platform: the first device of the search order that gives a context
  /// fills `owner`; false (each failure in `tried`) when none does.
  bool openDevice(EglContext& owner, const EglContextOptions& o, std::vector<std::string>& tried)
  {
    const EglApi& e = *this->Egl;
    const char* clientExt = e.ClientExtensions.c_str();
    if (!e.QueryDevicesEXT || !hasExtension(clientExt, "EGL_EXT_platform_device") ||
      !hasExtension(clientExt, "EGL_EXT_device_enumeration"))
    {
      tried.push_back("no EGL_EXT_platform_device / EGL_EXT_device_enumeration");
      return false;
    }
    const DeviceList list = DeviceList::query(e);
    const int count = list.count();
    if (o.deviceIndex >= count)
    {
      throw std::invalid_argument("EGL deviceIndex " + std::to_string(o.deviceIndex) +
        " is out of range: this machine has " + std::to_string(count) +
        " EGL device(s), valid indices 0 to " + std::to_string(count - 1) +
        " (or -1 for automatic)");
    }
    for (int i : list.searchOrder(o.deviceIndex))
    {
      const std::string why = this->tryDisplay(
        e.GetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, list.devices[i], nullptr), o, owner.Major, owner.Minor);
      if (why.empty())
      {
        owner.Platform = "device";
        owner.DeviceIndex = i;
        owner.DeviceCount = count;
        owner.DeviceExtensions = list.extensions[i];
        owner.Software = list.software(i);
        return true;
      }
      tried.push_back("device " + std::to_string(i) + " [" + list.extensions[i] + "]: " + why);
    }
    if (count == 0)
    {
      tried.push_back("device platform: no devices enumerated");
    }
    return false;
  }

  /// Mesa's surfaceless platform: fills `owner` when it gives a context; false (the
  /// failure in `tried`) when not.
  bool openSurfaceless(EglContext& owner, const EglContextOptions& o, std::vector<std::string>& tried)
  {
    const EglApi& e = *this->Egl;
    if (!hasExtension(e.ClientExtensions.c_str(), "EGL_MESA_platform_surfaceless"))
    {
      tried.push_back("no EGL_MESA_platform_surfaceless");
      return false;
    }
    const std::string why = this->tryDisplay(
      e.GetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), o,
      owner.Major, owner.Minor);
    if (!why.empty())
    {
      tried.push_back("surfaceless: " + why);
      return false;
    }
    owner.Platform = "surfaceless";
    owner.Software = true;
    return true;
  }

  /// Initialise `dpy` and make a context current on it; "" on success, else why not.
  std::string tryDisplay(EGLDisplay dpy, const EglContextOptions& o, int& major, int& minor)
  {
    std::string why = this->initialise(dpy, o.pbufferWidth > 0);
    if (!why.empty())
    {
      return why;
    }
    EGLConfig config = nullptr;
    why = this->chooseConfig(dpy, o.depthBits, config);
    if (!why.empty())
    {
      return why;
    }
    EGLContext ctx = EGL_NO_CONTEXT;
    why = this->createContext(dpy, config, o.allowCore32, ctx, major, minor);
    if (!why.empty())
    {
      return why;
    }
    this->Display = dpy;
    this->Config = config;
    this->Context = ctx;
    why = this->attachSurface(o);
    if (!why.empty())
    {
      this->Egl->DestroyContext(dpy, ctx);
      this->Context = EGL_NO_CONTEXT;
    }
    return why;
  }

  /// eglInitialize, and the display's extensions the context needs; "" or why not.
  std::string initialise(EGLDisplay dpy, bool wantSurface)
  {
    const EglApi& e = *this->Egl;
    if (dpy == EGL_NO_DISPLAY)
    {
      return "no display (EGL error " + hex(e.GetError()) + ")";
    }
    EGLint eglMajor = 0, eglMinor = 0;
    if (!e.Initialize(dpy, &eglMajor, &eglMinor))
    {
      return "eglInitialize failed: EGL error " + hex(e.GetError());
    }
    const char* ext = e.QueryString(dpy, EGL_EXTENSIONS);
    if (!hasExtension(ext, "EGL_KHR_create_context"))
    {
      return "the display lacks EGL_KHR_create_context";
    }
    if (!wantSurface && !hasExtension(ext, "EGL_KHR_surfaceless_context"))
    {
      return "the display lacks EGL_KHR_surfaceless_context";
    }
    return std::string();
  }

  /// A pbuffer-capable OpenGL RGBA8 config with `depthBits`; "" or why not.
  std::string chooseConfig(EGLDisplay dpy, int depthBits, EGLConfig& config)
  {
    const EglApi& e = *this->Egl;
    // EGL_SURFACE_TYPE defaults to EGL_WINDOW_BIT, which headless displays lack.
    const EGLint configAttribs[] = { EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
      EGL_OPENGL_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
      EGL_DEPTH_SIZE, depthBits, EGL_NONE };
    EGLint count = 0;
    if (!e.ChooseConfig(dpy, configAttribs, &config, 1, &count) || count < 1)
    {
      return "no pbuffer-capable OpenGL RGBA8 config with " + std::to_string(depthBits) +
        " depth bits (eglChooseConfig: " + std::to_string(count) + " configs, EGL error " +
        hex(e.GetError()) + ")";
    }
    return std::string();
  }

  /// An OpenGL 4.5 core context, else 3.2 core when allowed; "" or why not (each refusal).
  std::string createContext(EGLDisplay dpy, EGLConfig config, bool allowCore32, EGLContext& ctx,
    int& major, int& minor)
  {
    const EglApi& e = *this->Egl;
    if (!e.BindAPI(EGL_OPENGL_API))
    {
      return "eglBindAPI(EGL_OPENGL_API) failed: EGL error " + hex(e.GetError());
    }
    std::string why;
    static const int versions[][2] = { { 4, 5 }, { 3, 2 } };
    for (const auto& v : versions)
    {
      if (v[0] == 3 && !allowCore32)
      {
        break;
      }
      const EGLint contextAttribs[] = { EGL_CONTEXT_MAJOR_VERSION, v[0], EGL_CONTEXT_MINOR_VERSION,
        v[1], EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE };
      ctx = e.CreateContext(dpy, config, EGL_NO_CONTEXT, contextAttribs);
      if (ctx != EGL_NO_CONTEXT)
      {
        major = v[0];
        minor = v[1];
        return std::string();
      }
      why += (why.empty() ? "" : "; ") + std::string("eglCreateContext (OpenGL ") +
        std::to_string(v[0]) + "." + std::to_string(v[1]) + " core) failed: EGL error " +
        hex(e.GetError());
    }
    return why;
  }

  /// Makes the new context current, on a pbuffer of the asked size or on no surface;
  /// "" or why not.
  std::string attachSurface(const EglContextOptions& o)
  {
    if (o.pbufferWidth > 0)
    {
      return this->newPbuffer(o.pbufferWidth, o.pbufferHeight);
    }
    const EglApi& e = *this->Egl;
    if (!e.MakeCurrent(this->Display, EGL_NO_SURFACE, EGL_NO_SURFACE, this->Context))
    {
      return "eglMakeCurrent without a surface failed: EGL error " + hex(e.GetError());
    }
    return std::string();
  }

  /// A pbuffer of this size, made current (replacing the old one); "" or why not.
  std::string newPbuffer(int width, int height)
  {
    const EglApi& e = *this->Egl;
    const EGLint attribs[] = { EGL_WIDTH, width, EGL_HEIGHT, height, EGL_NONE };
    EGLSurface surface = e.CreatePbufferSurface(this->Display, this->Config, attribs);
    if (surface == EGL_NO_SURFACE)
    {
      return "eglCreatePbufferSurface(" + std::to_string(width) + "x" + std::to_string(height) +
        ") failed: EGL error " + hex(e.GetError());
    }
    if (!e.MakeCurrent(this->Display, surface, surface, this->Context))
    {
      const std::string err = "eglMakeCurrent on the pbuffer failed: EGL error " + hex(e.GetError());
      e.DestroySurface(this->Display, surface);
      return err;
    }
    if (this->Surface != EGL_NO_SURFACE)
    {
      e.DestroySurface(this->Display, this->Surface);
    }
    this->Surface = surface;
    return std::string();
  }
};

EglContext::EglContext()
  : P(new Impl)
{
}

EglContext::~EglContext()
{
  const Impl& p = *this->P;
  if (p.Context == EGL_NO_CONTEXT)
  {
    return;
  }
  const EglApi& e = *p.Egl;
  if (e.GetCurrentContext() == p.Context)
  {
    e.MakeCurrent(p.Display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  if (p.Surface != EGL_NO_SURFACE)
  {
    e.DestroySurface(p.Display, p.Surface);
  }
  e.DestroyContext(p.Display, p.Context);
  // No eglTerminate: displays are per process and may hold other contexts.
}

std::unique_ptr<EglContext> EglContext::create(const EglContextOptions& o)
{
  checkOptions(o);
  const std::string platform = platformRestriction();
  const std::string library = backendLibrary(Backend::Egl);
  const EglApi& e = EglApi::get(library);
  std::unique_ptr<EglContext> ctx(new EglContext);
  ctx->Library = library;
  ctx->P->Egl = &e;
  std::vector<std::string> tried;

  // 1. The device platform: hardware devices first, then software ones.
  if (platform == "surfaceless")
  {
    tried.push_back("device platform skipped (SHADOWLESS_EGL_PLATFORM=surfaceless)");
  }
  else if (ctx->P->openDevice(*ctx, o, tried))
  {
    return ctx;
  }

  // 2. Mesa's surfaceless platform (not when one device was asked for).
  if (o.deviceIndex >= 0)
  {
    tried.push_back("surfaceless platform skipped (a device index was given)");
  }
  else if (platform == "device")
  {
    tried.push_back("surfaceless platform skipped (SHADOWLESS_EGL_PLATFORM=device)");
  }
  else if (ctx->P->openSurfaceless(*ctx, o, tried))
  {
    return ctx;
  }
  throwUnavailable(Backend::Egl, library,
    std::string("no headless display gave an OpenGL ") + (o.allowCore32 ? "3.2+" : "4.5") +
      " core context (" + joinAttempts(tried) + ")");
}

void EglContext::makeCurrent()
{
  Impl& p = *this->P;
  if (p.Egl->GetCurrentContext() == p.Context)
  {
    return;
  }
  if (!p.Egl->MakeCurrent(p.Display, p.Surface, p.Surface, p.Context))
  {
    throw std::runtime_error("eglMakeCurrent failed: EGL error " + hex(p.Egl->GetError()));
  }
}

void EglContext::releaseCurrent()
{
  Impl& p = *this->P;
  if (p.Egl->GetCurrentContext() == p.Context)
  {
    p.Egl->MakeCurrent(p.Display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
}

bool EglContext::isCurrent() const
{
  return this->P->Egl->GetCurrentContext() == this->P->Context;
}

void EglContext::resizePbuffer(int width, int height)
{
  if (width < 1 || height < 1)
  {
    throw std::invalid_argument("EGL pbuffer size " + std::to_string(width) + "x" +
      std::to_string(height) + ": both must be at least 1");
  }
  const std::string err = this->P->newPbuffer(width, height);
  if (!err.empty())
  {
    throw std::runtime_error(err);
  }
}

void* EglContext::proc(const char* name) const
{
  return reinterpret_cast<void*>(this->P->Egl->GetProcAddress(name));
}

void* EglContext::display() const
{
  return this->P->Display;
}

void* EglContext::context() const
{
  return this->P->Context;
}

void* EglContext::surface() const
{
  return this->P->Surface;
}

std::string EglContext::describe() const
{
  std::ostringstream s;
  if (this->Platform == "device")
  {
    s << "EGL device " << this->DeviceIndex << " of " << this->DeviceCount << " ("
      << (this->Software ? "Mesa software" : "hardware")
      << (this->DeviceExtensions.empty() ? std::string() : ": " + this->DeviceExtensions) << ")";
  }
  else
  {
    s << "EGL surfaceless (Mesa)";
  }
  s << ", OpenGL " << this->Major << "." << this->Minor << " core";
  return s.str();
}
} // namespace gl
} // namespace shadowless
