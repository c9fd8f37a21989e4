# Benchmarks are programs run on demand (bench/README.md), never tests.

# The field's surface bias against a field-free ground truth (bench_surface_bias.py runs it).
if (SHADOWLESS_BUILD_TESTING)
  add_executable(shadowless-surface-bias SurfaceBias.cpp)
  target_link_libraries(shadowless-surface-bias PRIVATE shadowless_reference shadowless_core)
  target_compile_options(shadowless-surface-bias PRIVATE -Wall -Wextra)
endif ()
