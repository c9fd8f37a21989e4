# Shadowless::GLHost: a VTK-free headless OpenGL host for the fusion shader (issue 5,
# docs/headless.md). No link-time GL, EGL or OSMesa dependency: libEGL.so.1 or
# libOSMesa.so.8 is dlopened at run time, and GL is loaded by a glad2 loader generated
# here at build time. The shader is the mapper's own .glsl text, embedded at build time.

# ---- the GL loader: glad2 (PyPI glad2==2.0.8, installed in .venv by scripts/setup.sh) ----
find_program(SHADOWLESS_GLAD_EXECUTABLE glad
  HINTS "${PROJECT_SOURCE_DIR}/.venv/bin"
  DOC "glad2's command line (pip install glad2==2.0.8), which generates the GL host's loader")
if (NOT SHADOWLESS_GLAD_EXECUTABLE OR NOT EXISTS "${SHADOWLESS_GLAD_EXECUTABLE}")
  message(FATAL_ERROR "SHADOWLESS_BUILD_GLHOST is ON but the glad2 generator was not found "
    "(SHADOWLESS_GLAD_EXECUTABLE=${SHADOWLESS_GLAD_EXECUTABLE}) "
    "(looked for 'glad' in ${PROJECT_SOURCE_DIR}/.venv/bin and on PATH). Run scripts/setup.sh "
    "(it installs glad2==2.0.8 into .venv), or '.venv/bin/python -m pip install glad2==2.0.8', "
    "or pass -DSHADOWLESS_GLAD_EXECUTABLE=/path/to/glad, or configure with "
    "-DSHADOWLESS_BUILD_GLHOST=OFF.")
endif ()
set(_glad_dir "${CMAKE_CURRENT_BINARY_DIR}/glad")
add_custom_command(
  OUTPUT "${_glad_dir}/src/gl.c" "${_glad_dir}/include/glad/gl.h" "${_glad_dir}/include/KHR/khrplatform.h"
  COMMAND "${SHADOWLESS_GLAD_EXECUTABLE}" --quiet --reproducible --api gl:core=4.5 --extensions=
    --out-path "${_glad_dir}" c
  COMMENT "Generating the OpenGL 4.5 core loader with glad2"
  VERBATIM)

# ---- the mapper's shaders as C++ raw strings (never a copy of their text) ----
set(_glsl_dir "${PROJECT_SOURCE_DIR}/Rendering/VolumeOpenGL2/glsl")
set(_glsl_files "${_glsl_dir}/shadowlessFusionFS.glsl" "${_glsl_dir}/shadowlessImageFS.glsl")
set(_shader_header "${CMAKE_CURRENT_BINARY_DIR}/shadowlessGLHostShaders.h")
add_custom_command(
  OUTPUT "${_shader_header}"
  COMMAND "${CMAKE_COMMAND}" "-DOUTPUT=${_shader_header}" "-DSHADERS=${_glsl_files}"
    -P "${CMAKE_CURRENT_SOURCE_DIR}/EmbedShaders.cmake"
  DEPENDS ${_glsl_files} "${CMAKE_CURRENT_SOURCE_DIR}/EmbedShaders.cmake"
  COMMENT "Embedding the fusion shader (Rendering/VolumeOpenGL2/glsl) for the GL host"
  VERBATIM)

add_library(shadowless_glhost STATIC
  Context.cpp
  Host.cpp
  ShaderSources.cpp
  "${_glad_dir}/src/gl.c"
  "${_shader_header}")
add_library(Shadowless::GLHost ALIAS shadowless_glhost)
target_include_directories(shadowless_glhost
  PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>"
  PRIVATE "${_glad_dir}/include" "${CMAKE_CURRENT_BINARY_DIR}")
# shadowless_egl (Rendering/EGL): the EGL context and the backend names, shared with the
# VTK headless window.
target_link_libraries(shadowless_glhost PUBLIC shadowless_core shadowless_egl PRIVATE ${CMAKE_DL_LIBS})
target_compile_options(shadowless_glhost PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)
set_target_properties(shadowless_glhost PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ---- the frame-time benchmark and GPU check's program (scripts/gpu_check.sh) ----
add_executable(shadowless-glhost-bench GLHostBench.cpp)
find_package(ZLIB REQUIRED) # the bench reads gzip NRRD
target_link_libraries(shadowless-glhost-bench PRIVATE shadowless_glhost shadowless_core ZLIB::ZLIB)
target_compile_options(shadowless-glhost-bench PRIVATE -Wall -Wextra)
# Relocatable: bin/ and lib/ travel together (the GPU check carries them).
set_target_properties(shadowless-glhost-bench PROPERTIES
  BUILD_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}" INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS shadowless-glhost-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
