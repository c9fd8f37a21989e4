/**
 * @class   vtkOpenGLAmbientFieldVolumeMapper
 * @brief   OpenGL implementation of vtkAmbientFieldVolumeMapper
 *
 * Copies the depth buffer of the opaque geometry already drawn and runs the fusion ray
 * loop of glsl/shadowlessFusionFS.glsl over a full-viewport quad, blending premultiplied
 * colour over the framebuffer. The shader's uniforms and textures (the scalars as R32F,
 * the ambient field as R32F or R16F, the transfer-function table as RGBA32F, the
 * occupancy grid as R8) are described by the core's shadowless::buildFusionPass, which
 * the VTK-free GL host applies too; this class only hands them to vtkShaderProgram and
 * vtkTextureObject, re-uploading a texture only when its source changes. With
 * RenderBackend CPU it draws the core's CPU reference image instead. The unlit blend modes
 * (MAXIMUM/MINIMUM/AVERAGE_INTENSITY_BLEND, ADDITIVE_BLEND) are drawn by an internal
 * vtkOpenGLGPUVolumeRayCastMapper with this mapper's settings (DelegatesBlendMode()).
 */
#ifndef vtkOpenGLAmbientFieldVolumeMapper_h
#define vtkOpenGLAmbientFieldVolumeMapper_h

#include "shadowlessRenderingVolumeOpenGL2Module.h" // for export macro
#include "vtkAmbientFieldVolumeMapper.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class vtkGPUVolumeRayCastMapper;
class vtkOpenGLRenderWindow;
class vtkWindow;
namespace shadowless
{
struct FusionPassScene;
}

class SHADOWLESSRENDERINGVOLUMEOPENGL2_EXPORT vtkOpenGLAmbientFieldVolumeMapper
  : public vtkAmbientFieldVolumeMapper
{
public:
  static vtkOpenGLAmbientFieldVolumeMapper* New();
  vtkTypeMacro(vtkOpenGLAmbientFieldVolumeMapper, vtkAmbientFieldVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  void ReleaseGraphicsResources(vtkWindow* window) override;

  /**
   * Wall time of the last Render() call in seconds (0 before the first). On the GPU path
   * this is the time to issue the commands, not to finish them: for frame times use
   * vtkRenderWindow::WaitForCompletion() after Render(), as bench/bench_frame.py does.
   */
  vtkGetMacro(LastRenderSeconds, double);

  /**
   * The fusion fragment shader as this mapper hands it to VTK's shader cache:
   * glsl/shadowlessFusionFS.glsl with the core's constants (shadowless::fusionShaderSource).
   * The GL host compiles the same text after VTK's substitutions (glhost.mapper_agreement).
   */
  static std::string GetFusionShaderTemplate();

protected:
  vtkOpenGLAmbientFieldVolumeMapper();
  ~vtkOpenGLAmbientFieldVolumeMapper() override;

  double LastRenderSeconds;

private:
  vtkOpenGLAmbientFieldVolumeMapper(const vtkOpenGLAmbientFieldVolumeMapper&) = delete;
  void operator=(const vtkOpenGLAmbientFieldVolumeMapper&) = delete;

  struct GLState;
  std::unique_ptr<GLState> GL;

  // Render()'s steps; viewport is x, y, width, height in window pixels. Each returns
  // whether it drew (false with the error reported).
  void FillFusionScene(vtkRenderer* ren, const PreparedView& v, const int viewport[4], shadowless::FusionPassScene& s);
  bool DrawFusionQuad(vtkRenderer* ren, vtkVolume* vol, vtkOpenGLRenderWindow* renWin, const PreparedView& v,
    const int viewport[4]);
  /// The key lights of the frame (PrepareKeyLights) into the scene.
  static void FillKeyLights(const shadowless::KeyLightFrame& lights, shadowless::FusionPassScene& s);
  bool DrawCPUImage(vtkRenderer* ren, vtkVolume* vol, vtkOpenGLRenderWindow* renWin, const int viewport[4]);

  // Blend modes VTK's ray caster draws (DelegatesBlendMode()): this mapper's settings
  // handed to an internal vtkOpenGLGPUVolumeRayCastMapper, made on first use.
  vtkGPUVolumeRayCastMapper* BlendDelegate = nullptr;
  void ConfigureBlendDelegate(const PreparedView& v);
  void DrawDelegatedBlend(vtkRenderer* ren, vtkVolume* vol, const PreparedView& v);
};

#endif
