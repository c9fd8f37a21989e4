# SHADOWLESS_SANITIZE: build everything in this tree with the named sanitizers
# (docs/reliability.md, "Sanitizers"), e.g. -DSHADOWLESS_SANITIZE=address,undefined in a
# separate tree (scripts/sanitize.sh uses build-asan/). Empty: no sanitizer.
#
# Sets SHADOWLESS_SANITIZER_PYTHON_ENVIRONMENT, the ctest ENVIRONMENT entries of the Python
# tests of this tree: an uninstrumented interpreter (/usr/bin/python3) must load the ASan
# runtime first (LD_PRELOAD) to import an instrumented module, and CPython's
# interpreter-lifetime allocations would be reported as leaks (detect_leaks=0). The C++
# tests need nothing: they link the runtime, and LeakSanitizer stays on for them.
set(SHADOWLESS_SANITIZE "" CACHE STRING
  "Sanitizers to build with, as -fsanitize takes them (e.g. address,undefined); empty for none")
set(SHADOWLESS_SANITIZER_PYTHON_ENVIRONMENT "")
if (NOT SHADOWLESS_SANITIZE)
  return()
endif ()
if (NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  message(FATAL_ERROR "SHADOWLESS_SANITIZE needs GCC or Clang (the compiler is ${CMAKE_CXX_COMPILER_ID})")
endif ()

string(REPLACE "," ";" _shadowless_sanitizers "${SHADOWLESS_SANITIZE}")
set(_shadowless_sanitize_flags -fsanitize=${SHADOWLESS_SANITIZE} -fno-omit-frame-pointer)
if ("undefined" IN_LIST _shadowless_sanitizers)
  # Any undefined behaviour fails the run instead of printing and carrying on.
  list(APPEND _shadowless_sanitize_flags -fno-sanitize-recover=undefined)
endif ()
add_compile_options(${_shadowless_sanitize_flags})
add_link_options(-fsanitize=${SHADOWLESS_SANITIZE})
message(STATUS "Shadowless: building with ${_shadowless_sanitize_flags}")

if ("address" IN_LIST _shadowless_sanitizers)
  # libstdc++ too: python3 does not link it, so without it ASan starts before libstdc++ is
  # loaded, finds no __cxa_throw to intercept, and the module's first C++ throw aborts
  # ("CHECK failed: ... real___cxa_throw").
  set(_shadowless_preload "")
  foreach (_lib libasan.so libstdc++.so)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${_lib}
      OUTPUT_VARIABLE _path OUTPUT_STRIP_TRAILING_WHITESPACE)
    if (NOT IS_ABSOLUTE "${_path}" OR NOT EXISTS "${_path}")
      message(FATAL_ERROR "SHADOWLESS_SANITIZE=${SHADOWLESS_SANITIZE}: ${CMAKE_CXX_COMPILER} does not name its "
        "${_lib} (got '${_path}'); the Python tests need it in LD_PRELOAD")
    endif ()
    list(APPEND _shadowless_preload "${_path}")
  endforeach ()
  string(REPLACE ";" ":" _shadowless_preload "${_shadowless_preload}")
  set(SHADOWLESS_SANITIZER_PYTHON_ENVIRONMENT "LD_PRELOAD=${_shadowless_preload}" "ASAN_OPTIONS=detect_leaks=0")
endif ()
