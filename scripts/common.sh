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

# run_display CMD [ARGS...]
# Runs CMD directly when an X display is available (DISPLAY set and non-empty),
# otherwise under a private Xvfb server. This VTK is X-only (no OSMesa, no EGL),
# so every VTK/OpenGL render needs an X server; with a real DISPLAY the real
# (GPU) driver is used. SHADOWLESS_FORCE_XVFB=1 uses Xvfb even with a DISPLAY.
# Returns CMD's exit status.
run_display() {
  if [[ -n "${DISPLAY:-}" && "${SHADOWLESS_FORCE_XVFB:-0}" != 1 ]]; then
    "$@"
  else
    command -v xvfb-run >/dev/null 2>&1 \
      || die "no DISPLAY and xvfb-run not found (install xvfb xauth, or run scripts/setup.sh)"
    xvfb-run -a -s "${XVFB_SERVER_ARGS}" "$@"
  fi
}
