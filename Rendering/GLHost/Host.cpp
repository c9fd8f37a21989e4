// The fusion pass of vtkOpenGLAmbientFieldVolumeMapper::Render, without VTK: the same
// textures (formats, filters, wrap), the same uniforms, the same full-viewport quad.
#include "shadowless/gl/Host.h"

#include "Context.h"

#include "shadowless/Interpolation.h"
#include "shadowless/Limits.h"
#include "shadowless/Occupancy.h"

#include <glad/gl.h>

#include <glm/gtc/type_ptr.hpp>
#include <glm/mat4x4.hpp>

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
  volume.validate();
  params.validate();
  if (timedFrames < 0 || timedFrames > 10000)
  {
    throw std::invalid_argument("timedFrames is " + std::to_string(timedFrames) + "; it must be in [0, 10000]");
  }
  if (table.width() < 2)
  {
    throw std::invalid_argument("transfer table is empty");
  }
  const int W = params.width, H = params.height;
  const std::size_t pixels = static_cast<std::size_t>(W) * H;
  if (!params.depth.empty() && params.depth.size() != pixels)
  {
    std::ostringstream msg;
    msg << "depth image has " << params.depth.size() << " values; the image has " << pixels << " pixels";
    throw std::invalid_argument(msg.str());
  }
  if (params.clipPlanes.size() > 6)
  {
    throw std::invalid_argument(
      "there are " + std::to_string(params.clipPlanes.size()) + " clipping planes; the shader takes at most 6");
  }
  // The shading reads the field exactly when the mapper's PrepareInput says so.
  const bool usesField = shadingReadsField(params.mode, params.dim1);
  if (usesField && !field)
  {
    throw std::invalid_argument(std::string("shading mode '") + shadingModeName(params.mode) +
      "' with dim1 > 0 needs an ambient field");
  }
  Impl& p = *this->P;
  const int maxSize = p.info.max3DTextureSize;
  auto checkSize = [&](const std::array<int, 3>& d, const char* what)
  {
    if (d[0] > maxSize || d[1] > maxSize || d[2] > maxSize)
    {
      std::ostringstream msg;
      msg << "the " << what << " is " << d[0] << "x" << d[1] << "x" << d[2] << "; this GL's 3D textures ("
          << p.info.renderer << ") are limited to " << maxSize << " per axis";
      throw std::invalid_argument(msg.str());
    }
  };
  checkSize(volume.dims, "volume");
  if (usesField)
  {
    checkSize(field->grid().dims, "ambient field");
  }

  FrameResult result;
  FrameTimings& t = result.timings;
  const double sd = resolveSampleDistance(volume, params.sampleDistance);
  result.sampleDistance = sd;
  result.usedField = usesField;
  // CPU-side inputs, all from the core (one implementation with the mapper).
  const std::vector<float> scalars = scalarsAsFloat(volume);
  const std::vector<float> stepOpacity = table.correctedOpacityTable(sd);
  const std::vector<float>& colour = table.colorTable();
  std::vector<float> rgba(4 * static_cast<std::size_t>(table.width()));
  for (int i = 0; i < table.width(); ++i)
  {
    rgba[4 * i + 0] = colour[3 * i + 0];
    rgba[4 * i + 1] = colour[3 * i + 1];
    rgba[4 * i + 2] = colour[3 * i + 2];
    rgba[4 * i + 3] = stepOpacity[i];
  }
  const OccupancyGrid occupancy = computeOccupancy(volume, table, DefaultOccupancyBlockSize);
  std::vector<unsigned char> occupancyBytes(occupancy.occupied.begin(), occupancy.occupied.end());
  for (unsigned char& b : occupancyBytes)
  {
    b = b ? 255 : 0;
  }
  const Box box = volume.pointBox();
  const glm::mat4 ndcToData(ndcToDataMatrix(box, camera, params));

  p.makeCurrent();
  p.ensureProgram(t);
  p.ensureFramebuffer(W, H);
  glFinish();

  // ---- textures, as vtkOpenGLAmbientFieldVolumeMapper::Render makes them ----
  const auto uploadStart = Clock::now();
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  Texture texScalars, texField, texTable, texOccupancy, texDepth;
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_3D, texScalars.id);
  parameters(GL_TEXTURE_3D, params.linearScalars);
  glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, volume.dims[0], volume.dims[1], volume.dims[2], 0, GL_RED, GL_FLOAT,
    scalars.data());
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_3D, texField.id);
  parameters(GL_TEXTURE_3D, false);
  std::array<int, 3> fieldDims{ 1, 1, 1 };
  glm::dvec3 fieldOrigin(0.0), fieldSpacing(1.0);
  if (usesField)
  {
    const FieldGrid& g = field->grid();
    fieldDims = g.dims;
    fieldOrigin = g.origin;
    fieldSpacing = g.spacing;
    const std::vector<float> values = field->toFloat32();
    glTexImage3D(GL_TEXTURE_3D, 0, field->precision() == FieldPrecision::Float16 ? GL_R16F : GL_R32F, g.dims[0],
      g.dims[1], g.dims[2], 0, GL_RED, GL_FLOAT, values.data());
  }
  else
  {
    const float zero = 0.0f; // a complete 3D texture for the sampler (the mapper reuses the scalars')
    glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, 1, 1, 1, 0, GL_RED, GL_FLOAT, &zero);
  }
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, texTable.id);
  parameters(GL_TEXTURE_2D, params.linearScalars);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, table.width(), 1, 0, GL_RGBA, GL_FLOAT, rgba.data());
  glActiveTexture(GL_TEXTURE3);
  glBindTexture(GL_TEXTURE_3D, texOccupancy.id);
  parameters(GL_TEXTURE_3D, false);
  glTexImage3D(GL_TEXTURE_3D, 0, GL_R8, occupancy.dims[0], occupancy.dims[1], occupancy.dims[2], 0, GL_RED,
    GL_UNSIGNED_BYTE, occupancyBytes.data());
  // The depth of opaque geometry: the given one, else a cleared (far) depth buffer.
  glActiveTexture(GL_TEXTURE4);
  glBindTexture(GL_TEXTURE_2D, texDepth.id);
  parameters(GL_TEXTURE_2D, false);
  const std::vector<float> farDepth = params.depth.empty() ? std::vector<float>(pixels, 1.0f) : std::vector<float>();
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, W, H, 0, GL_RED, GL_FLOAT,
    params.depth.empty() ? farDepth.data() : params.depth.data());
  glFinish();
  checkGL("while uploading the textures");
  t.uploadSeconds = since(uploadStart);

  // ---- uniforms, as the mapper sets them ----
  const GLuint prog = p.program;
  glUseProgram(prog);
  auto loc = [&](const char* name) { return glGetUniformLocation(prog, name); };
  auto u3 = [&](const char* name, const glm::dvec3& v)
  { glUniform3f(loc(name), static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)); };
  auto u3i = [&](const char* name, const std::array<int, 3>& v)
  { glUniform3f(loc(name), static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])); };
  glUniformMatrix4fv(loc("in_ndcToData"), 1, GL_FALSE, glm::value_ptr(ndcToData));
  glUniform2f(loc("in_viewportOrigin"), 0.0f, 0.0f);
  glUniform2f(loc("in_viewportSize"), static_cast<float>(W), static_cast<float>(H));
  u3("in_boxMin", box.min);
  u3("in_boxMax", box.max);
  u3("in_dataOrigin", volume.origin);
  u3("in_dataSpacing", volume.spacing);
  u3i("in_dataDims", volume.dims);
  u3("in_fieldOrigin", fieldOrigin);
  u3("in_fieldSpacing", fieldSpacing);
  u3i("in_fieldDimsF", fieldDims);
  glUniform1f(loc("in_r0"), static_cast<float>(table.rangeMin()));
  glUniform1f(loc("in_invRange"), static_cast<float>(1.0 / (table.rangeMax() - table.rangeMin())));
  glUniform1f(loc("in_sampleDistance"), static_cast<float>(sd));
  glUniform1f(loc("in_dim1"), static_cast<float>(params.dim1));
  glUniform1f(loc("in_dim2"), static_cast<float>(params.dim2));
  glUniform1f(loc("in_threshold"), static_cast<float>(params.earlyTermination));
  glUniform1f(loc("in_zeroThreshold"), DefaultZeroThreshold);
  glUniform1f(loc("in_invNorm"), static_cast<float>(1.0 / limits::AmbientNormalisation));
  glUniform1i(loc("in_mode"), static_cast<int>(params.mode));
  glUniform1i(loc("in_interpolation"), static_cast<int>(params.interpolation));
  glUniform1i(loc("in_useField"), usesField ? 1 : 0);
  glUniform1i(loc("in_useDepth"), 1);
  glUniform1i(loc("in_numClipPlanes"), static_cast<int>(params.clipPlanes.size()));
  if (!params.clipPlanes.empty())
  {
    float planes[24];
    for (std::size_t i = 0; i < params.clipPlanes.size(); ++i)
    {
      for (int c = 0; c < 4; ++c)
      {
        planes[4 * i + c] = static_cast<float>(params.clipPlanes[i][c]);
      }
    }
    glUniform4fv(loc("in_clipPlanes"), static_cast<GLsizei>(params.clipPlanes.size()), planes);
  }
  u3i("in_blockDimsF", occupancy.dims);
  glUniform1f(loc("in_blockSize"), static_cast<float>(occupancy.blockSize));
  glUniform1i(loc("in_scalars"), 0);
  glUniform1i(loc("in_field"), 1);
  glUniform1i(loc("in_table"), 2);
  glUniform1i(loc("in_occupancy"), 3);
  glUniform1i(loc("in_depth"), 4);
  checkGL("while setting the fusion uniforms");

  // ---- draw: the fusion fragment on every pixel (no blending; composited below) ----
  glBindFramebuffer(GL_FRAMEBUFFER, p.fbo);
  glViewport(0, 0, W, H);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  glDepthMask(GL_FALSE);
  glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  glBindVertexArray(p.vao);
  auto draw = [&]()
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
  std::vector<float> raw(4 * pixels);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_FLOAT, raw.data());
  t.readbackSeconds = since(readStart);
  glBindVertexArray(0);
  glUseProgram(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  checkGL("while reading the image back");

  // An 8-bit VTK window composites the premultiplied fragment over its background with
  // (ONE, ONE_MINUS_SRC_ALPHA), the fragment's colour clamped to [0, 1] first.
  result.image.width = W;
  result.image.height = H;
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
