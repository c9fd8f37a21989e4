# Shadowless::Core: the VTK-free algorithm library (C++17 + GLM, no VTK include).
add_library(shadowless_core SHARED
  Limits.cpp
  Enums.cpp
  MemoryLimit.cpp
  Volume.cpp
  TransferFunction.cpp
  GradientOpacity.cpp
  LightRig.cpp
  AmbientField.cpp
  Sweep.cpp
  Reflection.cpp
  Interpolation.cpp
  FusionRayCaster.cpp
  ReferenceRenderer.cpp
  KeyLights.cpp
  Occupancy.cpp
  FusionPass.cpp
  SubField.cpp
  ErrorBudget.cpp
  FieldCrop.cpp
)
add_library(Shadowless::Core ALIAS shadowless_core)
target_include_directories(shadowless_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(shadowless_core PUBLIC glm::glm PRIVATE Threads::Threads)
# -fno-trapping-math lets GCC if-convert the branch-free selects of the sweep kernel
# so that it vectorises (no code here relies on floating-point traps).
target_compile_options(shadowless_core PRIVATE -Wall -Wextra -O3 -fno-trapping-math)
set_target_properties(shadowless_core PROPERTIES
  OUTPUT_NAME shadowlessCore EXPORT_NAME Core VERSION ${PROJECT_VERSION} SOVERSION 1)
# One export set with the VTK modules that link it (they install ShadowlessVTK).
if (SHADOWLESS_BUILD_VTK)
  set(_shadowless_core_export ShadowlessVTK)
else ()
  set(_shadowless_core_export ShadowlessCore)
endif ()
install(TARGETS shadowless_core EXPORT ${_shadowless_core_export}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY shadowless DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
