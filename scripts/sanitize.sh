#!/usr/bin/env bash
# The sanitizer run (docs/reliability.md, "Sanitizers" and "Fuzzing"): configures and
# builds build-asan/ with AddressSanitizer + UndefinedBehaviorSanitizer (the core, the
# shadowless.core module, the core tests, FuzzCore and, unless SHADOWLESS_SANITIZE_VTK=0,
# the VTK mapper modules with their Python wrappers and C++ test driver), then runs
#   1. the core tests (ctest -L core),
#   2. the pytest suites in SANITIZED_PYTESTS (the ASan runtime goes in LD_PRELOAD: the
#      build's CMake sets it on the python.* tests),
#   3. the mapper tests in SANITIZED_MAPPER_TESTS (VTK parts only),
#   4. FuzzCore over SHADOWLESS_FUZZ_CASES cases (default 10000) of SHADOWLESS_FUZZ_SEED
#      (default 1),
# prints how long each stage took, and exits non-zero when any stage failed (every stage
# runs, so one report shows all failures). Run scripts/setup.sh first (packages, .venv).
# Environment:
#   SHADOWLESS_SANITIZE      sanitizers (default address,undefined)
#   SHADOWLESS_SANITIZE_VTK  1 (default): also the VTK modules and mapper tests; 0: not
#   SHADOWLESS_FUZZ_CASES, SHADOWLESS_FUZZ_SEED, SHADOWLESS_FUZZ_SECONDS,
#   SHADOWLESS_FUZZ_PROFILE  passed to FuzzCore (see Testing/Fuzz/FuzzCore.cxx)
# Extra arguments go to every ctest call (which runs -j$(nproc) unless they say otherwise),
# e.g. ./scripts/sanitize.sh -j1
set -euo pipefail
# shellcheck source=scripts/common.sh
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "${SHADOWLESS_ROOT}"

ASAN_DIR="${SHADOWLESS_ROOT}/build-asan"
SANITIZE="${SHADOWLESS_SANITIZE:-address,undefined}"
WITH_VTK="${SHADOWLESS_SANITIZE_VTK:-1}"
# shadowless.core alone (with the reference renderer and compare), and the mapper through
# its Python wrappers, key lights included (VTK parts only).
SANITIZED_PYTESTS=(test_core_api test_reference)
# The mapper's C++ regression tests: GPU shader, CPU backend, headless EGL window.
SANITIZED_MAPPER_TESTS=(TestAmbientFieldPhantom TestAmbientFieldCPUBackend TestHeadlessEGLRenderWindow)
if [[ "${WITH_VTK}" == 1 ]]; then
  SANITIZED_PYTESTS+=(test_mapper test_keylights)
fi
export SHADOWLESS_FUZZ_CASES="${SHADOWLESS_FUZZ_CASES:-10000}"
export SHADOWLESS_FUZZ_SEED="${SHADOWLESS_FUZZ_SEED:-1}"
# A report names the line; any report fails (the build also sets -fno-sanitize-recover).
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

if [[ -x "${VENV}/bin/python" ]]; then
  export PATH="${VENV}/bin:${PATH}"
fi

launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi

failed=()
stage() { # stage NAME CMD...: run CMD, time it, remember a failure
  local name="$1" start=${SECONDS} rc=0
  shift
  log "sanitize: ${name}"
  "$@" || rc=$?
  log "sanitize: ${name}: status ${rc} after $((SECONDS - start)) s"
  ((rc == 0)) || failed+=("${name}")
}

# -O1 -g1 (line tables, which the reports need) compiles the pybind module in half the
# time of -O2 -g; the core keeps its own -O3 (Rendering/Core/CMakeLists.txt).
build() {
  local vtk=OFF flags="-O1 -g1 -DNDEBUG"
  if [[ "${WITH_VTK}" == 1 ]]; then
    vtk=ON
  fi
  cmake -S . -B "${ASAN_DIR}" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="${flags}" -DCMAKE_C_FLAGS_RELWITHDEBINFO="${flags}" \
    -DPython3_EXECUTABLE="${SYSTEM_PYTHON}" -DSHADOWLESS_SANITIZE="${SANITIZE}" \
    -DSHADOWLESS_BUILD_VTK="${vtk}" -DSHADOWLESS_BUILD_HEADLESS="${vtk}" -DSHADOWLESS_BUILD_PLUGIN=OFF \
    -DSHADOWLESS_BUILD_GLHOST=OFF "${launcher[@]}" >/dev/null
  cmake --build "${ASAN_DIR}" -j"$(nproc)"
}

ctest_args=(--test-dir "${ASAN_DIR}" --output-on-failure --no-tests=error -j"$(nproc)")
python_regex="^python\\.($(IFS='|'; echo "${SANITIZED_PYTESTS[*]}"))\$"
mapper_regex="-($(IFS='|'; echo "${SANITIZED_MAPPER_TESTS[*]}"))\$"

stage "build build-asan/ (${SANITIZE})" build
if [[ -z "${failed[*]}" ]]; then
  stage "core tests" ctest "${ctest_args[@]}" -L '^core$' "$@"
  # Rendering tests: EGL without DISPLAY, else Xvfb (common.sh, run_display).
  stage "pytest ${SANITIZED_PYTESTS[*]}" \
    run_display ctest "${ctest_args[@]}" -R "${python_regex}" "$@"
  if [[ "${WITH_VTK}" == 1 ]]; then
    stage "mapper tests ${SANITIZED_MAPPER_TESTS[*]}" \
      run_display ctest "${ctest_args[@]}" -R "${mapper_regex}" "$@"
  fi
  stage "FuzzCore (${SHADOWLESS_FUZZ_CASES} cases, seed ${SHADOWLESS_FUZZ_SEED})" "${ASAN_DIR}/bin/FuzzCore"
fi

if ((${#failed[@]})); then
  printf 'error: sanitizer run failed: %s\n' "${failed[@]}" >&2
  exit 1
fi
log "sanitize: all stages passed"
