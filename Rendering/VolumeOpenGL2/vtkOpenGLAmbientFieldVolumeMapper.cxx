#include "vtkOpenGLAmbientFieldVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLError.h"
#include "vtkOpenGLFramebufferObject.h"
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

#include "shadowless/FusionRayCaster.h"
#include "shadowless/Interpolation.h"
#include "shadowless/Limits.h"

#include <glm/gtc/type_ptr.hpp>
#include <glm/mat4x4.hpp>

#include <chrono>
#include <sstream>
#include <vector>

vtkStandardNewMacro(vtkOpenGLAmbientFieldVolumeMapper);

// GL objects, owned here and released with the window (the public header stays GL-free).
struct vtkOpenGLAmbientFieldVolumeMapper::GLState
{
  vtkNew<vtkTextureObject> scalars;
  vtkNew<vtkTextureObject> field;
  vtkNew<vtkTextureObject> table;
  vtkNew<vtkTextureObject> depth;
  vtkNew<vtkTextureObject> image;
  vtkNew<vtkOpenGLFramebufferObject> depthFBO; // single-sample copy of the viewport's depth
  vtkNew<vtkTextureObject> occupancy;
  unsigned long occupancyVersion = 0;
  std::unique_ptr<vtkOpenGLQuadHelper> fusionQuad;
  std::unique_ptr<vtkOpenGLQuadHelper> imageQuad;
  unsigned long scalarsVersion = 0;
  bool scalarsLinear = true;
  unsigned long fieldVersion = 0;
  unsigned long tableVersion = 0;
  bool tableLinear = true;
  int depthSize[2] = { 0, 0 };
  int depthFormat = -1;
  // Weak: a window can die without releasing this mapper (its volume was given another
  // mapper first); its GL objects die with it, and a new window may get its address.
  vtkWeakPointer<vtkOpenGLRenderWindow> window;

  /// Each object releases through the resource callback of the window it was made in
  /// (VTK's, whatever w is); once that window is gone, there is nothing left to free.
  void release(vtkWindow* w)
  {
    for (vtkTextureObject* t : { scalars.Get(), field.Get(), table.Get(), depth.Get(), image.Get(), occupancy.Get() })
    {
      t->ReleaseGraphicsResources(w);
    }
    if (fusionQuad)
    {
      fusionQuad->ReleaseGraphicsResources(w);
    }
    if (imageQuad)
    {
      imageQuad->ReleaseGraphicsResources(w);
    }
    depthFBO->ReleaseGraphicsResources(w);
    fusionQuad.reset();
    imageQuad.reset();
    scalarsVersion = fieldVersion = tableVersion = occupancyVersion = 0;
    depthSize[0] = depthSize[1] = 0;
    window = nullptr;
  }
};

vtkOpenGLAmbientFieldVolumeMapper::vtkOpenGLAmbientFieldVolumeMapper()
  : LastRenderSeconds(0.0)
  , GL(new GLState)
{
}

vtkOpenGLAmbientFieldVolumeMapper::~vtkOpenGLAmbientFieldVolumeMapper() = default;

void vtkOpenGLAmbientFieldVolumeMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  this->GL->release(window);
  this->Superclass::ReleaseGraphicsResources(window);
}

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
} // namespace

void vtkOpenGLAmbientFieldVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  vtkOpenGLRenderWindow* renWin = vtkOpenGLRenderWindow::SafeDownCast(ren ? ren->GetRenderWindow() : nullptr);
  if (!renWin)
  {
    this->SetLastError("vtkOpenGLAmbientFieldVolumeMapper: needs an OpenGL render window");
    return;
  }
  GLState& gl = *this->GL;
  if (gl.window != renWin)
  {
    gl.release(gl.window);
    renWin->MakeCurrent(); // releasing made the other window's context current
  }
  gl.window = renWin;
  this->WatchPrecompute(ren); // the interactor an asynchronous precompute polls with

  PreparedView v;
  if (!this->PrepareInput(vol, v))
  {
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  int width, height, x0, y0;
  ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  if (width < 1 || height < 1)
  {
    return;
  }
  vtkOpenGLState* ostate = renWin->GetState();
  vtkOpenGLState::ScopedglEnableDisable depthSaver(ostate, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglEnableDisable blendSaver(ostate, GL_BLEND);
  vtkOpenGLState::ScopedglBlendFuncSeparate blendFuncSaver(ostate);
  vtkOpenGLState::ScopedglDepthMask depthMaskSaver(ostate);

  // The depth of the opaque geometry drawn so far in this viewport.
  for (vtkTextureObject* t :
    { gl.scalars.Get(), gl.field.Get(), gl.table.Get(), gl.depth.Get(), gl.image.Get(), gl.occupancy.Get() })
  {
    t->SetContext(renWin);
  }
  // Blit (resolving multisampling) into our own FBO, whose depth texture must have the
  // render framebuffer's depth format exactly: glBlitFramebuffer rejects any mismatch.
  GLint depthBits = 0, depthType = 0;
  glGetFramebufferAttachmentParameteriv(
    GL_READ_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE, &depthBits);
  glGetFramebufferAttachmentParameteriv(
    GL_READ_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_COMPONENT_TYPE, &depthType);
  const int depthFormat = depthType == GL_FLOAT ? vtkTextureObject::Float32
    : depthBits == 16                         ? vtkTextureObject::Fixed16
    : depthBits == 24                         ? vtkTextureObject::Fixed24
                                              : vtkTextureObject::Fixed32;
  if (gl.depthSize[0] != width || gl.depthSize[1] != height || gl.depthFormat != depthFormat)
  {
    gl.depth->AllocateDepth(width, height, depthFormat);
    gl.depth->SetMinificationFilter(vtkTextureObject::Nearest);
    gl.depth->SetMagnificationFilter(vtkTextureObject::Nearest);
    clampToEdge(gl.depth);
    gl.depthFBO->SetContext(renWin);
    ostate->PushFramebufferBindings();
    gl.depthFBO->Bind();
    gl.depthFBO->AddDepthAttachment(gl.depth);
    ostate->PopFramebufferBindings();
    gl.depthSize[0] = width;
    gl.depthSize[1] = height;
    gl.depthFormat = depthFormat;
  }
  ostate->PushDrawFramebufferBinding();
  gl.depthFBO->Bind(GL_DRAW_FRAMEBUFFER);
  ostate->vtkglBlitFramebuffer(
    x0, y0, x0 + width, y0 + height, 0, 0, width, height, GL_DEPTH_BUFFER_BIT, GL_NEAREST);
  ostate->PopDrawFramebufferBinding();
  gl.depth->Activate();

  ostate->vtkglDisable(GL_DEPTH_TEST);
  ostate->vtkglDepthMask(GL_FALSE);
  ostate->vtkglEnable(GL_BLEND);
  // Premultiplied colour over what is there (vtkVolumeStateRAII's convention).
  ostate->vtkglBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);

  if (this->RenderBackend == CPU)
  {
    std::vector<float> depth(static_cast<std::size_t>(width) * height);
    ostate->PushReadFramebufferBinding();
    gl.depthFBO->Bind(GL_READ_FRAMEBUFFER);
    glReadPixels(0, 0, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
    ostate->PopReadFramebufferBinding();
    std::vector<float> rgba(4 * static_cast<std::size_t>(width) * height);
    if (!this->RenderCPU(ren, vol, rgba.data(), width, height, depth.data()))
    {
      gl.depth->Deactivate();
      return;
    }
    gl.image->SetInternalFormat(GL_RGBA32F);
    gl.image->Create2DFromRaw(width, height, 4, VTK_FLOAT, rgba.data());
    setLinear(gl.image, false);
    clampToEdge(gl.image);
    if (!gl.imageQuad)
    {
      gl.imageQuad.reset(new vtkOpenGLQuadHelper(renWin, nullptr, shadowlessImageFS, ""));
    }
    else
    {
      renWin->GetShaderCache()->ReadyShaderProgram(gl.imageQuad->Program);
    }
    gl.image->Activate();
    gl.imageQuad->Program->SetUniformi("in_image", gl.image->GetTextureUnit());
    gl.imageQuad->Render();
    gl.image->Deactivate();
    gl.depth->Deactivate();
    this->LastRenderSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return;
  }

  // Textures, re-uploaded only when their source changed.
  if (gl.scalarsVersion != v.ScalarsVersion || gl.scalarsLinear != v.LinearInterpolation)
  {
    int maxSize = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &maxSize);
    if (v.Dims[0] > maxSize || v.Dims[1] > maxSize || v.Dims[2] > maxSize)
    {
      std::ostringstream msg;
      msg << "vtkOpenGLAmbientFieldVolumeMapper: the volume is " << v.Dims[0] << "x" << v.Dims[1] << "x"
          << v.Dims[2] << "; this GPU's 3D textures are limited to " << maxSize << " per axis";
      this->SetLastError(msg.str());
      gl.depth->Deactivate();
      return;
    }
    gl.scalars->SetInternalFormat(GL_R32F);
    gl.scalars->SetFormat(GL_RED);
    gl.scalars->SetDataType(GL_FLOAT);
    gl.scalars->Create3DFromRaw(v.Dims[0], v.Dims[1], v.Dims[2], 1, VTK_FLOAT, const_cast<float*>(v.Scalars));
    setLinear(gl.scalars, v.LinearInterpolation);
    clampToEdge(gl.scalars);
    gl.scalarsVersion = v.ScalarsVersion;
    gl.scalarsLinear = v.LinearInterpolation;
  }
  if (v.UsesField && gl.fieldVersion != v.FieldVersion)
  {
    gl.field->SetInternalFormat(this->FieldPrecision == FLOAT16 ? GL_R16F : GL_R32F);
    gl.field->SetFormat(GL_RED);
    gl.field->SetDataType(GL_FLOAT);
    gl.field->Create3DFromRaw(
      v.FieldDims[0], v.FieldDims[1], v.FieldDims[2], 1, VTK_FLOAT, const_cast<float*>(v.Field));
    setLinear(gl.field, false);
    clampToEdge(gl.field);
    gl.fieldVersion = v.FieldVersion;
  }
  if (gl.tableVersion != v.TableVersion || gl.tableLinear != v.LinearInterpolation)
  {
    std::vector<float> rgba(4 * static_cast<std::size_t>(v.TableWidth));
    for (int i = 0; i < v.TableWidth; ++i)
    {
      rgba[4 * i + 0] = v.Color[3 * i + 0];
      rgba[4 * i + 1] = v.Color[3 * i + 1];
      rgba[4 * i + 2] = v.Color[3 * i + 2];
      rgba[4 * i + 3] = v.StepOpacity[i];
    }
    gl.table->SetInternalFormat(GL_RGBA32F);
    gl.table->Create2DFromRaw(v.TableWidth, 1, 4, VTK_FLOAT, rgba.data());
    setLinear(gl.table, v.LinearInterpolation);
    clampToEdge(gl.table);
    gl.tableVersion = v.TableVersion;
    gl.tableLinear = v.LinearInterpolation;
  }

  if (gl.occupancyVersion != v.OccupancyVersion)
  {
    gl.occupancy->SetInternalFormat(GL_R8);
    gl.occupancy->SetFormat(GL_RED);
    gl.occupancy->SetDataType(GL_UNSIGNED_BYTE);
    std::vector<unsigned char> bytes(v.Occupancy,
      v.Occupancy + static_cast<std::size_t>(v.BlockDims[0]) * v.BlockDims[1] * v.BlockDims[2]);
    for (unsigned char& b : bytes)
    {
      b = b ? 255 : 0;
    }
    gl.occupancy->Create3DFromRaw(
      v.BlockDims[0], v.BlockDims[1], v.BlockDims[2], 1, VTK_UNSIGNED_CHAR, bytes.data());
    setLinear(gl.occupancy, false);
    clampToEdge(gl.occupancy);
    gl.occupancyVersion = v.OccupancyVersion;
  }
  if (!gl.fusionQuad)
  {
    gl.fusionQuad.reset(new vtkOpenGLQuadHelper(renWin, nullptr, shadowlessFusionFS, ""));
    if (!gl.fusionQuad->Program || !gl.fusionQuad->Program->GetCompiled())
    {
      this->SetLastError("vtkOpenGLAmbientFieldVolumeMapper: the fusion shader did not compile");
      gl.fusionQuad.reset();
      gl.depth->Deactivate();
      return;
    }
  }
  else
  {
    renWin->GetShaderCache()->ReadyShaderProgram(gl.fusionQuad->Program);
  }
  vtkShaderProgram* prog = gl.fusionQuad->Program;

  // NDC -> unrotated dataset coordinates.
  const double aspect = static_cast<double>(width) / height;
  vtkMatrix4x4* w2n = ren->GetActiveCamera()->GetCompositeProjectionTransformMatrix(aspect, -1, 1);
  const glm::dmat4 ndcToData = glm::inverse(shadowless::matrixFromRowMajor(w2n->GetData()) * shadowless::matrixFromRowMajor(v.DataToWorld));
  glm::mat4 m(ndcToData);
  prog->SetUniformMatrix4x4("in_ndcToData", glm::value_ptr(m));
  const float vpo[2] = { static_cast<float>(x0), static_cast<float>(y0) };
  const float vps[2] = { static_cast<float>(width), static_cast<float>(height) };
  prog->SetUniform2f("in_viewportOrigin", vpo);
  prog->SetUniform2f("in_viewportSize", vps);
  prog->SetUniform3f("in_boxMin", v.BoxMin);
  prog->SetUniform3f("in_boxMax", v.BoxMax);
  prog->SetUniform3f("in_dataOrigin", v.Origin);
  prog->SetUniform3f("in_dataSpacing", v.Spacing);
  const double dims[3] = { double(v.Dims[0]), double(v.Dims[1]), double(v.Dims[2]) };
  prog->SetUniform3f("in_dataDims", dims);
  prog->SetUniform3f("in_fieldOrigin", v.FieldOrigin);
  prog->SetUniform3f("in_fieldSpacing", v.FieldSpacing);
  const double fdims[3] = { double(v.FieldDims[0]), double(v.FieldDims[1]), double(v.FieldDims[2]) };
  prog->SetUniform3f("in_fieldDimsF", fdims);
  prog->SetUniformf("in_r0", static_cast<float>(v.ScalarRange[0]));
  prog->SetUniformf("in_invRange", static_cast<float>(1.0 / (v.ScalarRange[1] - v.ScalarRange[0])));
  prog->SetUniformf("in_sampleDistance", static_cast<float>(v.SampleDistance));
  prog->SetUniformf("in_dim1", static_cast<float>(this->Dim1));
  prog->SetUniformf("in_dim2", static_cast<float>(this->Dim2));
  prog->SetUniformf("in_threshold", static_cast<float>(this->EarlyTerminationThreshold));
  prog->SetUniformf("in_zeroThreshold", shadowless::DefaultZeroThreshold);
  prog->SetUniformf("in_invNorm", static_cast<float>(1.0 / shadowless::limits::AmbientNormalisation));
  prog->SetUniformi("in_mode", this->ShadingMode);
  prog->SetUniformi("in_interpolation", this->AmbientInterpolation);
  prog->SetUniformi("in_useField", v.UsesField ? 1 : 0);
  prog->SetUniformi("in_useDepth", 1);
  prog->SetUniformi("in_numClipPlanes", v.NumberOfClipPlanes);
  if (v.NumberOfClipPlanes > 0)
  {
    float planes[24];
    for (int i = 0; i < v.NumberOfClipPlanes; ++i)
    {
      for (int c = 0; c < 4; ++c)
      {
        planes[4 * i + c] = static_cast<float>(v.ClipPlanes[i][c]);
      }
    }
    prog->SetUniform4fv("in_clipPlanes", v.NumberOfClipPlanes, planes);
  }
  const double bdims[3] = { double(v.BlockDims[0]), double(v.BlockDims[1]), double(v.BlockDims[2]) };
  prog->SetUniform3f("in_blockDimsF", bdims);
  prog->SetUniformf("in_blockSize", static_cast<float>(v.BlockSize));

  gl.scalars->Activate();
  gl.table->Activate();
  gl.occupancy->Activate();
  prog->SetUniformi("in_occupancy", gl.occupancy->GetTextureUnit());
  prog->SetUniformi("in_scalars", gl.scalars->GetTextureUnit());
  prog->SetUniformi("in_table", gl.table->GetTextureUnit());
  prog->SetUniformi("in_depth", gl.depth->GetTextureUnit());
  if (v.UsesField)
  {
    gl.field->Activate();
    prog->SetUniformi("in_field", gl.field->GetTextureUnit());
  }
  else
  {
    // A sampler must still point at a 3D texture unit: reuse the scalars'.
    prog->SetUniformi("in_field", gl.scalars->GetTextureUnit());
  }
  gl.fusionQuad->Render();
  if (v.UsesField)
  {
    gl.field->Deactivate();
  }
  gl.occupancy->Deactivate();
  gl.table->Deactivate();
  gl.scalars->Deactivate();
  gl.depth->Deactivate();
  vtkOpenGLCheckErrorMacro("after the fusion pass");
  this->LastRenderSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void vtkOpenGLAmbientFieldVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "LastRenderSeconds: " << this->LastRenderSeconds << "\n";
}
