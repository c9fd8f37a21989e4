// Shadowless: a headless EGL OpenGL context without X (docs/headless.md). VTK-free, and
// with no link-time EGL dependency: libEGL.so.1 (glvnd) is opened with dlopen once per
// process. One implementation for the GL host (shadowless::gl::Host) and the VTK window
// (vtkHeadlessEGLRenderWindow).
//
// Display: the EGL device platform (EGL_EXT_platform_device), hardware devices first (an
// NVIDIA GPU through glvnd's vendor files), then Mesa's software device, then Mesa's
// surfaceless platform (EGL_MESA_platform_surfaceless). SHADOWLESS_EGL_PLATFORM=device or
// surfaceless restricts the search to one platform. Context: desktop OpenGL 4.5 core
// (optionally 3.2 core when 4.5 is refused), current either with no surface
// (EGL_KHR_surfaceless_context: render into framebuffer objects) or on a pbuffer.
#pragma once

#include "shadowless/gl/Backend.h"

#include <memory>
#include <string>

namespace shadowless
{
namespace gl
{
struct EglContextOptions
{
  /// Index into eglQueryDevicesEXT's list, or -1: hardware devices, then software ones,
  /// then the surfaceless platform. An index past the list is std::invalid_argument.
  int deviceIndex = -1;
  /// 0 x 0: no surface (needs EGL_KHR_surfaceless_context); else a pbuffer of this size.
  int pbufferWidth = 0;
  int pbufferHeight = 0;
  /// Depth bits the config must have (VTK's windows want 24; the host renders to FBOs).
  int depthBits = 0;
  /// Accept an OpenGL 3.2 core context when 4.5 core is refused (VTK 9.2's minimum).
  bool allowCore32 = false;
};

class EglContext
{
public:
  /// Throws UnavailableError (no libEGL, no display, no config, no context: the text names
  /// the library, every attempt and the Debian packages) or std::invalid_argument (a bad
  /// option or SHADOWLESS_EGL_PLATFORM value, naming the value and the valid range).
  static std::unique_ptr<EglContext> create(const EglContextOptions& options = {});
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  /// Makes the context current on this thread (on its pbuffer, if any); std::runtime_error.
  void makeCurrent();
  /// Releases it if it is current on this thread.
  void releaseCurrent();
  bool isCurrent() const;
  /// Re-creates the pbuffer at this size (the context is current on it afterwards);
  /// std::invalid_argument for a size below 1, std::runtime_error when EGL refuses.
  void resizePbuffer(int width, int height);
  /// A GL or EGL entry point (eglGetProcAddress), or null.
  void* proc(const char* name) const;

  void* display() const;
  void* context() const;
  void* surface() const;

  const std::string& library() const { return this->Library; }
  /// "device" or "surfaceless".
  const std::string& platform() const { return this->Platform; }
  int deviceIndex() const { return this->DeviceIndex; }
  int deviceCount() const { return this->DeviceCount; }
  const std::string& deviceExtensions() const { return this->DeviceExtensions; }
  bool software() const { return this->Software; }
  int majorVersion() const { return this->Major; }
  int minorVersion() const { return this->Minor; }
  /// One line, e.g. "EGL device 0 of 1 (Mesa software: EGL_MESA_device_software ...),
  /// OpenGL 4.5 core" or "EGL surfaceless (Mesa), OpenGL 4.5 core".
  std::string describe() const;

private:
  EglContext();
  struct Impl;
  std::unique_ptr<Impl> P;
  std::string Library;
  std::string Platform;
  int DeviceIndex = -1;
  int DeviceCount = 0;
  std::string DeviceExtensions;
  bool Software = false;
  int Major = 0;
  int Minor = 0;
};
} // namespace gl
} // namespace shadowless
