// Headless contexts without a link-time GL, EGL or OSMesa dependency (docs/headless.md):
// the libraries are opened with dlopen and every entry point is looked up at run time.
#include "Context.h"

#include "shadowless/gl/EglContext.h"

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

// ---- EGL: the shared headless context (Rendering/EGL), current without a surface -----
class EglHostContext : public detail::Context
{
public:
  std::unique_ptr<EglContext> egl;
  void makeCurrent() override { this->egl->makeCurrent(); }
  void* proc(const char* name) override { return this->egl->proc(name); }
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
  auto ctx = std::make_unique<EglHostContext>();
  ctx->egl = EglContext::create(); // no surface: the host renders into its own FBO
  ctx->backend = Backend::Egl;
  ctx->library = ctx->egl->library();
  ctx->eglPlatform = ctx->egl->platform();
  ctx->eglDeviceIndex = ctx->egl->platform() == "device" ? ctx->egl->deviceIndex() : -1;
  ctx->eglDeviceCount = ctx->egl->deviceCount();
  ctx->eglDeviceExtensions = ctx->egl->deviceExtensions();
  ctx->software = ctx->egl->software();
  return ctx;
}

std::unique_ptr<Context> createOSMesaContext()
{
  const std::string libName = backendLibrary(Backend::OSMesa);
  std::string error;
  void* lib = openLibrary(libName, error);
  if (!lib)
  {
    throwUnavailable(Backend::OSMesa, libName, error);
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
    throwUnavailable(Backend::OSMesa, libName, "it lacks " + missing);
  }
  const int attribs[] = { OSMESA_FORMAT, GL_RGBA_, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 8, OSMESA_ACCUM_BITS,
    0, OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 4, OSMESA_CONTEXT_MINOR_VERSION, 5, 0 };
  ctx->context = ctx->CreateContextAttribs(attribs, nullptr);
  if (!ctx->context)
  {
    throwUnavailable(Backend::OSMesa, libName, "OSMesaCreateContextAttribs (OpenGL 4.5 core) returned no context");
  }
  try
  {
    ctx->makeCurrent();
  }
  catch (const std::exception& ex)
  {
    throwUnavailable(Backend::OSMesa, libName, ex.what());
  }
  return ctx;
}
} // namespace detail

} // namespace gl
} // namespace shadowless
