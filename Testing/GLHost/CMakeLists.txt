# Tests of the VTK-free GL host (glhost.*). Every one runs with DISPLAY unset (env -u):
# the host needs no X. A private Mesa shader cache keeps runs independent.
set(_glhost_env env -u DISPLAY -u WAYLAND_DISPLAY
  "MESA_SHADER_CACHE_DIR=${CMAKE_CURRENT_BINARY_DIR}/mesa_shader_cache")

add_executable(TestGLHost TestGLHost.cxx)
target_include_directories(TestGLHost PRIVATE "${PROJECT_SOURCE_DIR}/Testing/Core")
target_link_libraries(TestGLHost PRIVATE shadowless_glhost shadowless_core)
target_compile_options(TestGLHost PRIVATE -Wall -Wextra)
foreach (_t IN ITEMS identical cpu missing badinput shader)
  add_test(NAME glhost.${_t} COMMAND ${_glhost_env} $<TARGET_FILE:TestGLHost> ${_t})
  set_tests_properties(glhost.${_t} PROPERTIES LABELS "glhost" TIMEOUT 120)
endforeach ()

# The bench (and GPU check's program) on a phantom: runs, prints the renderer, writes JSON.
add_test(NAME glhost.bench
  COMMAND ${_glhost_env} $<TARGET_FILE:shadowless-glhost-bench> --phantom 40 --sizes 64 --frames 2
    --modes fusion,ambient,transmitted --json "${CMAKE_CURRENT_BINARY_DIR}/bench.json")
set_tests_properties(glhost.bench PROPERTIES LABELS "glhost" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "GL_RENDERER: .*transmitted +64x64 .*wrote .*bench.json")

# Host vs the VTK mapper (and the compiled shader text vs VTK's), through Python.
if (SHADOWLESS_BUILD_PYTHON AND SHADOWLESS_BUILD_VTK)
  if (EXISTS "${PROJECT_SOURCE_DIR}/.venv/bin/python")
    set(_glhost_python "${PROJECT_SOURCE_DIR}/.venv/bin/python")
  else ()
    set(_glhost_python "${Python3_EXECUTABLE}")
  endif ()
  # glhost.mapper_agreement: host vs mapper, shader text vs VTK's; glhost.cli: the CLI's
  # egl/osmesa backends (identical PNGs, stats, missing-library errors).
  foreach (_t IN ITEMS mapper_agreement cli)
    if (_t STREQUAL "cli")
      set(_k "cli")
    else ()
      set(_k "not cli")
    endif ()
    add_test(NAME glhost.${_t}
      COMMAND ${_glhost_env} "PYTHONPATH=${SHADOWLESS_PYTHON_SITE}" PYTHONDONTWRITEBYTECODE=1
        "${_glhost_python}" -m pytest -q -s -p no:cacheprovider -k "${_k}"
        "${CMAKE_CURRENT_SOURCE_DIR}/test_glhost_mapper.py"
      WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
    set_tests_properties(glhost.${_t} PROPERTIES LABELS "glhost;python" TIMEOUT 300)
  endforeach ()
endif ()

# The bench's numeric options are parsed whole: a malformed value names the option and
# the text instead of std::stoi's bare "stoi", and is refused before any GL context opens.
add_test(NAME glhost.bench_badinput
  COMMAND ${_glhost_env} $<TARGET_FILE:shadowless-glhost-bench> --phantom 40 --lights 12abc)
set_tests_properties(glhost.bench_badinput PROPERTIES LABELS "glhost" TIMEOUT 60
  PASS_REGULAR_EXPRESSION "--lights: '12abc' is not a finite number"
  FAIL_REGULAR_EXPRESSION "GL_RENDERER|stoi")
