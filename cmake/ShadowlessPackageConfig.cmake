# find_package(Shadowless) support: ShadowlessConfig.cmake and its version file, next to
# the targets that vtk_module_build writes (Shadowless-targets.cmake and
# Shadowless-vtk-module-properties.cmake) in <prefix>/${CMAKE_INSTALL_LIBDIR}/cmake/shadowless,
# and the same pair in the build tree (Shadowless_DIR=build/lib/cmake/shadowless also works).
# Included by the top-level CMakeLists.txt after vtk_module_build.
include(CMakePackageConfigHelpers)

set(SHADOWLESS_CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/shadowless")
set(SHADOWLESS_VTK_VERSION "${VTK_VERSION_MAJOR}.${VTK_VERSION_MINOR}")
set(SHADOWLESS_VTK_DIR "${VTK_DIR}")
# The modules' DEPENDS and PRIVATE_DEPENDS (Rendering/*/vtk.module): the installed targets
# name these VTK targets.
set(SHADOWLESS_VTK_COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel CommonMath
  RenderingCore RenderingVolume RenderingOpenGL2 RenderingUI opengl)
# The modules this build made, for Shadowless_VTK_MODULES (RenderingHeadless is optional).
set(SHADOWLESS_CONFIG_MODULES ${shadowless_vtk_modules})
string(REPLACE ";" " " SHADOWLESS_VTK_COMPONENTS "${SHADOWLESS_VTK_COMPONENTS}")

set(_shadowless_config_dir "${CMAKE_BINARY_DIR}/${SHADOWLESS_CMAKE_DESTINATION}")
configure_file("${CMAKE_CURRENT_LIST_DIR}/ShadowlessConfig.cmake.in"
  "${_shadowless_config_dir}/ShadowlessConfig.cmake" @ONLY)
write_basic_package_version_file("${_shadowless_config_dir}/ShadowlessConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}"
  COMPATIBILITY SameMinorVersion) # 0.x: minor versions may break the API
install(
  FILES
    "${_shadowless_config_dir}/ShadowlessConfig.cmake"
    "${_shadowless_config_dir}/ShadowlessConfigVersion.cmake"
  DESTINATION "${SHADOWLESS_CMAKE_DESTINATION}"
  COMPONENT development)
unset(_shadowless_config_dir)
