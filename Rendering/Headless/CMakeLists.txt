# vtkHeadlessEGLRenderWindow: libEGL is opened at run time (dlopen), so the library has no
# link-time EGL dependency and a machine without EGL gets an error naming the packages
# to install instead of a loader failure. EGL/egl.h (libegl-dev) is used for types and
# constants only.
find_path(SHADOWLESS_EGL_INCLUDE_DIR EGL/egl.h
  DOC "Directory holding EGL/egl.h and EGL/eglext.h (Debian: libegl-dev)")
if (NOT SHADOWLESS_EGL_INCLUDE_DIR)
  message(FATAL_ERROR "EGL/egl.h not found: install libegl-dev (Debian), or configure with "
    "-DSHADOWLESS_BUILD_HEADLESS=OFF")
endif ()

vtk_module_add_module(Shadowless::RenderingHeadless
  CLASSES vtkHeadlessEGLRenderWindow
  SOURCES vtkHeadlessEGLObjectFactory.cxx
  PRIVATE_HEADERS vtkHeadlessEGLObjectFactory.h)
vtk_module_include(Shadowless::RenderingHeadless PRIVATE "${SHADOWLESS_EGL_INCLUDE_DIR}")
vtk_module_link(Shadowless::RenderingHeadless PRIVATE ${CMAKE_DL_LIBS})
