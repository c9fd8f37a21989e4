# Shadowless Python package: the pybind11 module shadowless.core (Core to numpy, float
# EXR output) and the pure-Python package (CLI, VTK I/O), laid out in the build tree as
#   build/lib/pythonX.Y/site-packages/shadowless/{__init__.py, cli.py, io.py, core.*.so}
# so that PYTHONPATH=<that site-packages> (or the .pth scripts/setup.sh writes) imports it.

# Interpreter for the site-packages name; Development for pybind11's module target.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
# Debian pybind11-dev 2.10; it picks up the Python3 found above (FindPython mode).
find_package(pybind11 2.10 CONFIG REQUIRED)
# Debian OpenEXR 3.1: float32 RGBA output through the C++ API (toolchain.md section 7).
# Its config prints a harmless warning about Imath::PyImath_Python3_11.
find_package(OpenEXR 3 CONFIG REQUIRED)

set(_shadowless_python_dir "python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}")
set(SHADOWLESS_PYTHON_SITE "${CMAKE_BINARY_DIR}/lib/${_shadowless_python_dir}/site-packages"
  CACHE INTERNAL "Build-tree site-packages directory holding the shadowless package")
set(SHADOWLESS_PYTHON_INSTALL_SITE "${CMAKE_INSTALL_LIBDIR}/${_shadowless_python_dir}/site-packages"
  CACHE STRING "Install site-packages directory (relative to the prefix) for the shadowless package")
set(_shadowless_package_dir "${SHADOWLESS_PYTHON_SITE}/shadowless")
file(MAKE_DIRECTORY "${_shadowless_package_dir}")

# ---- shadowless.core --------------------------------------------------------------
# NO_EXTRAS: no LTO (slow serial link on small machines), no strip.
pybind11_add_module(shadowless_core_py MODULE NO_EXTRAS CoreModule.cpp)
target_link_libraries(shadowless_core_py PRIVATE shadowless_core OpenEXR::OpenEXR)
target_compile_options(shadowless_core_py PRIVATE -Wall -Wextra)
target_compile_definitions(shadowless_core_py PRIVATE "SHADOWLESS_VERSION=\"${PROJECT_VERSION}\"")
if (TARGET shadowless_glhost) # render(backend='egl'|'osmesa'), gl_backends()
  target_link_libraries(shadowless_core_py PRIVATE shadowless_glhost)
  target_compile_definitions(shadowless_core_py PRIVATE SHADOWLESS_WITH_GLHOST)
endif ()

# RPATHs relative to the module, so the tree can be moved: the build tree's
# libshadowlessCore.so is in CMAKE_LIBRARY_OUTPUT_DIRECTORY (build/lib), the
# installed one in <prefix>/${CMAKE_INSTALL_LIBDIR}.
file(RELATIVE_PATH _shadowless_build_rpath "${_shadowless_package_dir}"
  "${CMAKE_LIBRARY_OUTPUT_DIRECTORY}")
file(RELATIVE_PATH _shadowless_install_rpath
  "${CMAKE_INSTALL_PREFIX}/${SHADOWLESS_PYTHON_INSTALL_SITE}/shadowless"
  "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(shadowless_core_py PROPERTIES
  OUTPUT_NAME core
  LIBRARY_OUTPUT_DIRECTORY "${_shadowless_package_dir}"
  BUILD_RPATH "$ORIGIN/${_shadowless_build_rpath}"
  INSTALL_RPATH "$ORIGIN/${_shadowless_install_rpath}"
  BUILD_WITH_INSTALL_RPATH OFF)

# ---- pure-Python files --------------------------------------------------------------
# Copied (not linked) at build time; each copy depends on its source, so an edit
# propagates on the next build. CONFIGURE_DEPENDS re-globs when a file is added.
file(GLOB _shadowless_py_sources CONFIGURE_DEPENDS
  RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/shadowless"
  "${CMAKE_CURRENT_SOURCE_DIR}/shadowless/*.py")
set(_shadowless_py_outputs)
foreach (_f IN LISTS _shadowless_py_sources)
  add_custom_command(
    OUTPUT "${_shadowless_package_dir}/${_f}"
    COMMAND "${CMAKE_COMMAND}" -E copy_if_different
      "${CMAKE_CURRENT_SOURCE_DIR}/shadowless/${_f}" "${_shadowless_package_dir}/${_f}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/shadowless/${_f}"
    COMMENT "Copying shadowless/${_f} to the build-tree package"
    VERBATIM)
  list(APPEND _shadowless_py_outputs "${_shadowless_package_dir}/${_f}")
endforeach ()
# The vendored presets (shadowless/data: Slicer's presets.xml, ParaView's presets JSON and
# their licences), read by shadowless.tfpresets.
file(GLOB _shadowless_data_files CONFIGURE_DEPENDS
  RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/shadowless"
  "${CMAKE_CURRENT_SOURCE_DIR}/shadowless/data/*")
foreach (_f IN LISTS _shadowless_data_files)
  add_custom_command(
    OUTPUT "${_shadowless_package_dir}/${_f}"
    COMMAND "${CMAKE_COMMAND}" -E copy_if_different
      "${CMAKE_CURRENT_SOURCE_DIR}/shadowless/${_f}" "${_shadowless_package_dir}/${_f}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/shadowless/${_f}"
    COMMENT "Copying shadowless/${_f} to the build-tree package"
    VERBATIM)
  list(APPEND _shadowless_py_outputs "${_shadowless_package_dir}/${_f}")
endforeach ()
add_custom_target(shadowless_python_package ALL DEPENDS ${_shadowless_py_outputs})
add_dependencies(shadowless_core_py shadowless_python_package)

# ---- install ------------------------------------------------------------------------
install(TARGETS shadowless_core_py
  LIBRARY DESTINATION "${SHADOWLESS_PYTHON_INSTALL_SITE}/shadowless")
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/shadowless/"
  DESTINATION "${SHADOWLESS_PYTHON_INSTALL_SITE}/shadowless"
  FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/shadowless/data"
  DESTINATION "${SHADOWLESS_PYTHON_INSTALL_SITE}/shadowless")

# VTK wrappers of the mapper modules, into the same package: shadowless.shadowlessRenderingVolume
# and shadowless.shadowlessRenderingVolumeOpenGL2 (importing the latter registers the override).
if (SHADOWLESS_BUILD_VTK)
  file(RELATIVE_PATH _shadowless_py_rel "${CMAKE_BINARY_DIR}" "${SHADOWLESS_PYTHON_SITE}")
  vtk_module_wrap_python(
    MODULES ${shadowless_vtk_modules}
    TARGET Shadowless::Python
    PYTHON_PACKAGE shadowless
    MODULE_DESTINATION "${_shadowless_py_rel}"
    LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
    INSTALL_EXPORT ShadowlessPython
    CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/shadowless"
    BUILD_STATIC OFF
    INSTALL_HEADERS OFF)
endif ()
