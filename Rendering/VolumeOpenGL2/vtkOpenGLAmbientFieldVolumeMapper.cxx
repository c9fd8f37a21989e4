#include "vtkOpenGLAmbientFieldVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLError.h"
#include "vtkOpenGLFramebufferObject.h"
#include "vtkOpenGLGPUVolumeRayCastMapper.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkTextureObject.h"
#include "vtkVolume.h"
#include "vtkWeakPointer.h"
#include "vtk_glew.h"

#include "shadowlessFusionFS.h"
#include "shadowlessImageFS.h"

#include "shadowless/FusionPass.h"

#include <glm/matrix.hpp>

#include <array>
#include <chrono>
#include <map>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkOpenGLAmbientFieldVolumeMapper);

// The shader takes the core's enum values (the builder passes ShadingMode and
// AmbientInterpolation as ints): the mapper's enums must be the same numbers.
static_assert(vtkAmbientFieldVolumeMapper::FUSION == static_cast<int>(shadowless::ShadingMode::Fusion) &&
    vtkAmbientFieldVolumeMapper::AMBIENT_ONLY == static_cast<int>(shadowless::ShadingMode::AmbientOnly) &&
    vtkAmbientFieldVolumeMapper::TRANSMITTED_ONLY == static_cast<int>(shadowless::ShadingMode::TransmittedOnly) &&
    vtkAmbientFieldVolumeMapper::PLAIN_DVR == static_cast<int>(shadowless::ShadingMode::PlainDVR),
  "the mapper's ShadingModes must equal shadowless::ShadingMode");
static_assert(vtkAmbientFieldVolumeMapper::INVERSE_DISTANCE ==
      static_cast<int>(shadowless::AmbientInterpolation::InverseDistance) &&
    vtkAmbientFieldVolumeMapper::MASKED_TRILINEAR ==
      static_cast<int>(shadowless::AmbientInterpolation::MaskedTrilinear) &&
    vtkAmbientFieldVolumeMapper::TRILINEAR == static_cast<int>(shadowless::AmbientInterpolation::Trilinear),
  "the mapper's AmbientInterpolations must equal shadowless::AmbientInterpolation");

namespace
{
void setLinear(vtkTextureObject* t, bool linear)
{
  t->SetMinificationFilter(linear ? vtkTextureObject::Linear : vtkTextureObject::Nearest);
  t->SetMagnificationFilter(linear ? vtkTextureObject::Linear : vtkTextureObject::Nearest);
}

void clampToEdge(vtkTextureObject* t)
{
  t->SetWrapS(vtkTextureObject::ClampToEdge);
  t->SetWrapT(vtkTextureObject::ClampToEdge);
  t->SetWrapR(vtkTextureObject::ClampToEdge);
}

/// Activates textures for one draw and deactivates them, last first, when it goes out
/// of scope: every exit of a draw leaves the texture units as it found them.
class ScopedTextureBinding
{
public:
  ScopedTextureBinding() = default;
  ScopedTextureBinding(const ScopedTextureBinding&) = delete;
  ScopedTextureBinding& operator=(const ScopedTextureBinding&) = delete;
  ~ScopedTextureBinding()
  {
    for (auto it = this->Active.rbegin(); it != this->Active.rend(); ++it)
    {
      (*it)->Deactivate();
    }
  }
  /// Activates t and returns its texture unit.
  int Activate(vtkTextureObject* t)
  {
    t->Activate();
    this->Active.push_back(t);
    return t->GetTextureUnit();
  }

private:
  std::vector<vtkTextureObject*> Active;
};

/// A FusionTexture's upload through vtkTextureObject (the mapper's adapter).
void upload(vtkTextureObject* t, const shadowless::FusionTexture& d)
{
  using shadowless::TexelFormat;
  const bool bytes = d.format == TexelFormat::R8;
  const int components = shadowless::texelComponents(d.format);
  t->SetInternalFormat(d.format == TexelFormat::R16F ? GL_R16F
      : d.format == TexelFormat::RG32F             ? GL_RG32F
      : d.format == TexelFormat::RG16F             ? GL_RG16F
      : d.format == TexelFormat::RGBA32F           ? GL_RGBA32F
      : bytes                                      ? GL_R8
                                                   : GL_R32F);
  t->SetFormat(components == 4 ? GL_RGBA : (components == 2 ? GL_RG : GL_RED));
  t->SetDataType(bytes ? GL_UNSIGNED_BYTE : GL_FLOAT);
  const int type = bytes ? VTK_UNSIGNED_CHAR : VTK_FLOAT;
  std::vector<float> scratch; // the masked field's (V m, m), for this upload only
  void* data = const_cast<void*>(shadowless::uploadTexels(d, scratch));
  if (d.dimensions == 3)
  {
    t->Create3DFromRaw(d.size[0], d.size[1], d.size[2], components, type, data);
  }
  else
  {
    t->Create2DFromRaw(d.size[0], d.size[1], components, type, data);
  }
  setLinear(t, d.linear);
  clampToEdge(t);
}

/// Every FusionUniform through vtkShaderProgram (the mapper's adapter).
void setUniforms(vtkShaderProgram* prog, const shadowless::FusionPassInputs& pass)
{
  using shadowless::UniformType;
  for (const shadowless::FusionUniform& u : pass.uniforms)
  {
    const char* name = u.name.c_str();
    const float* v = u.values.data();
    switch (u.type)
    {
      case UniformType::Int:
        prog->SetUniformi(name, u.intValue);
        break;
      case UniformType::Float:
        prog->SetUniformf(name, v[0]);
        break;
      case UniformType::Vec2:
        prog->SetUniform2f(name, v);
        break;
      case UniformType::Vec3:
        prog->SetUniform3f(name, v);
        break;
      case UniformType::Vec4:
        if (u.elementCount() > 0)
        {
          prog->SetUniform4fv(name, u.elementCount(), v);
        }
        break;
      case UniformType::Mat4:
        prog->SetUniformMatrix4x4(name, const_cast<float*>(v));
        break;
    }
  }
}
} // namespace

// GL objects, owned here and released with the window (the public header stays GL-free).
struct vtkOpenGLAmbientFieldVolumeMapper::GLState
{
  /// A fusion texture kept between frames, re-uploaded only when its source changed.
  struct Slot
  {
    vtkNew<vtkTextureObject> texture;
    bool uploaded = false;
    unsigned long version = 0;
    std::array<int, 3> size{ 0, 0, 0 };
    shadowless::TexelFormat format = shadowless::TexelFormat::R32F;
    bool linear = false;
  };
  std::map<std::string, Slot> textures; ///< by sampler name
  vtkNew<vtkTextureObject> depth;
  vtkNew<vtkOpenGLFramebufferObject> depthFBO; // single-sample copy of the viewport's depth
  vtkNew<vtkTextureObject> image;
  std::unique_ptr<vtkOpenGLQuadHelper> fusionQuad;
  std::unique_ptr<vtkOpenGLQuadHelper> imageQuad;
  int depthSize[2] = { 0, 0 };
  int depthFormat = -1;
  int max3DTextureSize = 0; ///< the window's GL_MAX_3D_TEXTURE_SIZE, once asked
  // Weak: a window can die without releasing this mapper (its volume was given another
  // mapper first); its GL objects die with it, and a new window may get its address.
  vtkWeakPointer<vtkOpenGLRenderWindow> window;

  /// Each object releases through the resource callback of the window it was made in
  /// (VTK's, whatever w is); once that window is gone, there is nothing left to free.
  void release(vtkWindow* w)
  {
    for (auto& slot : this->textures)
    {
      slot.second.texture->ReleaseGraphicsResources(w);
    }
    this->textures.clear();
    this->depth->ReleaseGraphicsResources(w);
    this->image->ReleaseGraphicsResources(w);
    for (vtkOpenGLQuadHelper* quad : { this->fusionQuad.get(), this->imageQuad.get() })
    {
      if (quad)
      {
        quad->ReleaseGraphicsResources(w);
      }
    }
    this->depthFBO->ReleaseGraphicsResources(w);
    this->fusionQuad.reset();
    this->imageQuad.reset();
    this->depthSize[0] = this->depthSize[1] = 0;
    this->max3DTextureSize = 0;
    this->window = nullptr;
  }

  /// Releases what belongs to another window and gives every texture this one.
  void useWindow(vtkOpenGLRenderWindow* renWin)
  {
    if (this->window != renWin)
    {
      this->release(this->window);
      renWin->MakeCurrent(); // releasing made the other window's context current
    }
    this->window = renWin;
    this->depth->SetContext(renWin);
    this->image->SetContext(renWin);
    for (auto& slot : this->textures)
    {
      slot.second.texture->SetContext(renWin);
    }
  }

  int maxTextureSize()
  {
    if (this->max3DTextureSize == 0)
    {
      glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &this->max3DTextureSize);
    }
    return this->max3DTextureSize;
  }

  void copyDepth(vtkOpenGLRenderWindow* renWin, const int viewport[4]);
  void uploadTextures(const shadowless::FusionPassInputs& pass);
  vtkShaderProgram* readyFusionProgram(vtkOpenGLRenderWindow* renWin);
  void bindTextures(vtkShaderProgram* prog, const shadowless::FusionPassInputs& pass, ScopedTextureBinding& bound);
  std::vector<float> readDepth(vtkOpenGLRenderWindow* renWin, int width, int height);
  void drawImage(vtkOpenGLRenderWindow* renWin, const float* rgba, int width, int height);
};

// The depth of the opaque geometry drawn so far in this viewport: a blit (resolving
// multisampling) into our own FBO, whose depth texture must have the render
// framebuffer's depth format exactly (glBlitFramebuffer rejects any mismatch).
void vtkOpenGLAmbientFieldVolumeMapper::GLState::copyDepth(vtkOpenGLRenderWindow* renWin, const int viewport[4])
{
  const int x0 = viewport[0], y0 = viewport[1], width = viewport[2], height = viewport[3];
  vtkOpenGLState* ostate = renWin->GetState();
  GLint depthBits = 0, depthType = 0;
  glGetFramebufferAttachmentParameteriv(
    GL_READ_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE, &depthBits);
  glGetFramebufferAttachmentParameteriv(
    GL_READ_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_COMPONENT_TYPE, &depthType);
  const int format = depthType == GL_FLOAT ? vtkTextureObject::Float32
    : depthBits == 16                      ? vtkTextureObject::Fixed16
    : depthBits == 24                      ? vtkTextureObject::Fixed24
                                           : vtkTextureObject::Fixed32;
  if (this->depthSize[0] != width || this->depthSize[1] != height || this->depthFormat != format)
  {
    this->depth->AllocateDepth(width, height, format);
    setLinear(this->depth, false);
    clampToEdge(this->depth);
    this->depthFBO->SetContext(renWin);
    ostate->PushFramebufferBindings();
    this->depthFBO->Bind();
    this->depthFBO->AddDepthAttachment(this->depth);
    ostate->PopFramebufferBindings();
    this->depthSize[0] = width;
    this->depthSize[1] = height;
    this->depthFormat = format;
  }
  ostate->PushDrawFramebufferBinding();
  this->depthFBO->Bind(GL_DRAW_FRAMEBUFFER);
  ostate->vtkglBlitFramebuffer(
    x0, y0, x0 + width, y0 + height, 0, 0, width, height, GL_DEPTH_BUFFER_BIT, GL_NEAREST);
  ostate->PopDrawFramebufferBinding();
}

void vtkOpenGLAmbientFieldVolumeMapper::GLState::uploadTextures(const shadowless::FusionPassInputs& pass)
{
  for (const shadowless::FusionTexture& d : pass.textures)
  {
    if (d.format == shadowless::TexelFormat::Depth)
    {
      continue; // copyDepth's
    }
    Slot& s = this->textures[d.sampler];
    if (s.uploaded && s.version == d.version && s.size == d.size && s.format == d.format && s.linear == d.linear)
    {
      continue;
    }
    s.texture->SetContext(this->window);
    upload(s.texture, d);
    s.uploaded = true;
    s.version = d.version;
    s.size = d.size;
    s.format = d.format;
    s.linear = d.linear;
  }
}

vtkShaderProgram* vtkOpenGLAmbientFieldVolumeMapper::GLState::readyFusionProgram(vtkOpenGLRenderWindow* renWin)
{
  if (this->fusionQuad)
  {
    renWin->GetShaderCache()->ReadyShaderProgram(this->fusionQuad->Program);
    return this->fusionQuad->Program;
  }
  const std::string fs = vtkOpenGLAmbientFieldVolumeMapper::GetFusionShaderTemplate();
  this->fusionQuad.reset(new vtkOpenGLQuadHelper(renWin, nullptr, fs.c_str(), ""));
  if (!this->fusionQuad->Program || !this->fusionQuad->Program->GetCompiled())
  {
    this->fusionQuad.reset();
    return nullptr;
  }
  return this->fusionQuad->Program;
}

void vtkOpenGLAmbientFieldVolumeMapper::GLState::bindTextures(
  vtkShaderProgram* prog, const shadowless::FusionPassInputs& pass, ScopedTextureBinding& bound)
{
  for (const shadowless::FusionTexture& d : pass.textures)
  {
    vtkTextureObject* t =
      d.format == shadowless::TexelFormat::Depth ? this->depth.Get() : this->textures[d.sampler].texture.Get();
    prog->SetUniformi(d.sampler.c_str(), bound.Activate(t));
  }
}

std::vector<float> vtkOpenGLAmbientFieldVolumeMapper::GLState::readDepth(
  vtkOpenGLRenderWindow* renWin, int width, int height)
{
  std::vector<float> values(static_cast<std::size_t>(width) * height);
  vtkOpenGLState* ostate = renWin->GetState();
  ostate->PushReadFramebufferBinding();
  this->depthFBO->Bind(GL_READ_FRAMEBUFFER);
  glReadPixels(0, 0, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, values.data());
  ostate->PopReadFramebufferBinding();
  return values;
}

void vtkOpenGLAmbientFieldVolumeMapper::GLState::drawImage(
  vtkOpenGLRenderWindow* renWin, const float* rgba, int width, int height)
{
  this->image->SetInternalFormat(GL_RGBA32F);
  this->image->Create2DFromRaw(width, height, 4, VTK_FLOAT, const_cast<float*>(rgba));
  setLinear(this->image, false);
  clampToEdge(this->image);
  if (!this->imageQuad)
  {
    this->imageQuad.reset(new vtkOpenGLQuadHelper(renWin, nullptr, shadowlessImageFS, ""));
  }
  else
  {
    renWin->GetShaderCache()->ReadyShaderProgram(this->imageQuad->Program);
  }
  ScopedTextureBinding bound;
  this->imageQuad->Program->SetUniformi("in_image", bound.Activate(this->image));
  this->imageQuad->Render();
}

vtkOpenGLAmbientFieldVolumeMapper::vtkOpenGLAmbientFieldVolumeMapper()
  : LastRenderSeconds(0.0)
  , GL(new GLState)
{
}

vtkOpenGLAmbientFieldVolumeMapper::~vtkOpenGLAmbientFieldVolumeMapper()
{
  if (this->BlendDelegate)
  {
    this->BlendDelegate->Delete();
  }
}

void vtkOpenGLAmbientFieldVolumeMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  if (this->BlendDelegate)
  {
    this->BlendDelegate->ReleaseGraphicsResources(window);
  }
  this->GL->release(window);
  this->Superclass::ReleaseGraphicsResources(window);
}

std::string vtkOpenGLAmbientFieldVolumeMapper::GetFusionShaderTemplate()
{
  return shadowless::fusionShaderSource(shadowlessFusionFS);
}

void vtkOpenGLAmbientFieldVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  vtkOpenGLRenderWindow* renWin = vtkOpenGLRenderWindow::SafeDownCast(ren ? ren->GetRenderWindow() : nullptr);
  if (!renWin)
  {
    this->SetLastError("vtkOpenGLAmbientFieldVolumeMapper: needs an OpenGL render window");
    return;
  }
  this->GL->useWindow(renWin);
  this->WatchPrecompute(ren); // the interactor an asynchronous precompute polls with

  PreparedView v;
  if (!this->PrepareInput(vol, v))
  {
    return;
  }
  if (this->DelegatesBlendMode() && this->RenderBackend == GPU)
  {
    this->DrawDelegatedBlend(ren, vol, v);
    return;
  } // with RenderBackend CPU, RenderCPU() refuses the blend mode
  const auto start = std::chrono::steady_clock::now();
  int viewport[4]; // x, y, width, height
  ren->GetTiledSizeAndOrigin(&viewport[2], &viewport[3], &viewport[0], &viewport[1]);
  if (viewport[2] < 1 || viewport[3] < 1)
  {
    return;
  }
  // The state this pass changes, restored on every exit.
  vtkOpenGLState* ostate = renWin->GetState();
  vtkOpenGLState::ScopedglEnableDisable depthSaver(ostate, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglEnableDisable blendSaver(ostate, GL_BLEND);
  vtkOpenGLState::ScopedglBlendFuncSeparate blendFuncSaver(ostate);
  vtkOpenGLState::ScopedglDepthMask depthMaskSaver(ostate);

  this->GL->copyDepth(renWin, viewport);
  ostate->vtkglDisable(GL_DEPTH_TEST);
  ostate->vtkglDepthMask(GL_FALSE);
  ostate->vtkglEnable(GL_BLEND);
  // Premultiplied colour over what is there (vtkVolumeStateRAII's convention).
  ostate->vtkglBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);

  const bool drawn = this->RenderBackend == CPU ? this->DrawCPUImage(ren, vol, renWin, viewport)
                                                : this->DrawFusionQuad(ren, vol, renWin, v, viewport);
  if (drawn)
  {
    this->LastRenderSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
}

void vtkOpenGLAmbientFieldVolumeMapper::FillFusionScene(
  vtkRenderer* ren, const PreparedView& v, const int viewport[4], shadowless::FusionPassScene& s)
{
  s.volume.data = v.Scalars;
  s.volume.type = shadowless::ScalarType::Float32;
  s.volume.dims = { v.Dims[0], v.Dims[1], v.Dims[2] };
  s.volume.spacing = glm::dvec3(v.Spacing[0], v.Spacing[1], v.Spacing[2]);
  s.volume.origin = glm::dvec3(v.Origin[0], v.Origin[1], v.Origin[2]);
  s.volume.cellCentred = v.CellData;
  s.linear = v.LinearInterpolation;
  s.gradientOpacity = v.GradientOpacity;
  s.gradientTableWidth = v.GradientTableWidth;
  s.gradientMaxMagnitude = v.GradientMaxMagnitude;
  s.tableWidth = v.TableWidth;
  s.colour = v.Color;
  s.stepOpacity = v.StepOpacity;
  s.rangeMin = v.ScalarRange[0];
  s.rangeMax = v.ScalarRange[1];
  if (v.UsesField)
  {
    s.field = v.Field;
    s.fieldGrid.dims = { v.FieldDims[0], v.FieldDims[1], v.FieldDims[2] };
    s.fieldGrid.spacing = glm::dvec3(v.FieldSpacing[0], v.FieldSpacing[1], v.FieldSpacing[2]);
    s.fieldGrid.origin = glm::dvec3(v.FieldOrigin[0], v.FieldOrigin[1], v.FieldOrigin[2]);
    s.fieldPrecision =
      this->FieldPrecision == FLOAT16 ? shadowless::FieldPrecision::Float16 : shadowless::FieldPrecision::Float32;
  }
  s.blockDims = { v.BlockDims[0], v.BlockDims[1], v.BlockDims[2] };
  s.blockSize = v.BlockSize;
  s.clampColorToOpacity = this->ClampColorToOpacity != 0;
  s.occupied = v.Occupancy;
  // NDC -> unrotated dataset coordinates; the depth is copyDepth's.
  vtkMatrix4x4* w2n = ren->GetActiveCamera()->GetCompositeProjectionTransformMatrix(
    static_cast<double>(viewport[2]) / viewport[3], -1, 1);
  s.ndcToData = glm::inverse(
    shadowless::matrixFromRowMajor(w2n->GetData()) * shadowless::matrixFromRowMajor(v.DataToWorld));
  s.viewportOrigin = { viewport[0], viewport[1] };
  s.viewportSize = { viewport[2], viewport[3] };
  s.sampleDistance = v.SampleDistance;
  s.dim1 = this->Dim1;
  s.dim2 = this->Dim2;
  s.exposure = this->Exposure;
  s.earlyTermination = this->EarlyTerminationThreshold;
  s.mode = static_cast<shadowless::ShadingMode>(this->ShadingMode);
  s.interpolation = static_cast<shadowless::AmbientInterpolation>(this->AmbientInterpolation);
  for (int i = 0; i < v.NumberOfClipPlanes; ++i)
  {
    s.clipPlanes.emplace_back(v.ClipPlanes[i][0], v.ClipPlanes[i][1], v.ClipPlanes[i][2], v.ClipPlanes[i][3]);
  }
  s.crop.enabled = v.Cropping != 0;
  s.crop.lo = glm::dvec3(v.CropLo[0], v.CropLo[1], v.CropLo[2]);
  s.crop.hi = glm::dvec3(v.CropHi[0], v.CropHi[1], v.CropHi[2]);
  s.crop.flags = v.CropFlags;
  s.scalarsVersion = v.ScalarsVersion;
  s.tableVersion = v.TableVersion;
  s.fieldVersion = v.FieldVersion;
  s.occupancyVersion = v.OccupancyVersion;
}

void vtkOpenGLAmbientFieldVolumeMapper::FillKeyLights(
  const shadowless::KeyLightFrame& lights, shadowless::FusionPassScene& s)
{
  s.keyLights = lights.lights;
  for (std::size_t k = 0; k < lights.versions.size() && k < s.shadowVersions.size(); ++k)
  {
    s.shadowVersions[k] = lights.versions[k];
  }
  s.shade = lights.shade;
  s.material = lights.material;
  s.transmitted = lights.transmitted;
  s.interfaceWeight = lights.interfaceWeight;
}

bool vtkOpenGLAmbientFieldVolumeMapper::DrawFusionQuad(
  vtkRenderer* ren, vtkVolume* vol, vtkOpenGLRenderWindow* renWin, const PreparedView& v, const int viewport[4])
{
  GLState& gl = *this->GL;
  const std::array<int, 3> fieldDims{ v.FieldDims[0], v.FieldDims[1], v.FieldDims[2] };
  const std::string oversized = shadowless::oversizedTextureError(
    { v.Dims[0], v.Dims[1], v.Dims[2] }, v.UsesField ? &fieldDims : nullptr, gl.maxTextureSize());
  if (!oversized.empty())
  {
    this->SetLastError("vtkOpenGLAmbientFieldVolumeMapper: " + oversized);
    return false;
  }
  shadowless::KeyLightFrame lights;
  if (!this->PrepareKeyLights(ren, vol, v, lights))
  {
    return false;
  }
  shadowless::FusionPassInputs pass;
  try
  {
    shadowless::FusionPassScene scene;
    this->FillFusionScene(ren, v, viewport, scene);
    FillKeyLights(lights, scene);
    pass = shadowless::buildFusionPass(scene);
  }
  catch (const std::exception& e)
  {
    this->SetLastError(std::string("vtkOpenGLAmbientFieldVolumeMapper: ") + e.what());
    return false;
  }
  gl.uploadTextures(pass);
  vtkShaderProgram* prog = gl.readyFusionProgram(renWin);
  if (!prog)
  {
    this->SetLastError("vtkOpenGLAmbientFieldVolumeMapper: the fusion shader did not compile");
    return false;
  }
  setUniforms(prog, pass);
  ScopedTextureBinding bound;
  gl.bindTextures(prog, pass, bound);
  gl.fusionQuad->Render();
  vtkOpenGLCheckErrorMacro("after the fusion pass");
  return true;
}

bool vtkOpenGLAmbientFieldVolumeMapper::DrawCPUImage(
  vtkRenderer* ren, vtkVolume* vol, vtkOpenGLRenderWindow* renWin, const int viewport[4])
{
  const int width = viewport[2], height = viewport[3];
  const std::vector<float> depth = this->GL->readDepth(renWin, width, height);
  std::vector<float> rgba(4 * static_cast<std::size_t>(width) * height);
  if (!this->RenderCPU(ren, vol, rgba.data(), width, height, depth.data()))
  {
    return false;
  }
  this->GL->drawImage(renWin, rgba.data(), width, height);
  return true;
}

//------------------------------------------------------------------------------
// Blend modes VTK's ray caster draws (docs/mapper.md, "Blend modes"). The delegate reads
// this mapper's input connection (no copy of the data here; it uploads its own texture),
// scalar selection, clipping planes, cropping, average-intensity range, mask, jittering and
// sample-distance settings, and samples at this mapper's resolved SampleDistance.
void vtkOpenGLAmbientFieldVolumeMapper::ConfigureBlendDelegate(const PreparedView& v)
{
  if (!this->BlendDelegate)
  {
    this->BlendDelegate = vtkOpenGLGPUVolumeRayCastMapper::New();
  }
  vtkGPUVolumeRayCastMapper* d = this->BlendDelegate;
  d->SetInputConnection(this->GetInputConnection(0, 0));
  d->SetBlendMode(this->BlendMode);
  d->SetScalarMode(this->ScalarMode);
  if (this->ArrayAccessMode == VTK_GET_ARRAY_BY_NAME)
  {
    d->SelectScalarArray(this->ArrayName);
  }
  else
  {
    d->SelectScalarArray(this->ArrayId);
  }
  d->SetClippingPlanes(this->ClippingPlanes);
  d->SetCropping(this->Cropping);
  d->SetCroppingRegionPlanes(this->CroppingRegionPlanes);
  d->SetCroppingRegionFlags(this->CroppingRegionFlags);
  d->SetAverageIPScalarRange(this->AverageIPScalarRange);
  d->SetAutoAdjustSampleDistances(this->AutoAdjustSampleDistances);
  d->SetLockSampleDistanceToInputSpacing(this->LockSampleDistanceToInputSpacing);
  d->SetUseJittering(this->UseJittering);
  d->SetMaskInput(this->GetMaskInput());
  d->SetSampleDistance(static_cast<float>(v.SampleDistance));
}

void vtkOpenGLAmbientFieldVolumeMapper::DrawDelegatedBlend(vtkRenderer* ren, vtkVolume* vol, const PreparedView& v)
{
  const auto start = std::chrono::steady_clock::now();
  this->ConfigureBlendDelegate(v);
  this->BlendDelegate->Render(ren, vol);
  this->LastRenderSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void vtkOpenGLAmbientFieldVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "LastRenderSeconds: " << this->LastRenderSeconds << "\n";
  os << indent << "BlendDelegate: " << (this->BlendDelegate ? "made (an intensity projection was drawn)" : "none")
     << "\n";
}
