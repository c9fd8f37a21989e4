# Core unit tests: plain C++ executables, one per group of properties (algorithm.md
# section 5), no GL. The reference implementations live here, not in the library.
add_library(shadowless_reference STATIC Reference.cpp SurfaceBias.cpp)
target_include_directories(shadowless_reference PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/Rendering/Core)
target_link_libraries(shadowless_reference PUBLIC shadowless_core)

set(shadowless_core_tests
  TestLightRig
  TestTransferTable
  TestFieldPhysics
  TestFieldConvergence
  TestReferenceAgreement
  TestInterpolation
  TestFusionRayCaster
  TestDeterminism
  TestExtremes
  TestThinAxes
  TestReflectionBudget
  TestOccupancy
  TestFusionPass
  TestMemoryLimit
  TestSubField
  TestSurfaceBias
  TestReferenceRenderer
  TestKeyLights
  TestGradientOpacity
  TestErrorBudget
  TestFieldCrop
)
# The fusion pass's description is checked against the shader's own text.
set(TestFusionPass_ARGS "${PROJECT_SOURCE_DIR}/Rendering/VolumeOpenGL2/glsl/shadowlessFusionFS.glsl")
foreach (t IN LISTS shadowless_core_tests)
  add_executable(${t} ${t}.cxx)
  target_link_libraries(${t} PRIVATE shadowless_reference shadowless_core)
  target_compile_options(${t} PRIVATE -Wall -Wextra)
  add_test(NAME core.${t} COMMAND ${t} ${${t}_ARGS})
  set_tests_properties(core.${t} PROPERTIES LABELS "core" TIMEOUT 300)
endforeach ()
