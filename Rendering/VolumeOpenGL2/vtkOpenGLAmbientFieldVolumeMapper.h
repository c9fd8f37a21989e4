/**
 * @class   vtkOpenGLAmbientFieldVolumeMapper
 * @brief   OpenGL implementation of vtkAmbientFieldVolumeMapper
 *
 * Uploads the scalars (R32F), the ambient field (R32F or R16F) and the transfer-function
 * table (RGBA32F: colour and step-corrected opacity) as textures, copies the depth
 * buffer of the opaque geometry already drawn, and runs the fusion ray loop of
 * glsl/shadowlessFusionFS.glsl over a full-viewport quad, blending premultiplied colour
 * over the framebuffer. With RenderBackend CPU it draws the core's CPU reference image
 * instead. Textures are re-uploaded only when their source changes.
 */
#ifndef vtkOpenGLAmbientFieldVolumeMapper_h
#define vtkOpenGLAmbientFieldVolumeMapper_h

#include "shadowlessRenderingVolumeOpenGL2Module.h" // for export macro
#include "vtkAmbientFieldVolumeMapper.h"

#include <memory> // for std::unique_ptr

class vtkWindow;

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

protected:
  vtkOpenGLAmbientFieldVolumeMapper();
  ~vtkOpenGLAmbientFieldVolumeMapper() override;

  double LastRenderSeconds;

private:
  vtkOpenGLAmbientFieldVolumeMapper(const vtkOpenGLAmbientFieldVolumeMapper&) = delete;
  void operator=(const vtkOpenGLAmbientFieldVolumeMapper&) = delete;

  struct GLState;
  std::unique_ptr<GLState> GL;
};

#endif
