# Regression image tests of vtkAmbientFieldVolumeMapper in C++, through VTK's testing
# harness (toolchain.md section 6): one driver executable, one ctest per test,
# baselines as plain PNGs in Testing/Data/Baseline/<TestName>.png.
#
# vtk_add_test_cxx / vtk_test_cxx_executable normally run inside a module's Testing/
# directory, entered by vtk_module_build when vtk_module_scan has ENABLE_TESTS ON. The
# modules here are scanned with ENABLE_TESTS OFF, so this directory sets what
# vtk_module_build would have set (these are VTK 9.2's internal names; see
# vtkModule.cmake, vtk_module_build, and vtkModuleTesting.cmake):
#   _vtk_build_test                        the module under test (linked, autoinit)
#   _vtk_module_<module>_test_depends      its test dependencies (linked, autoinit)
#   _vtk_build_test_labels                 ctest labels
#   _vtk_build_TEST_DATA_TARGET, _vtk_build_TEST_OUTPUT_DATA_DIRECTORY,
#   _vtk_build_TEST_OUTPUT_DIRECTORY       where -D and -T point
# Making a baseline: run the test once without one (it fails with ImageNotFound and
# writes build/Testing/Temporary/<TestName>.png), look at it, copy it here.

# What the test sources use beyond the modules' own dependencies.
find_package(VTK 9.2 REQUIRED COMPONENTS
  CommonCore CommonDataModel FiltersSources ImagingCore IOImage InteractionStyle
  RenderingCore RenderingOpenGL2 RenderingUI RenderingVolume TestingRendering)

set(_vtk_build_test Shadowless::RenderingVolumeOpenGL2)
# Shadowless::RenderingHeadless, when built: with no DISPLAY its autoinit makes the tests'
# vtkRenderWindow an EGL window, so they run without an X server (issue 5).
set(_shadowless_headless_module)
if (TARGET Shadowless::RenderingHeadless)
  set(_shadowless_headless_module Shadowless::RenderingHeadless)
endif ()
set_property(GLOBAL PROPERTY "_vtk_module_${_vtk_build_test}_test_depends"
  Shadowless::RenderingVolume
  ${_shadowless_headless_module}
  VTK::CommonCore
  VTK::CommonDataModel
  VTK::FiltersSources
  VTK::ImagingCore
  VTK::IOImage
  VTK::InteractionStyle
  VTK::RenderingCore
  VTK::RenderingOpenGL2
  VTK::RenderingUI
  VTK::RenderingVolume
  VTK::TestingRendering)
set(_vtk_build_test_labels "vtk")
set(_vtk_build_TEST_DATA_TARGET "ShadowlessTestData")
set(_vtk_build_TEST_OUTPUT_DATA_DIRECTORY "${CMAKE_BINARY_DIR}/Testing/Data")
set(_vtk_build_TEST_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/Testing/Temporary")
file(MAKE_DIRECTORY "${_vtk_build_TEST_OUTPUT_DIRECTORY}")

# Tests that share a source file get their variant from <TestName>_ARGS.
set(_shadowless_ct "${CMAKE_SOURCE_DIR}/.cache/data/lung1_image.nrrd")
set(TestAmbientFieldCTBone_ARGS --ct "${_shadowless_ct}" --preset bone)
set(TestAmbientFieldCTSkin_ARGS --ct "${_shadowless_ct}" --preset skin)
set(TestAmbientFieldAmbientOnly_ARGS --mode ambient)
set(TestAmbientFieldTransmittedOnly_ARGS --mode transmitted)

if (TARGET Shadowless::RenderingHeadless)
  # The EGL window against the Xvfb-made baseline of TestAmbientFieldPhantom (NO_VALID:
  # the baseline is named here, not after this test).
  set(TestHeadlessEGLRenderWindow_ARGS
    -V "${CMAKE_SOURCE_DIR}/Testing/Data/Baseline/TestAmbientFieldPhantom.png"
    -T "${_vtk_build_TEST_OUTPUT_DIRECTORY}")
  set(_shadowless_headless_tests TestHeadlessEGLRenderWindow.cxx,NO_VALID)
endif ()
vtk_add_test_cxx(shadowlessRenderingCxxTests tests
  ${_shadowless_headless_tests}
  TestAmbientFieldPhantom.cxx
  TestAmbientFieldCTBone,TestAmbientFieldCT.cxx
  TestAmbientFieldCTSkin,TestAmbientFieldCT.cxx
  TestAmbientFieldGeometry.cxx
  TestAmbientFieldAmbientOnly,TestAmbientFieldAblations.cxx
  TestAmbientFieldTransmittedOnly,TestAmbientFieldAblations.cxx
  TestAmbientFieldCPUBackend.cxx
  TestAmbientFieldMultisample.cxx,NO_VALID
  TestAmbientFieldLifetime.cxx,NO_VALID
  TestAmbientFieldAsyncStress.cxx,NO_VALID
  # A vertically flipped copy of TestAmbientFieldPhantom.png: proves the comparison fails.
  TestAmbientFieldPhantomWrongBaseline,TestAmbientFieldPhantom.cxx)
list(REMOVE_DUPLICATES tests)
# DISABLE_FLOATING_POINT_EXCEPTIONS: llvmpipe traps in non-Release builds (toolchain.md).
vtk_test_cxx_executable(shadowlessRenderingCxxTests tests
  RENDERING_FACTORY DISABLE_FLOATING_POINT_EXCEPTIONS)
target_include_directories(shadowlessRenderingCxxTests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_options(shadowlessRenderingCxxTests PRIVATE -Wall -Wextra)

set(_shadowless_cxx_test_prefix "${_vtk_build_test}Cxx-")
foreach (_t IN ITEMS TestAmbientFieldPhantom TestAmbientFieldCTBone TestAmbientFieldCTSkin
    TestAmbientFieldGeometry TestAmbientFieldAmbientOnly TestAmbientFieldTransmittedOnly
    TestAmbientFieldCPUBackend TestAmbientFieldMultisample TestAmbientFieldLifetime
    TestAmbientFieldAsyncStress
    TestAmbientFieldPhantomWrongBaseline
    ${_shadowless_headless_tests})
  string(REGEX REPLACE "\\.cxx.*" "" _t "${_t}")
  set_property(TEST "${_shadowless_cxx_test_prefix}${_t}" PROPERTY TIMEOUT 120)
endforeach ()

# Expected failure: passes only when the image comparison reports the mismatch.
set_tests_properties("${_shadowless_cxx_test_prefix}TestAmbientFieldPhantomWrongBaseline" PROPERTIES
  PASS_REGULAR_EXPRESSION "Failed Image Test"
  FAIL_REGULAR_EXPRESSION "ImageNotFound;Signal: SIG")

# ---- examples.cxx_find_package: the installed package used by another project ---------
add_executable(WriteAmbientFieldPhantom WriteAmbientFieldPhantom.cxx)
target_include_directories(WriteAmbientFieldPhantom PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(WriteAmbientFieldPhantom PRIVATE
  Shadowless::RenderingVolume VTK::CommonCore VTK::CommonDataModel VTK::IOImage)
add_test(NAME examples.cxx_find_package
  COMMAND "${CMAKE_COMMAND}"
    "-DBUILD_DIR=${CMAKE_BINARY_DIR}"
    "-DSOURCE_DIR=${CMAKE_SOURCE_DIR}"
    "-DWORK_DIR=${CMAKE_BINARY_DIR}/Testing/find_package"
    "-DGENERATOR=${CMAKE_GENERATOR}"
    "-DPHANTOM_WRITER=$<TARGET_FILE:WriteAmbientFieldPhantom>"
    -P "${CMAKE_CURRENT_SOURCE_DIR}/FindPackageExample.cmake")
set_tests_properties(examples.cxx_find_package PROPERTIES
  LABELS "examples"
  TIMEOUT 300)
