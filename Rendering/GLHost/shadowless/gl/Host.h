// Shadowless: a VTK-free OpenGL host for the fusion shader (issue 5, docs/headless.md).
//
// It compiles the very .glsl files the VTK mapper (vtkOpenGLAmbientFieldVolumeMapper)
// uses, with the core's constants and VTK 9.2's substitutions, and sets the uniforms and
// textures the core's shadowless::buildFusionPass describes (the mapper applies the same
// description), fed by the core's volume, field and transfer table, so that the shader
// has one meaning everywhere. The GL context is headless and chosen at run time: EGL (an NVIDIA or other
// hardware device first, then Mesa's software device, then the surfaceless platform) or
// OSMesa. libEGL.so.1 and libOSMesa.so.8 are opened with dlopen, so nothing here links
// GL, EGL or OSMesa; GL itself is loaded by a glad2 loader generated at build time.
//
// A Host owns one context and must be used from one thread at a time. Its API carries no
// GL state: each call makes its context current, and GL objects never leave it.
#pragma once

#include "shadowless/AmbientField.h"
#include "shadowless/FusionRayCaster.h"
#include "shadowless/TransferFunction.h"
#include "shadowless/Volume.h"
#include "shadowless/gl/Backend.h" // Backend, UnavailableError, backendName/Library/Packages

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace shadowless
{
namespace gl
{
/// What context a Host got.
struct ContextInfo
{
  Backend backend = Backend::Auto; ///< Egl or OSMesa once created
  std::string library;             ///< the library opened
  std::string eglPlatform;         ///< "device" or "surfaceless" (EGL only)
  int eglDeviceIndex = -1;         ///< device platform: which of the enumerated devices
  int eglDeviceCount = 0;
  std::string eglDeviceExtensions; ///< device platform: the device's extension string
  bool software = false;           ///< Mesa software device, surfaceless Mesa or OSMesa
  std::string vendor;              ///< GL_VENDOR
  std::string renderer;            ///< GL_RENDERER
  std::string version;             ///< GL_VERSION
  std::string glslVersion;         ///< GL_SHADING_LANGUAGE_VERSION
  int max3DTextureSize = 0;
  std::vector<std::string> attempts; ///< what was tried before this context, and why it failed

  /// One line: backend, platform, renderer, version.
  std::string describe() const;
};

/// Times of one renderFusion call, seconds (steady clock; every GL phase ends in glFinish).
struct FrameTimings
{
  double uploadSeconds = 0.0;    ///< textures: scalars, field, table, occupancy, depth
  double compileSeconds = 0.0;   ///< shader compile and link (0 when the host had it)
  double firstDrawSeconds = 0.0; ///< the first draw + glFinish (llvmpipe compiles here)
  std::vector<double> drawSeconds; ///< each further draw + glFinish (timedFrames of them)
  double readbackSeconds = 0.0;  ///< glReadPixels of the float image
  /// Median of drawSeconds; firstDrawSeconds when there are none.
  double medianDrawSeconds() const;
};

/// A rendered frame: the core's Image convention (float RGBA, rows bottom to top,
/// rgb = clamp(C) + (1 - A) bg clamped, a = A, as an 8-bit VTK window composites it) and
/// its 8-bit copy (round(255 v)).
struct FrameResult
{
  Image image;
  std::vector<std::uint8_t> rgba8;
  FrameTimings timings;
  double sampleDistance = 0.0; ///< the resolved step, dataset units
  bool usedField = false;      ///< whether the shader read the ambient field
};

/// The vertex and fragment shader sources exactly as compiled: the mapper's
/// shadowlessFusionFS.glsl with the core's constants (shadowless::fusionShaderSource, as
/// vtkOpenGLAmbientFieldVolumeMapper::GetFusionShaderTemplate) and vtkOpenGLQuadHelper's
/// vertex shader, after VTK 9.2's vtkOpenGLShaderCache substitutions (//VTK::System::Dec,
/// gl_FragData[0] and //VTK::Output::Dec). Needs no GL.
struct ShaderSources
{
  std::string vertex;
  std::string fragment;
};
ShaderSources fusionShaderSources();

class Host
{
public:
  /**
   * Create a headless context. Auto tries EGL and falls back to OSMesa. Throws
   * UnavailableError naming the libraries, what failed and the Debian packages to install.
   * SHADOWLESS_EGL_PLATFORM=device or surfaceless restricts EGL to one platform.
   */
  static std::unique_ptr<Host> create(Backend backend = Backend::Auto);
  ~Host();
  Host(const Host&) = delete;
  Host& operator=(const Host&) = delete;

  const ContextInfo& info() const;

  /**
   * Render a frame with the fusion shader, exactly as vtkOpenGLAmbientFieldVolumeMapper
   * does for the same volume, table, field, camera and parameters. field may be null when
   * the shading reads none (TransmittedOnly, PlainDVR, or dim1 = 0). params.depth, when
   * given, ends rays at opaque geometry; clipping planes are honoured.
   *
   * timedFrames further draws (same textures) are timed after the first; the image is the
   * last one drawn. Throws std::invalid_argument for bad inputs (naming the value and the
   * limit, e.g. a volume larger than GL_MAX_3D_TEXTURE_SIZE) and std::runtime_error for a
   * GL failure.
   */
  FrameResult renderFusion(const VolumeView& volume, const AmbientField* field, const TransferTable& table,
    const Camera& camera, const RenderParams& params, int timedFrames = 0);

private:
  Host();
  struct Impl;
  std::unique_ptr<Impl> P;
};

/// Backends that can create a context here, each with its ContextInfo::describe() or
/// the reason it cannot (one entry per Egl and OSMesa). Creates and destroys contexts.
struct BackendStatus
{
  Backend backend;
  bool available = false;
  std::string description; ///< describe() when available, else the error text
};
std::vector<BackendStatus> probeBackends();
} // namespace gl
} // namespace shadowless
