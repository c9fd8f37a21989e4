// Shadowless GL host, internal: headless contexts from dlopened EGL or OSMesa.
#pragma once

#include "shadowless/gl/Host.h"

#include <memory>

namespace shadowless
{
namespace gl
{
namespace detail
{
/// A current-able GL 4.5 core context with its GL entry points.
class Context
{
public:
  virtual ~Context() = default;
  /// Makes the context current on this thread; throws std::runtime_error on failure.
  virtual void makeCurrent() = 0;
  /// A GL entry point (for the glad loader), or null.
  virtual void* proc(const char* name) = 0;
  Backend backend = Backend::Auto;
  std::string library;
  std::string eglPlatform;
  int eglDeviceIndex = -1;
  int eglDeviceCount = 0;
  std::string eglDeviceExtensions;
  bool software = false;
};

/// Throw UnavailableError with the library, the failure and the packages to install.
std::unique_ptr<Context> createEglContext();
std::unique_ptr<Context> createOSMesaContext();
} // namespace detail
} // namespace gl
} // namespace shadowless
