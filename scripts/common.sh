# shellcheck shell=bash disable=SC2034
# Shared helpers for the Shadowless scripts. Source it, don't run it:
#   . "$(dirname "${BASH_SOURCE[0]}")/common.sh"
#
# Sets SHADOWLESS_ROOT (the repository root, absolute), SYSTEM_PYTHON (always
# /usr/bin/python3: the pyenv python3 first on PATH cannot import vtkmodules),
# VENV, and makes apt and pip non-interactive.

SHADOWLESS_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd -P)"
SYSTEM_PYTHON=/usr/bin/python3
VENV="${SHADOWLESS_ROOT}/.venv"
BUILD_DIR="${SHADOWLESS_ROOT}/build"
# -noreset: by default Xvfb resets when its last client disconnects, and a VTK window
# opened during that reset aborts (tests open and close many windows, several at once).
XVFB_SERVER_ARGS="-screen 0 1280x1024x24 -noreset"

export DEBIAN_FRONTEND=noninteractive
export PIP_NO_INPUT=1
export PIP_DISABLE_PIP_VERSION_CHECK=1

log() { printf '==> %s\n' "$*" >&2; }
warn() { printf 'warning: %s\n' "$*" >&2; }
die() { printf 'error: %s\n' "$*" >&2; exit 1; }

# "python3.11" for /usr/bin/python3: the directory name under lib/.
python_version_dir() {
  "${SYSTEM_PYTHON}" -c 'import sys; print(f"python{sys.version_info[0]}.{sys.version_info[1]}")'
}

# egl_available: whether VTK can render here without X, through the project's headless
# EGL window (vtkHeadlessEGLRenderWindow): DISPLAY unset, make a context, say why not.
# Needs the build (the Python package in build/). Prints the reason on failure.
egl_available() {
  local py="${VENV}/bin/python"
  [[ -x "${py}" ]] || py="${SYSTEM_PYTHON}"
  env -u DISPLAY PYTHONPATH="${BUILD_DIR}/lib/$(python_version_dir)/site-packages" \
    "${py}" -c 'from shadowless import scene; scene.require_display()' 2>&1 >/dev/null
}

# run_display CMD [ARGS...]
# Runs CMD where VTK/OpenGL can render:
#   - directly when an X display is set (DISPLAY non-empty): the real (GPU) driver;
#   - directly without DISPLAY when EGL works (vtkHeadlessEGLRenderWindow renders with no
#     X server: the tests, the CLI and the examples pick it when DISPLAY is unset);
#   - under a private Xvfb server only where EGL is missing (or SHADOWLESS_FORCE_XVFB=1).
# ParaView's pvpython/pvbatch/paraview are X-only: their tests start Xvfb themselves.
# Returns CMD's exit status.
run_display() {
  if [[ "${SHADOWLESS_FORCE_XVFB:-0}" != 1 ]]; then
    if [[ -n "${DISPLAY:-}" ]]; then
      "$@"
      return
    fi
    local why
    if why="$(egl_available)"; then
      log "no DISPLAY: rendering through EGL (no X server)"
      env -u DISPLAY "$@"
      return
    fi
    warn "EGL unavailable (${why##*NoDisplayError: }); falling back to Xvfb"
  fi
  command -v xvfb-run >/dev/null 2>&1 \
    || die "no DISPLAY, no EGL and xvfb-run not found (install libegl1 libegl-mesa0 libgl1-mesa-dri, or xvfb xauth; scripts/setup.sh does)"
  xvfb-run -a -s "${XVFB_SERVER_ARGS}" "$@"
}
