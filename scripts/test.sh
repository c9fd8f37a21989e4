#!/usr/bin/env bash
# Run every test of the build in build/ (C++ and Python). Without a DISPLAY the
# tests render through EGL (no X server); Xvfb only where EGL is missing (common.sh,
# run_display); the ParaView tests start their own Xvfb (ParaView 5.11 is X-only). Run scripts/setup.sh first. Extra arguments go to ctest,
# e.g. ./scripts/test.sh -j2   or   ./scripts/test.sh -R Python
# Exits with ctest's status; fails when no tests are found.
set -euo pipefail
# shellcheck source=scripts/common.sh
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "${SHADOWLESS_ROOT}"

[[ -f "${BUILD_DIR}/CTestTestfile.cmake" ]] \
  || die "no tests in build/ (run ./scripts/setup.sh first)"

# The venv (made from /usr/bin/python3) first on PATH, so a test that runs
# "python3" never gets the pyenv interpreter, which cannot import vtkmodules.
if [[ -x "${VENV}/bin/python" ]]; then
  export PATH="${VENV}/bin:${PATH}"
  export VIRTUAL_ENV="${VENV}"
fi

log "ctest --test-dir build --output-on-failure --no-tests=error $*"
rc=0
run_display ctest --test-dir build --output-on-failure --no-tests=error "$@" || rc=$?
exit "${rc}"
