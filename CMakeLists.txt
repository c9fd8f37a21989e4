cmake_minimum_required(VERSION 3.16)
# C is required: VTK's exported MPI targets need MPI_C (toolchain.md, failures table).
project(Shadowless VERSION 0.1.0 LANGUAGES C CXX)

include(GNUInstallDirs)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif ()
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")

option(SHADOWLESS_BUILD_TESTING "Build the tests" ON)
option(SHADOWLESS_BUILD_PYTHON "Build the Python package (pybind11 core module, CLI)" ON)
option(SHADOWLESS_BUILD_VTK "Build the VTK volume mapper modules (needs VTK 9.2)" ON)
option(SHADOWLESS_BUILD_HEADLESS "Build the headless EGL render window module (needs EGL/egl.h)" ON)
option(SHADOWLESS_BUILD_GLHOST "Build the VTK-free headless GL host of the fusion shader (EGL/OSMesa at run time; needs glad2)" ON)

# -DSHADOWLESS_SANITIZE=address,undefined: a sanitizer build (docs/reliability.md).
include(cmake/Sanitizers.cmake)

find_package(glm REQUIRED CONFIG)
find_package(Threads REQUIRED)

if (SHADOWLESS_BUILD_TESTING)
  enable_testing()
endif ()

# VTK-free core: the algorithm (docs/core.md).
add_subdirectory(Rendering/Core)
if (SHADOWLESS_BUILD_GLHOST OR (SHADOWLESS_BUILD_VTK AND SHADOWLESS_BUILD_HEADLESS))
  add_subdirectory(Rendering/EGL) # VTK-free headless EGL context, for both of these
endif ()
if (SHADOWLESS_BUILD_GLHOST)
  add_subdirectory(Rendering/GLHost) # VTK-free headless GL host of the fusion shader
endif ()

# The VTK modules: the abstract mapper and its OpenGL implementation (toolchain.md 1).
if (SHADOWLESS_BUILD_VTK)
  if (NOT VTK_DIR AND EXISTS "/usr/lib/x86_64-linux-gnu/cmake/paraview-5.11/vtk")
    set(VTK_DIR "/usr/lib/x86_64-linux-gnu/cmake/paraview-5.11/vtk" CACHE PATH "VTK 9.2 of the ParaView 5.11 SDK")
  endif ()
  # Always name components: without them VTK's config asks for Qt5 (toolchain.md).
  find_package(VTK 9.2 REQUIRED COMPONENTS
    CommonCore CommonDataModel CommonMath CommonExecutionModel RenderingCore RenderingVolume
    RenderingOpenGL2 RenderingVolumeOpenGL2 RenderingUI opengl InteractionStyle ImagingCore IOImage
    TestingRendering Python WrappingPythonCore)
  set(BUILD_SHARED_LIBS ON) # vtk_module_build is static otherwise
  # Needed for IMPLEMENTABLE/IMPLEMENTS modules outside VTK's tree.
  set_property(GLOBAL PROPERTY "_vtk_module_autoinit_include" "${VTK_AUTOINIT_INCLUDE}")
  set(_shadowless_module_files
    ${CMAKE_CURRENT_SOURCE_DIR}/Rendering/Volume/vtk.module
    ${CMAKE_CURRENT_SOURCE_DIR}/Rendering/VolumeOpenGL2/vtk.module)
  set(_shadowless_requested Shadowless::RenderingVolume Shadowless::RenderingVolumeOpenGL2)
  if (SHADOWLESS_BUILD_HEADLESS)
    # vtkHeadlessEGLRenderWindow: VTK without X (issue 5, docs/headless.md).
    list(APPEND _shadowless_module_files ${CMAKE_CURRENT_SOURCE_DIR}/Rendering/Headless/vtk.module)
    list(APPEND _shadowless_requested Shadowless::RenderingHeadless)
  endif ()
  vtk_module_scan(
    MODULE_FILES ${_shadowless_module_files}
    REQUEST_MODULES ${_shadowless_requested}
    PROVIDES_MODULES shadowless_vtk_modules
    ENABLE_TESTS OFF)
  vtk_module_build(
    MODULES ${shadowless_vtk_modules}
    INSTALL_EXPORT ShadowlessVTK
    CMAKE_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/shadowless
    VERSION ${PROJECT_VERSION}
    SOVERSION 1) # not 0: vtk_module_add_module ignores a false SOVERSION
  include(cmake/ShadowlessPackageConfig.cmake) # find_package(Shadowless): config + version file
endif ()

if (SHADOWLESS_BUILD_PYTHON)
  add_subdirectory(Wrapping/Python)
endif ()

# The ParaView plugin (Plugin/, docs/plugin.md): on by default when the ParaView 5.11 SDK is
# found. Always name components: without them ParaView's config asks for Qt5 (toolchain.md 3).
set(_shadowless_paraview_components RemotingCore RemotingServerManager RemotingViews)
set(_shadowless_plugin_default OFF)
if (SHADOWLESS_BUILD_VTK)
  find_package(ParaView 5.11 QUIET COMPONENTS ${_shadowless_paraview_components})
  if (ParaView_FOUND)
    set(_shadowless_plugin_default ON)
  endif ()
endif ()
option(SHADOWLESS_BUILD_PLUGIN "Build the ParaView plugin (needs the mapper modules and the ParaView 5.11 SDK)"
  ${_shadowless_plugin_default})
if (SHADOWLESS_BUILD_PLUGIN)
  if (NOT SHADOWLESS_BUILD_VTK)
    message(FATAL_ERROR "SHADOWLESS_BUILD_PLUGIN needs SHADOWLESS_BUILD_VTK (the mapper modules)")
  endif ()
  find_package(ParaView 5.11 REQUIRED COMPONENTS ${_shadowless_paraview_components})
  add_subdirectory(Plugin)
endif ()

if (SHADOWLESS_BUILD_TESTING)
  add_subdirectory(Testing/Core)
  add_subdirectory(Testing/Fuzz) # fuzz.FuzzCore: random cases over the core API
  if (SHADOWLESS_BUILD_GLHOST)
    add_subdirectory(Testing/GLHost) # glhost.*: the headless GL host, with DISPLAY unset
  endif ()
  if (SHADOWLESS_BUILD_PYTHON)
    add_subdirectory(Testing/Python)
  endif ()
endif ()
if (SHADOWLESS_BUILD_TESTING AND SHADOWLESS_BUILD_VTK)
  add_subdirectory(Testing/Cxx) # regression images of the mapper, the find_package example
endif ()

add_subdirectory(bench)
