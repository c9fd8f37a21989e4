# vtkHeadlessEGLRenderWindow: VTK's render window on the project's VTK-free headless EGL
# context (shadowless_egl, Rendering/EGL: libEGL is opened at run time, so there is no
# link-time EGL dependency and a machine without EGL gets an error naming the packages).
vtk_module_add_module(Shadowless::RenderingHeadless
  CLASSES vtkHeadlessEGLRenderWindow
  SOURCES vtkHeadlessEGLObjectFactory.cxx
  PRIVATE_HEADERS vtkHeadlessEGLObjectFactory.h)
vtk_module_link(Shadowless::RenderingHeadless PRIVATE shadowless_egl)
