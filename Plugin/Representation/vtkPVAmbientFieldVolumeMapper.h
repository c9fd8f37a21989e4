/**
 * @class   vtkPVAmbientFieldVolumeMapper
 * @brief   vtkOpenGLAmbientFieldVolumeMapper that can bring its field up to date outside Render()
 *
 * ParaView's "Shadowless Volume" representation (vtkAmbientFieldVolumeRepresentation) uses
 * this mapper so that the ambient-field precompute runs in the view's render-request pass,
 * where the representation forwards its progress to ParaView's progress handler, instead
 * of inside the OpenGL draw. PrepareForRender() does exactly what Render() does first
 * (validate the input, refresh the transfer-function tables, recompute the field when
 * something it depends on changed) and draws nothing; the Render() that follows finds
 * everything current and only draws.
 */
#ifndef vtkPVAmbientFieldVolumeMapper_h
#define vtkPVAmbientFieldVolumeMapper_h

#include "shadowlessParaViewRepresentationModule.h" // for export macro
#include "vtkOpenGLAmbientFieldVolumeMapper.h"

class vtkVolume;

class SHADOWLESSPARAVIEWREPRESENTATION_EXPORT vtkPVAmbientFieldVolumeMapper
  : public vtkOpenGLAmbientFieldVolumeMapper
{
public:
  static vtkPVAmbientFieldVolumeMapper* New();
  vtkTypeMacro(vtkPVAmbientFieldVolumeMapper, vtkOpenGLAmbientFieldVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * Prepare the input, the tables and (when the shading mode reads it) the field for
   * `vol`, as the next Render() would. Returns false, with the error reported and kept in
   * GetLastErrorText(), when the input cannot be rendered.
   */
  bool PrepareForRender(vtkVolume* vol);

protected:
  vtkPVAmbientFieldVolumeMapper() = default;
  ~vtkPVAmbientFieldVolumeMapper() override = default;

private:
  vtkPVAmbientFieldVolumeMapper(const vtkPVAmbientFieldVolumeMapper&) = delete;
  void operator=(const vtkPVAmbientFieldVolumeMapper&) = delete;
};

#endif
