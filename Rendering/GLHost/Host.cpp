// The fusion pass of vtkOpenGLAmbientFieldVolumeMapper::Render, without VTK: the same
// shader, the same uniforms and textures (shadowless::buildFusionPass, applied here with
// glUniform* and glTexImage*), the same full-viewport quad.
#include "shadowless/gl/Host.h"

#include "Context.h"

#include "shadowless/FusionPass.h"
#include "shadowless/Occupancy.h"

#include <glad/gl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace shadowless
{
namespace gl
{
namespace
{
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t)
{
  return std::chrono::duration<double>(Clock::now() - t).count();
}

const void* LoadedFor = nullptr; // the context whose entry points glad holds

GLADapiproc loadProc(void* ctx, const char* name)
{
  return reinterpret_cast<GLADapiproc>(static_cast<detail::Context*>(ctx)->proc(name));
}

std::string glString(GLenum name)
{
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "";
}

void checkGL(const char* where)
{
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR)
  {
    std::ostringstream msg;
    msg << "OpenGL error 0x" << std::hex << e << " " << where;
    throw std::runtime_error(msg.str());
  }
}

GLuint compile(GLenum type, const std::string& src, const char* what)
{
  GLuint s = glCreateShader(type);
  const char* text = src.c_str();
  glShaderSource(s, 1, &text, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok)
  {
    GLint n = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &n);
    std::string log(static_cast<std::size_t>(std::max(n, 1)), '\0');
    glGetShaderInfoLog(s, n, nullptr, &log[0]);
    glDeleteShader(s);
    throw std::runtime_error(std::string("the ") + what + " did not compile: " + log.c_str());
  }
  return s;
}

/// A texture deleted with its scope.
struct Texture
{
  GLuint id = 0;
  Texture() { glGenTextures(1, &this->id); }
  ~Texture() { glDeleteTextures(1, &this->id); }
  Texture(const Texture&) = delete;
  Texture& operator=(const Texture&) = delete;
};

/// vtkTextureObject's parameters: filter for both, clamp to edge on every axis.
void parameters(GLenum target, bool linear)
{
  const GLint f = linear ? GL_LINEAR : GL_NEAREST;
  glTexParameteri(target, GL_TEXTURE_MIN_FILTER, f);
  glTexParameteri(target, GL_TEXTURE_MAG_FILTER, f);
  glTexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  if (target == GL_TEXTURE_3D)
  {
    glTexParameteri(target, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
  }
  glTexParameteri(target, GL_TEXTURE_BASE_LEVEL, 0);
  glTexParameteri(target, GL_TEXTURE_MAX_LEVEL, 0);
}

std::vector<float> scalarsAsFloat(const VolumeView& v)
{
  std::vector<float> out(v.pointCount());
  dispatchScalars(v,
    [&](const auto* data)
    {
      for (std::size_t i = 0; i < out.size(); ++i)
      {
        out[i] = static_cast<float>(data[i]); // as the mapper's typed copy
      }
    });
  return out;
}

/// A frame's CPU-side inputs, all from the core (one implementation with the mapper),
/// and the fusion-pass scene that points into them.
struct HostScene
{
  std::vector<float> scalars;
  std::vector<float> stepOpacity;
  std::vector<float> fieldValues;
  std::vector<float> farDepth; ///< a cleared depth buffer, when no depth is given
  OccupancyGrid occupancy;
  FusionPassScene scene;

  HostScene(const VolumeView& volume, const AmbientField* field, const TransferTable& table, const Camera& camera,
    const RenderParams& params, double sampleDistance)
    : scalars(scalarsAsFloat(volume))
    , stepOpacity(table.correctedOpacityTable(sampleDistance))
    , occupancy(computeOccupancy(volume, table, DefaultOccupancyBlockSize))
  {
    FusionPassScene& s = this->scene;
    s.volume = volume;
    s.volume.data = this->scalars.data();
    s.volume.type = ScalarType::Float32;
    s.linear = params.linearScalars;
    s.tableWidth = table.width();
    s.colour = table.colorTable().data();
    s.stepOpacity = this->stepOpacity.data();
    s.rangeMin = table.rangeMin();
    s.rangeMax = table.rangeMax();
    if (table.gradientOpacity().enabled())
    {
      s.gradientOpacity = table.gradientOpacity().values().data();
      s.gradientTableWidth = table.gradientOpacity().width();
      s.gradientMaxMagnitude = table.gradientOpacity().maxMagnitude();
    }
    if (field)
    {
      this->fieldValues = field->toFloat32();
      s.field = this->fieldValues.data();
      s.fieldGrid = field->grid();
      s.fieldPrecision = field->precision();
    }
    s.blockDims = this->occupancy.dims;
    s.blockSize = this->occupancy.blockSize;
    s.occupied = this->occupancy.occupied.data();
    s.ndcToData = ndcToDataMatrix(volume.pointBox(), camera, params);
    s.viewportSize = { params.width, params.height };
    if (params.depth.empty())
    {
      this->farDepth.assign(static_cast<std::size_t>(params.width) * params.height, 1.0f);
    }
    s.depth = params.depth.empty() ? this->farDepth.data() : params.depth.data();
    s.sampleDistance = sampleDistance;
    s.dim1 = params.dim1;
    s.dim2 = params.dim2;
    s.exposure = params.exposure;
    s.earlyTermination = params.earlyTermination;
    s.mode = params.mode;
    s.interpolation = params.interpolation;
    s.clipPlanes = params.clipPlanes;
    s.keyLights = params.keyLights; // shadow volumes upload on every frame: versions stay 0
    s.shade = params.shade;
    s.material = params.material;
    s.transmitted = params.transmitted;
    if (params.transmitted == TransmittedReading::Schlick)
    {
      const auto range = volume.finiteRange(); // as the CPU ray caster computes it
      s.interfaceWeight = InterfaceWeight::forRange(range[1] - range[0]);
    }
  }
  HostScene(const HostScene&) = delete;
  HostScene& operator=(const HostScene&) = delete;
};

struct TexelTransfer
{
  GLint internalFormat;
  GLenum format;
  GLenum type;
};

TexelTransfer texelTransfer(TexelFormat f)
{
  switch (f)
  {
    case TexelFormat::R16F:
      return { GL_R16F, GL_RED, GL_FLOAT };
    case TexelFormat::RG32F:
      return { GL_RG32F, GL_RG, GL_FLOAT };
    case TexelFormat::RG16F:
      return { GL_RG16F, GL_RG, GL_FLOAT };
    case TexelFormat::RGBA32F:
      return { GL_RGBA32F, GL_RGBA, GL_FLOAT };
    case TexelFormat::R8:
      return { GL_R8, GL_RED, GL_UNSIGNED_BYTE };
    case TexelFormat::R32F:
    case TexelFormat::Depth: // the host's depth is an image of window depths
      break;
  }
  return { GL_R32F, GL_RED, GL_FLOAT };
}

/// The fusion pass's textures on their units (the host's adapter of FusionTexture).
std::vector<Texture> uploadTextures(const FusionPassInputs& pass)
{
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  std::vector<Texture> textures(pass.textures.size());
  for (std::size_t i = 0; i < pass.textures.size(); ++i)
  {
    const FusionTexture& t = pass.textures[i];
    if (!t.data)
    {
      throw std::logic_error("the GL host has no texels for " + t.sampler);
    }
    const GLenum target = t.dimensions == 3 ? GL_TEXTURE_3D : GL_TEXTURE_2D;
    const TexelTransfer f = texelTransfer(t.format);
    glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(t.unit));
    glBindTexture(target, textures[i].id);
    parameters(target, t.linear);
    std::vector<float> scratch; // the masked field's (V m, m), for this upload only
    const void* texels = uploadTexels(t, scratch);
    if (target == GL_TEXTURE_3D)
    {
      glTexImage3D(target, 0, f.internalFormat, t.size[0], t.size[1], t.size[2], 0, f.format, f.type, texels);
    }
    else
    {
      glTexImage2D(target, 0, f.internalFormat, t.size[0], t.size[1], 0, f.format, f.type, texels);
    }
  }
  return textures;
}

/// The fusion pass's uniforms and samplers on the bound program (the host's adapter of
/// FusionUniform).
void setUniforms(GLuint program, const FusionPassInputs& pass)
{
  for (const FusionUniform& u : pass.uniforms)
  {
    const GLint loc = glGetUniformLocation(program, u.name.c_str());
    const GLsizei n = u.elementCount();
    const float* v = u.values.data();
    switch (u.type)
    {
      case UniformType::Int:
        glUniform1i(loc, u.intValue);
        break;
      case UniformType::Float:
        glUniform1fv(loc, n, v);
        break;
      case UniformType::Vec2:
        glUniform2fv(loc, n, v);
        break;
      case UniformType::Vec3:
        glUniform3fv(loc, n, v);
        break;
      case UniformType::Vec4:
        if (n > 0)
        {
          glUniform4fv(loc, n, v);
        }
        break;
      case UniformType::Mat4:
        glUniformMatrix4fv(loc, n, GL_FALSE, v);
        break;
    }
  }
  for (const FusionTexture& t : pass.textures)
  {
    glUniform1i(glGetUniformLocation(program, t.sampler.c_str()), t.unit);
  }
}

/// An 8-bit VTK window composites the premultiplied fragment over its background with
/// (ONE, ONE_MINUS_SRC_ALPHA), the fragment's colour clamped to [0, 1] first.
void compositeOverBackground(const std::vector<float>& raw, const RenderParams& params, FrameResult& result)
{
  const std::size_t pixels = static_cast<std::size_t>(params.width) * params.height;
  result.image.width = params.width;
  result.image.height = params.height;
  result.image.rgba.resize(4 * pixels);
  result.rgba8.resize(4 * pixels);
  auto clamp01 = [](double v) { return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v); };
  for (std::size_t i = 0; i < pixels; ++i)
  {
    const double A = clamp01(raw[4 * i + 3]);
    for (int c = 0; c < 4; ++c)
    {
      const double v = c < 3 ? clamp01(clamp01(raw[4 * i + c]) + (1.0 - A) * params.background[c]) : A;
      result.image.rgba[4 * i + c] = static_cast<float>(v);
      result.rgba8[4 * i + c] = static_cast<std::uint8_t>(std::lrint(255.0 * v));
    }
  }
}
} // namespace

double FrameTimings::medianDrawSeconds() const
{
  if (this->drawSeconds.empty())
  {
    return this->firstDrawSeconds;
  }
  std::vector<double> d = this->drawSeconds;
  std::sort(d.begin(), d.end());
  const std::size_t n = d.size();
  return n % 2 ? d[n / 2] : 0.5 * (d[n / 2 - 1] + d[n / 2]);
}

std::string ContextInfo::describe() const
{
  std::ostringstream s;
  s << backendName(this->backend);
  if (this->backend == Backend::Egl)
  {
    s << " (" << this->eglPlatform;
    if (this->eglPlatform == "device")
    {
      s << " " << this->eglDeviceIndex << "/" << this->eglDeviceCount;
    }
    s << ")";
  }
  s << ": " << this->renderer << ", " << this->version;
  return s.str();
}

struct Host::Impl
{
  std::unique_ptr<detail::Context> context;
  ContextInfo info;
  GLuint program = 0;
  GLuint vao = 0;
  GLuint vbo = 0;
  GLuint fbo = 0;
  GLuint colour = 0;
  int fboSize[2] = { 0, 0 };

  void makeCurrent()
  {
    this->context->makeCurrent();
    if (LoadedFor != this->context.get())
    {
      if (!gladLoadGLUserPtr(loadProc, this->context.get()))
      {
        LoadedFor = nullptr;
        throw std::runtime_error("the glad loader could not load OpenGL 4.5 core entry points");
      }
      LoadedFor = this->context.get();
    }
  }

  void ensureProgram(FrameTimings& t)
  {
    if (this->program)
    {
      return;
    }
    const auto start = Clock::now();
    const ShaderSources src = fusionShaderSources();
    GLuint vs = compile(GL_VERTEX_SHADER, src.vertex, "quad vertex shader");
    GLuint fs = 0;
    try
    {
      fs = compile(GL_FRAGMENT_SHADER, src.fragment, "fusion fragment shader (shadowlessFusionFS.glsl)");
    }
    catch (...)
    {
      glDeleteShader(vs);
      throw;
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, vs);
    glAttachShader(p, fs);
    glBindFragDataLocation(p, 0, "fragOutput0"); // as vtkShaderProgram binds its outputs
    glLinkProgram(p);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok)
    {
      GLint n = 0;
      glGetProgramiv(p, GL_INFO_LOG_LENGTH, &n);
      std::string log(static_cast<std::size_t>(std::max(n, 1)), '\0');
      glGetProgramInfoLog(p, n, nullptr, &log[0]);
      glDeleteProgram(p);
      throw std::runtime_error(std::string("the fusion program did not link: ") + log.c_str());
    }
    this->program = p;
    // vtkOpenGLRenderWindow::GetTQuad2DVBO: (x, y, s, t) per corner, a triangle strip.
    const float verts[16] = { 1.f, 1.f, 1.f, 1.f, -1.f, 1.f, 0.f, 1.f, 1.f, -1.f, 1.f, 0.f, -1.f, -1.f, 0.f, 0.f };
    glGenVertexArrays(1, &this->vao);
    glBindVertexArray(this->vao);
    glGenBuffers(1, &this->vbo);
    glBindBuffer(GL_ARRAY_BUFFER, this->vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof(verts), verts, GL_STATIC_DRAW);
    const GLint nd = glGetAttribLocation(p, "ndCoordIn");
    const GLint tc = glGetAttribLocation(p, "texCoordIn");
    if (nd >= 0)
    {
      glEnableVertexAttribArray(static_cast<GLuint>(nd));
      glVertexAttribPointer(static_cast<GLuint>(nd), 2, GL_FLOAT, GL_FALSE, 4 * sizeof(float), nullptr);
    }
    if (tc >= 0)
    {
      glEnableVertexAttribArray(static_cast<GLuint>(tc));
      glVertexAttribPointer(static_cast<GLuint>(tc), 2, GL_FLOAT, GL_FALSE, 4 * sizeof(float),
        reinterpret_cast<const void*>(2 * sizeof(float)));
    }
    glBindVertexArray(0);
    checkGL("while building the fusion program and its quad");
    t.compileSeconds = since(start);
  }

  void ensureFramebuffer(int w, int h)
  {
    if (this->fbo && this->fboSize[0] == w && this->fboSize[1] == h)
    {
      return;
    }
    if (!this->fbo)
    {
      glGenFramebuffers(1, &this->fbo);
      glGenRenderbuffers(1, &this->colour);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, this->colour);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, this->fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, this->colour);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
    {
      std::ostringstream msg;
      msg << "the " << w << "x" << h << " RGBA32F framebuffer is incomplete (status 0x" << std::hex << status << ")";
      throw std::runtime_error(msg.str());
    }
    this->fboSize[0] = w;
    this->fboSize[1] = h;
  }

  /// Draws the fusion fragment on every pixel (no blending: the host composites after)
  /// once plus timedFrames times, each timed to its glFinish; returns the float image.
  std::vector<float> drawFrames(int w, int h, int timedFrames, FrameTimings& t)
  {
    glBindFramebuffer(GL_FRAMEBUFFER, this->fbo);
    glViewport(0, 0, w, h);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    glDisable(GL_SCISSOR_TEST);
    glDepthMask(GL_FALSE);
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glBindVertexArray(this->vao);
    auto draw = []()
    {
      const auto start = Clock::now();
      glClear(GL_COLOR_BUFFER_BIT);
      glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
      glFinish();
      return since(start);
    };
    t.firstDrawSeconds = draw();
    checkGL("while drawing the fusion pass");
    for (int i = 0; i < timedFrames; ++i)
    {
      t.drawSeconds.push_back(draw());
    }
    const auto readStart = Clock::now();
    std::vector<float> raw(4 * static_cast<std::size_t>(w) * h);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, raw.data());
    t.readbackSeconds = since(readStart);
    glBindVertexArray(0);
    glUseProgram(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    checkGL("while reading the image back");
    return raw;
  }

  void release()
  {
    if (!this->context)
    {
      return;
    }
    try
    {
      this->makeCurrent();
      if (this->program)
        glDeleteProgram(this->program);
      if (this->vbo)
        glDeleteBuffers(1, &this->vbo);
      if (this->vao)
        glDeleteVertexArrays(1, &this->vao);
      if (this->fbo)
        glDeleteFramebuffers(1, &this->fbo);
      if (this->colour)
        glDeleteRenderbuffers(1, &this->colour);
    }
    catch (...)
    {
      // The context is going away anyway.
    }
    if (LoadedFor == this->context.get())
    {
      LoadedFor = nullptr;
    }
    this->context.reset();
  }
};

Host::Host()
  : P(new Impl)
{
}

Host::~Host()
{
  this->P->release();
}

const ContextInfo& Host::info() const
{
  return this->P->info;
}

std::unique_ptr<Host> Host::create(Backend backend)
{
  std::unique_ptr<Host> host(new Host);
  Impl& p = *host->P;
  std::vector<std::string> attempts;
  if (backend == Backend::Egl || backend == Backend::Auto)
  {
    try
    {
      p.context = detail::createEglContext();
    }
    catch (const UnavailableError& e)
    {
      if (backend == Backend::Egl)
      {
        throw;
      }
      attempts.push_back(e.what());
    }
  }
  if (!p.context)
  {
    try
    {
      p.context = detail::createOSMesaContext();
    }
    catch (const UnavailableError& e)
    {
      if (backend == Backend::OSMesa)
      {
        throw;
      }
      throw UnavailableError("no headless OpenGL context: " + attempts.front() + "; and " + e.what());
    }
  }
  p.makeCurrent();
  ContextInfo& info = p.info;
  const detail::Context& c = *p.context;
  info.backend = c.backend;
  info.library = c.library;
  info.eglPlatform = c.eglPlatform;
  info.eglDeviceIndex = c.eglDeviceIndex;
  info.eglDeviceCount = c.eglDeviceCount;
  info.eglDeviceExtensions = c.eglDeviceExtensions;
  info.software = c.software;
  info.vendor = glString(GL_VENDOR);
  info.renderer = glString(GL_RENDERER);
  info.version = glString(GL_VERSION);
  info.glslVersion = glString(GL_SHADING_LANGUAGE_VERSION);
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &info.max3DTextureSize);
  info.attempts = attempts;
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 45)
  {
    std::ostringstream msg;
    msg << backendName(info.backend) << " gave OpenGL " << major << "." << minor << " (" << info.renderer
        << "); the GL host needs 4.5 core";
    throw UnavailableError(msg.str());
  }
  return host;
}

FrameResult Host::renderFusion(const VolumeView& volume, const AmbientField* field, const TransferTable& table,
  const Camera& camera, const RenderParams& params, int timedFrames)
{
  Impl& p = *this->P;
  checkRenderInputs(volume, table, field, params); // the core's, as the CPU ray caster's
  if (timedFrames < 0 || timedFrames > 10000)
  {
    throw std::invalid_argument("timedFrames is " + std::to_string(timedFrames) + "; it must be in [0, 10000]");
  }
  // The shading reads the field exactly when the mapper's PrepareInput says so.
  const bool usesField = shadingReadsField(params.mode, params.dim1);
  const std::string oversized =
    oversizedTextureError(volume.dims, usesField ? &field->grid().dims : nullptr, p.info.max3DTextureSize);
  if (!oversized.empty())
  {
    throw std::invalid_argument(oversized + " (" + p.info.renderer + ")");
  }
  FrameResult result;
  FrameTimings& t = result.timings;
  result.sampleDistance = resolveSampleDistance(volume, params.sampleDistance);
  result.usedField = usesField;
  const HostScene scene(volume, usesField ? field : nullptr, table, camera, params, result.sampleDistance);
  const FusionPassInputs pass = buildFusionPass(scene.scene);

  p.makeCurrent();
  p.ensureProgram(t);
  p.ensureFramebuffer(params.width, params.height);
  glFinish();
  const auto uploadStart = Clock::now();
  const std::vector<Texture> textures = uploadTextures(pass);
  glFinish();
  checkGL("while uploading the textures");
  t.uploadSeconds = since(uploadStart);
  glUseProgram(p.program);
  setUniforms(p.program, pass);
  checkGL("while setting the fusion uniforms");
  const std::vector<float> raw = p.drawFrames(params.width, params.height, timedFrames, t);
  compositeOverBackground(raw, params, result);
  return result;
}

std::vector<BackendStatus> probeBackends()
{
  std::vector<BackendStatus> out;
  for (Backend b : { Backend::Egl, Backend::OSMesa })
  {
    BackendStatus s;
    s.backend = b;
    try
    {
      s.description = Host::create(b)->info().describe();
      s.available = true;
    }
    catch (const std::exception& e)
    {
      s.description = e.what();
    }
    out.push_back(s);
  }
  return out;
}
} // namespace gl
} // namespace shadowless
