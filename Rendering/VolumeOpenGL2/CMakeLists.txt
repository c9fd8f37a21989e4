# The fusion shader lives in real .glsl files, embedded as C strings (prefixed names:
# the generated header takes the file's basename).
set(shader_files
  glsl/shadowlessFusionFS.glsl
  glsl/shadowlessImageFS.glsl)
set(shader_sources)
set(shader_headers)
foreach (shader IN LISTS shader_files)
  vtk_encode_string(
    INPUT         "${shader}"
    EXPORT_SYMBOL "SHADOWLESSRENDERINGVOLUMEOPENGL2_NO_EXPORT"
    EXPORT_HEADER "shadowlessRenderingVolumeOpenGL2Module.h"
    HEADER_OUTPUT header
    SOURCE_OUTPUT source)
  list(APPEND shader_sources "${source}")
  list(APPEND shader_headers "${header}")
endforeach ()

vtk_object_factory_declare(BASE vtkAmbientFieldVolumeMapper OVERRIDE vtkOpenGLAmbientFieldVolumeMapper)
vtk_object_factory_configure(
  SOURCE_FILE factory_source
  HEADER_FILE factory_header
  EXPORT_MACRO SHADOWLESSRENDERINGVOLUMEOPENGL2_EXPORT)

vtk_module_add_module(Shadowless::RenderingVolumeOpenGL2
  CLASSES vtkOpenGLAmbientFieldVolumeMapper
  SOURCES ${factory_source} ${shader_sources}
  PRIVATE_HEADERS ${factory_header} ${shader_headers})
vtk_module_link(Shadowless::RenderingVolumeOpenGL2 PRIVATE shadowless_core)
