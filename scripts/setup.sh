#!/usr/bin/env bash
# Set up Shadowless on Debian 12, idempotently; safe to run again at any time.
#   1. installs the Debian packages that are missing (apt-get; sudo when not root)
#   2. creates .venv from /usr/bin/python3 (--system-site-packages, so it sees
#      ParaView's vtkmodules) and installs openexr, pytest, matplotlib, glad2 and
#      SimpleITK into it (scikit-image comes from Debian's python3-skimage)
#   3. obtains the CT data into .cache/data/ (scripts/fetch_data.sh)
#   4. configures and builds into build/ (CMake + Ninja, Release)
#   5. makes the built Python package importable from .venv (a .pth file, no pip)
#      and writes the .venv/bin/shadowless command
# Environment:
#   SHADOWLESS_CMAKE_ARGS   extra arguments for the cmake configure step
#                           (word-split, e.g. "-DSHADOWLESS_BUILD_TESTING=OFF")
#   SHADOWLESS_SHARED_DATA  where to look for lung1_image.nrrd before PyPI
#                           (default: ../shared/data next to the repository)
set -euo pipefail
# shellcheck source=scripts/common.sh
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "${SHADOWLESS_ROOT}"

# ---------------------------------------------------------------- 1. packages
# ParaView 5.11's SDK carries the VTK 9.2 we build against. Never libvtk9-dev or
# python3-vtk9: they conflict with paraview-dev / python3-paraview.
APT_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  paraview paraview-dev python3-paraview
  python3-dev python3-numpy python3-venv
  python3-skimage  # shadowless compare: SSIM/PSNR from scikit-image (matches Debian's numpy)
  libglew-dev libgl1-mesa-dev libx11-dev mpi-default-dev mpi-default-bin
  libopenexr-dev pybind11-dev libglm-dev
  libdouble-conversion-dev  # find_package(ParaView) for the plugin: VTK::doubleconversion
  xvfb xauth libgl1-mesa-dri mesa-utils
  libegl1 libegl-dev libegl-mesa0 libosmesa6  # headless: EGL (headers + runtime), OSMesa runtime
)
FORBIDDEN_PACKAGES=(libvtk9-dev python3-vtk9)

pkg_installed() {
  [[ "$(dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null)" == installed ]]
}

command -v dpkg-query >/dev/null 2>&1 || die "dpkg-query not found: this script supports Debian 12 only"

for p in "${FORBIDDEN_PACKAGES[@]}"; do
  if pkg_installed "${p}"; then
    die "${p} is installed; it conflicts with ParaView's VTK (paraview-dev / python3-paraview).
Remove it first: apt-get remove ${FORBIDDEN_PACKAGES[*]}"
  fi
done

missing=()
for p in "${APT_PACKAGES[@]}"; do
  pkg_installed "${p}" || missing+=("${p}")
done

if ((${#missing[@]})); then
  if [[ "$(id -u)" == 0 ]]; then
    SUDO=()
  elif command -v sudo >/dev/null 2>&1; then
    SUDO=(sudo)
  else
    die "missing Debian packages (${missing[*]}) and not root, with no sudo.
Install them as root: apt-get install --no-install-recommends ${missing[*]}"
  fi
  log "installing missing Debian packages: ${missing[*]}"
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
    --no-install-recommends -o Dpkg::Use-Pty=0 \
    -o Dpkg::Options::=--force-confdef -o Dpkg::Options::=--force-confold \
    "${missing[@]}" </dev/null
  for p in "${missing[@]}"; do
    pkg_installed "${p}" || die "package ${p} is still not installed after apt-get install"
  done
else
  log "Debian packages: all ${#APT_PACKAGES[@]} installed"
fi

# ------------------------------------------------------------------ 2. venv
# Always from /usr/bin/python3 (which imports ParaView's vtkmodules), never the
# python3 first on PATH (e.g. pyenv's, which cannot).
venv_ok() {
  [[ -x "${VENV}/bin/python" && -f "${VENV}/pyvenv.cfg" ]] || return 1
  grep -Eq '^home *= */usr/bin *$' "${VENV}/pyvenv.cfg" || return 1
  grep -Eq '^include-system-site-packages *= *true *$' "${VENV}/pyvenv.cfg" || return 1
  "${VENV}/bin/python" -c 'import sys' >/dev/null 2>&1
}

if ! venv_ok; then
  if [[ -e "${VENV}" ]]; then
    warn ".venv exists but was not made by '${SYSTEM_PYTHON} -m venv --system-site-packages'; recreating it"
    rm -rf "${VENV}"
  fi
  log "creating .venv from ${SYSTEM_PYTHON} (--system-site-packages)"
  "${SYSTEM_PYTHON}" -m venv --system-site-packages "${VENV}"
fi

# glad2: generates the GL loader of Rendering/GLHost at build time (.venv/bin/glad).
# SimpleITK: the medical-image readers (orientation of NRRD, NIfTI, MetaImage, DICOM);
# it has no Debian package and no numpy pin.
PIP_REQUIREMENTS=("openexr>=3.3,<4" pytest matplotlib "glad2==2.0.8" "SimpleITK>=2.3,<3")
# Importable already (from the venv or the system) and openexr in [3.3, 4)?
pip_requirements_met() {
  "${VENV}/bin/python" - <<'EOF' >/dev/null 2>&1
import importlib.metadata as md
import OpenEXR, pytest, matplotlib, glad, SimpleITK, skimage  # noqa: F401
assert md.version("glad2") == "2.0.8"
major, minor = (int(x) for x in md.version("openexr").split(".")[:2])
raise SystemExit(0 if (major, minor) >= (3, 3) and major < 4 else 1)
EOF
}

if pip_requirements_met; then
  log "Python packages in .venv: openexr, pytest, matplotlib, glad2, SimpleITK, scikit-image present"
else
  log "pip-installing into .venv: ${PIP_REQUIREMENTS[*]}"
  "${VENV}/bin/python" -m pip install -q "${PIP_REQUIREMENTS[@]}"
  pip_requirements_met || die "after pip install, .venv still cannot import OpenEXR (>=3.3,<4), pytest, matplotlib, glad2 (2.0.8), SimpleITK and skimage (Debian python3-skimage)"
fi

# ------------------------------------------------------------------ 3. data
# Before the build, so the CT is there even when the build fails.
bash "${SHADOWLESS_ROOT}/scripts/fetch_data.sh"

# ------------------------------------------------------------ 4. configure/build
extra_cmake_args=()
if [[ -n "${SHADOWLESS_CMAKE_ARGS:-}" ]]; then
  read -r -a extra_cmake_args <<<"${SHADOWLESS_CMAKE_ARGS}"
fi

log "configuring build/ (cmake -G Ninja, Release${extra_cmake_args[*]:+, ${extra_cmake_args[*]}})"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DPython3_EXECUTABLE="${SYSTEM_PYTHON}" "${extra_cmake_args[@]}"
log "building (cmake --build build -j$(nproc))"
cmake --build build -j"$(nproc)"

# ------------------------------------------ 5. Python package into .venv, no pip
pyver="$(python_version_dir)"
pkg_parent="${BUILD_DIR}/lib/${pyver}/site-packages"
venv_site="$("${VENV}/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
[[ -d "${venv_site}" ]] || die "venv site-packages not found: ${venv_site}"
if [[ ! -d "${pkg_parent}/shadowless" ]]; then
  warn "the build did not produce ${pkg_parent#"${SHADOWLESS_ROOT}"/}/shadowless/ (SHADOWLESS_BUILD_PYTHON off?)"
fi
printf '%s\n' "${pkg_parent}" >"${venv_site}/shadowless-build.pth"
log "wrote ${venv_site#"${SHADOWLESS_ROOT}"/}/shadowless-build.pth -> ${pkg_parent#"${SHADOWLESS_ROOT}"/}"

cli="${VENV}/bin/shadowless"
cat >"${cli}.tmp" <<EOF
#!/bin/sh
# Written by scripts/setup.sh: the Shadowless command line, run with .venv's python.
exec "${VENV}/bin/python" -m shadowless.cli "\$@"
EOF
chmod 0755 "${cli}.tmp"
mv -f "${cli}.tmp" "${cli}"
log "wrote .venv/bin/shadowless"

if "${VENV}/bin/python" -c 'import shadowless' >/dev/null 2>&1; then
  log "import shadowless from .venv: ok"
else
  warn "'${VENV#"${SHADOWLESS_ROOT}"/}/bin/python -c \"import shadowless\"' fails; the shadowless command will not work yet"
fi

log "set-up complete. Run the tests: ./scripts/test.sh"
