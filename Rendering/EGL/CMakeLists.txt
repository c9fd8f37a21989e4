# shadowless_egl: the VTK-free headless EGL context (shadowless/gl/EglContext.h) and the
# backend names (shadowless/gl/Backend.h), shared by the GL host (Rendering/GLHost) and the
# VTK headless window (Rendering/Headless). libEGL.so.1 is opened with dlopen at run time;
# EGL/egl.h (Debian libegl-dev) gives types and constants only.
find_path(SHADOWLESS_EGL_INCLUDE_DIR EGL/egl.h
  DOC "Directory holding EGL/egl.h and EGL/eglext.h (Debian: libegl-dev)")
if (NOT SHADOWLESS_EGL_INCLUDE_DIR)
  message(FATAL_ERROR "EGL/egl.h was not found: install the Debian package libegl-dev "
    "(headers only; nothing links libEGL), or configure with -DSHADOWLESS_BUILD_GLHOST=OFF "
    "-DSHADOWLESS_BUILD_HEADLESS=OFF.")
endif ()

add_library(shadowless_egl STATIC Backend.cpp EglContext.cpp)
add_library(Shadowless::EGL ALIAS shadowless_egl)
target_include_directories(shadowless_egl
  PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>"
  PRIVATE "${SHADOWLESS_EGL_INCLUDE_DIR}")
target_link_libraries(shadowless_egl PRIVATE ${CMAKE_DL_LIBS})
target_compile_options(shadowless_egl PRIVATE -Wall -Wextra)
# Linked into shared libraries (the VTK module, the Python module).
set_target_properties(shadowless_egl PROPERTIES POSITION_INDEPENDENT_CODE ON)
