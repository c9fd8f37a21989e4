// Headless contexts without a link-time GL, EGL or OSMesa dependency (docs/headless.md):
// the libraries are opened with dlopen and every entry point is looked up at run time.
#include "Context.h"

#define EGL_NO_X11 1 // types only: no X11 headers through eglplatform.h
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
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

/// dlopen, kept open for the process (Mesa's drivers do not like being unloaded).
void* openLibrary(const std::string& name, std::string& error)
{
  dlerror();
  void* h = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h)
  {
    const char* e = dlerror();
    error = "dlopen(" + name + ") failed: " + (e ? e : "unknown error");
  }
  return h;
}

[[noreturn]] void unavailable(Backend b, const std::string& library, const std::string& what)
{
  std::ostringstream msg;
  msg << backendName(b) << " backend unavailable (" << library << "): " << what << ". Install the Debian packages "
      << backendPackages(b) << (b == Backend::Egl ? " (or an NVIDIA driver with its EGL vendor library)" : "")
      << ", or choose another backend";
  throw UnavailableError(msg.str());
}

// ---- EGL --------------------------------------------------------------------------------
struct EglApi
{
  PFNEGLGETPROCADDRESSPROC GetProcAddress = nullptr;
  PFNEGLQUERYSTRINGPROC QueryString = nullptr;
  PFNEGLGETERRORPROC GetError = nullptr;
  PFNEGLINITIALIZEPROC Initialize = nullptr;
  PFNEGLTERMINATEPROC Terminate = nullptr;
  PFNEGLCHOOSECONFIGPROC ChooseConfig = nullptr;
  PFNEGLBINDAPIPROC BindAPI = nullptr;
  PFNEGLCREATECONTEXTPROC CreateContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC DestroyContext = nullptr;
  PFNEGLMAKECURRENTPROC MakeCurrent = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC GetPlatformDisplayEXT = nullptr;
  PFNEGLQUERYDEVICESEXTPROC QueryDevicesEXT = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC QueryDeviceStringEXT = nullptr;
};

class EglContext : public detail::Context
{
public:
  EglApi egl;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;

  ~EglContext() override
  {
    if (this->context != EGL_NO_CONTEXT)
    {
      if (this->egl.MakeCurrent)
      {
        this->egl.MakeCurrent(this->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      }
      this->egl.DestroyContext(this->display, this->context);
    }
    // No eglTerminate: displays are per process and may hold another Host's context.
  }
  void makeCurrent() override
  {
    if (!this->egl.MakeCurrent(this->display, EGL_NO_SURFACE, EGL_NO_SURFACE, this->context))
    {
      throw std::runtime_error("eglMakeCurrent failed: EGL error " + hex(this->egl.GetError()));
    }
  }
  void* proc(const char* name) override { return reinterpret_cast<void*>(this->egl.GetProcAddress(name)); }

  /// Initialise `dpy` and create a 4.5 core context on it; "" on success, else why not.
  std::string tryDisplay(EGLDisplay dpy)
  {
    if (dpy == EGL_NO_DISPLAY)
    {
      return "no display (EGL error " + hex(this->egl.GetError()) + ")";
    }
    EGLint major = 0, minor = 0;
    if (!this->egl.Initialize(dpy, &major, &minor))
    {
      return "eglInitialize failed: EGL error " + hex(this->egl.GetError());
    }
    const char* ext = this->egl.QueryString(dpy, EGL_EXTENSIONS);
    if (!hasExtension(ext, "EGL_KHR_create_context") || !hasExtension(ext, "EGL_KHR_surfaceless_context"))
    {
      return "the display lacks EGL_KHR_create_context or EGL_KHR_surfaceless_context";
    }
    // EGL_SURFACE_TYPE defaults to EGL_WINDOW_BIT, which headless displays lack.
    const EGLint configAttribs[] = { EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
      EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_NONE };
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!this->egl.ChooseConfig(dpy, configAttribs, &config, 1, &count) || count < 1)
    {
      return "no pbuffer-capable OpenGL RGBA8 config (eglChooseConfig: " + std::to_string(count) +
        " configs, EGL error " + hex(this->egl.GetError()) + ")";
    }
    if (!this->egl.BindAPI(EGL_OPENGL_API))
    {
      return "eglBindAPI(EGL_OPENGL_API) failed: EGL error " + hex(this->egl.GetError());
    }
    const EGLint contextAttribs[] = { EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
      EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE };
    EGLContext ctx = this->egl.CreateContext(dpy, config, EGL_NO_CONTEXT, contextAttribs);
    if (ctx == EGL_NO_CONTEXT)
    {
      return "eglCreateContext (OpenGL 4.5 core) failed: EGL error " + hex(this->egl.GetError());
    }
    if (!this->egl.MakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx))
    {
      const std::string why = "eglMakeCurrent without a surface failed: EGL error " + hex(this->egl.GetError());
      this->egl.DestroyContext(dpy, ctx);
      return why;
    }
    this->display = dpy;
    this->context = ctx;
    return std::string();
  }
};

template <typename F>
bool lookup(void* lib, const char* name, F& f, std::string& missing)
{
  f = reinterpret_cast<F>(dlsym(lib, name));
  if (!f)
  {
    missing += missing.empty() ? name : std::string(", ") + name;
  }
  return f != nullptr;
}

// ---- OSMesa (constants of GL/osmesa.h, which would pull in GL/gl.h) ----------------------
constexpr int OSMESA_FORMAT = 0x22;
constexpr int OSMESA_DEPTH_BITS = 0x30;
constexpr int OSMESA_STENCIL_BITS = 0x31;
constexpr int OSMESA_ACCUM_BITS = 0x32;
constexpr int OSMESA_PROFILE = 0x33;
constexpr int OSMESA_CORE_PROFILE = 0x34;
constexpr int OSMESA_CONTEXT_MAJOR_VERSION = 0x36;
constexpr int OSMESA_CONTEXT_MINOR_VERSION = 0x37;
constexpr int GL_RGBA_ = 0x1908;
constexpr unsigned GL_UNSIGNED_BYTE_ = 0x1401;
using OSMesaContext = void*;
using PFNOSMESACREATECONTEXTATTRIBS = OSMesaContext (*)(const int*, OSMesaContext);
using PFNOSMESAMAKECURRENT = unsigned char (*)(OSMesaContext, void*, unsigned, int, int);
using PFNOSMESADESTROYCONTEXT = void (*)(OSMesaContext);
using PFNOSMESAGETPROCADDRESS = void* (*)(const char*);

class OSMesaHostContext : public detail::Context
{
public:
  PFNOSMESACREATECONTEXTATTRIBS CreateContextAttribs = nullptr;
  PFNOSMESAMAKECURRENT MakeCurrent = nullptr;
  PFNOSMESADESTROYCONTEXT DestroyContext = nullptr;
  PFNOSMESAGETPROCADDRESS GetProcAddress = nullptr;
  OSMesaContext context = nullptr;
  // OSMesa needs a colour buffer to make a context current; rendering goes to an FBO.
  std::vector<unsigned char> buffer = std::vector<unsigned char>(4 * 16 * 16);

  ~OSMesaHostContext() override
  {
    if (this->context)
    {
      this->DestroyContext(this->context);
    }
  }
  void makeCurrent() override
  {
    if (!this->MakeCurrent(this->context, this->buffer.data(), GL_UNSIGNED_BYTE_, 16, 16))
    {
      throw std::runtime_error("OSMesaMakeCurrent failed");
    }
  }
  void* proc(const char* name) override { return this->GetProcAddress(name); }
};
} // namespace

namespace detail
{
std::unique_ptr<Context> createEglContext()
{
  const std::string libName = backendLibrary(Backend::Egl);
  std::string error;
  void* lib = openLibrary(libName, error);
  if (!lib)
  {
    unavailable(Backend::Egl, libName, error);
  }
  auto ctx = std::make_unique<EglContext>();
  ctx->backend = Backend::Egl;
  ctx->library = libName;
  EglApi& e = ctx->egl;
  std::string missing;
  lookup(lib, "eglGetProcAddress", e.GetProcAddress, missing);
  lookup(lib, "eglQueryString", e.QueryString, missing);
  lookup(lib, "eglGetError", e.GetError, missing);
  lookup(lib, "eglInitialize", e.Initialize, missing);
  lookup(lib, "eglTerminate", e.Terminate, missing);
  lookup(lib, "eglChooseConfig", e.ChooseConfig, missing);
  lookup(lib, "eglBindAPI", e.BindAPI, missing);
  lookup(lib, "eglCreateContext", e.CreateContext, missing);
  lookup(lib, "eglDestroyContext", e.DestroyContext, missing);
  lookup(lib, "eglMakeCurrent", e.MakeCurrent, missing);
  if (!missing.empty())
  {
    unavailable(Backend::Egl, libName, "it lacks " + missing);
  }
  const char* clientExt = e.QueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!clientExt)
  {
    unavailable(Backend::Egl, libName,
      "no client extensions (EGL error " + hex(e.GetError()) + "; is an EGL vendor library installed?)");
  }
  e.GetPlatformDisplayEXT =
    reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(e.GetProcAddress("eglGetPlatformDisplayEXT"));
  if (!e.GetPlatformDisplayEXT || !hasExtension(clientExt, "EGL_EXT_platform_base"))
  {
    unavailable(Backend::Egl, libName, std::string("no EGL_EXT_platform_base (client extensions: ") + clientExt + ")");
  }
  std::vector<std::string> tried;
  // SHADOWLESS_EGL_PLATFORM=device or surfaceless restricts the search (tests, diagnosis).
  const char* only = std::getenv("SHADOWLESS_EGL_PLATFORM");
  const std::string platform = only ? only : "";
  if (!platform.empty() && platform != "device" && platform != "surfaceless")
  {
    throw std::invalid_argument(
      "SHADOWLESS_EGL_PLATFORM='" + platform + "' is not one of device, surfaceless (or unset for both)");
  }
  // 1. The device platform: hardware devices first, then software ones.
  if (platform == "surfaceless")
  {
    tried.push_back("device platform skipped (SHADOWLESS_EGL_PLATFORM=surfaceless)");
  }
  else if (hasExtension(clientExt, "EGL_EXT_platform_device") && hasExtension(clientExt, "EGL_EXT_device_enumeration"))
  {
    e.QueryDevicesEXT = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(e.GetProcAddress("eglQueryDevicesEXT"));
    e.QueryDeviceStringEXT =
      reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(e.GetProcAddress("eglQueryDeviceStringEXT"));
    EGLint n = 0;
    std::vector<EGLDeviceEXT> devices;
    if (e.QueryDevicesEXT && e.QueryDevicesEXT(0, nullptr, &n) && n > 0)
    {
      devices.resize(static_cast<std::size_t>(n));
      e.QueryDevicesEXT(n, devices.data(), &n);
      devices.resize(static_cast<std::size_t>(n));
    }
    std::vector<int> order;
    std::vector<std::string> exts(devices.size());
    for (int pass = 0; pass < 2; ++pass)
    {
      for (std::size_t i = 0; i < devices.size(); ++i)
      {
        const char* de = e.QueryDeviceStringEXT ? e.QueryDeviceStringEXT(devices[i], EGL_EXTENSIONS) : nullptr;
        exts[i] = de ? de : "";
        const bool software = hasExtension(de, "EGL_MESA_device_software");
        if (software == (pass == 1))
        {
          order.push_back(static_cast<int>(i));
        }
      }
    }
    for (int i : order)
    {
      const std::string why = ctx->tryDisplay(e.GetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr));
      if (why.empty())
      {
        ctx->eglPlatform = "device";
        ctx->eglDeviceIndex = i;
        ctx->eglDeviceCount = static_cast<int>(devices.size());
        ctx->eglDeviceExtensions = exts[i];
        ctx->software = hasExtension(exts[i].c_str(), "EGL_MESA_device_software");
        return ctx;
      }
      tried.push_back("device " + std::to_string(i) + " [" + exts[i] + "]: " + why);
    }
    if (devices.empty())
    {
      tried.push_back("device platform: no devices enumerated");
    }
  }
  else
  {
    tried.push_back("no EGL_EXT_platform_device / EGL_EXT_device_enumeration");
  }
  // 2. Mesa's surfaceless platform.
  if (platform == "device")
  {
    tried.push_back("surfaceless platform skipped (SHADOWLESS_EGL_PLATFORM=device)");
  }
  else if (hasExtension(clientExt, "EGL_MESA_platform_surfaceless"))
  {
    const std::string why =
      ctx->tryDisplay(e.GetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr));
    if (why.empty())
    {
      ctx->eglPlatform = "surfaceless";
      ctx->software = true;
      return ctx;
    }
    tried.push_back("surfaceless: " + why);
  }
  else
  {
    tried.push_back("no EGL_MESA_platform_surfaceless");
  }
  std::string all;
  for (const std::string& t : tried)
  {
    all += (all.empty() ? "" : "; ") + t;
  }
  unavailable(Backend::Egl, libName, "no headless display gave an OpenGL 4.5 core context (" + all + ")");
}

std::unique_ptr<Context> createOSMesaContext()
{
  const std::string libName = backendLibrary(Backend::OSMesa);
  std::string error;
  void* lib = openLibrary(libName, error);
  if (!lib)
  {
    unavailable(Backend::OSMesa, libName, error);
  }
  auto ctx = std::make_unique<OSMesaHostContext>();
  ctx->backend = Backend::OSMesa;
  ctx->library = libName;
  ctx->software = true;
  std::string missing;
  lookup(lib, "OSMesaCreateContextAttribs", ctx->CreateContextAttribs, missing);
  lookup(lib, "OSMesaMakeCurrent", ctx->MakeCurrent, missing);
  lookup(lib, "OSMesaDestroyContext", ctx->DestroyContext, missing);
  lookup(lib, "OSMesaGetProcAddress", ctx->GetProcAddress, missing);
  if (!missing.empty())
  {
    unavailable(Backend::OSMesa, libName, "it lacks " + missing);
  }
  const int attribs[] = { OSMESA_FORMAT, GL_RGBA_, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 8, OSMESA_ACCUM_BITS,
    0, OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 4, OSMESA_CONTEXT_MINOR_VERSION, 5, 0 };
  ctx->context = ctx->CreateContextAttribs(attribs, nullptr);
  if (!ctx->context)
  {
    unavailable(Backend::OSMesa, libName, "OSMesaCreateContextAttribs (OpenGL 4.5 core) returned no context");
  }
  try
  {
    ctx->makeCurrent();
  }
  catch (const std::exception& ex)
  {
    unavailable(Backend::OSMesa, libName, ex.what());
  }
  return ctx;
}
} // namespace detail

const char* backendName(Backend b)
{
  switch (b)
  {
    case Backend::Auto:
      return "auto";
    case Backend::Egl:
      return "egl";
    case Backend::OSMesa:
      return "osmesa";
  }
  return "unknown";
}

Backend backendFromName(const std::string& name)
{
  for (Backend b : { Backend::Auto, Backend::Egl, Backend::OSMesa })
  {
    if (name == backendName(b))
    {
      return b;
    }
  }
  throw std::invalid_argument("unknown GL backend '" + name + "'; known: auto, egl, osmesa");
}

std::string backendLibrary(Backend b)
{
  const char* var = b == Backend::OSMesa ? "SHADOWLESS_LIBOSMESA" : "SHADOWLESS_LIBEGL";
  const char* v = std::getenv(var);
  if (v && *v)
  {
    return v;
  }
  return b == Backend::OSMesa ? "libOSMesa.so.8" : "libEGL.so.1";
}

const char* backendPackages(Backend b)
{
  switch (b)
  {
    case Backend::Egl:
      return "libegl1 libegl-mesa0 libgl1-mesa-dri";
    case Backend::OSMesa:
      return "libosmesa6";
    case Backend::Auto:
    default:
      return "libegl1 libegl-mesa0 libgl1-mesa-dri (EGL) or libosmesa6 (OSMesa)";
  }
}
} // namespace gl
} // namespace shadowless
