#!/usr/bin/env bash
# Obtain the real volumes used by the quick start, the tests and the benchmarks:
#   .cache/data/lung1_image.nrrd   chest CT (int16, 512x512x48, 0.5703x0.5703x5 mm)
#   .cache/data/brain1_image.nrrd  brain MRI (256x256x25, 0.78x0.78x6.5 mm, y flipped)
# Both are data/*.nrrd of the pyradiomics 3.0.1 source distribution (BSD-3-Clause).
# Sources, in order, per file:
#   1. $SHADOWLESS_SHARED_DATA/<name> (default: ../shared/data, next to the repo)
#   2. the pyradiomics 3.0.1 sdist from PyPI, downloaded once with pip in a
#      throwaway venv
# Every file is checked against a fixed sha256 either way. Idempotent: an
# existing file with the right checksum is kept; a wrong one is replaced.
# Usage: scripts/fetch_data.sh [--force]
set -euo pipefail
# shellcheck source=scripts/common.sh
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "${SHADOWLESS_ROOT}"

# name -> sha256 of the file inside the sdist
declare -A FILE_SHA256=(
  [lung1_image.nrrd]=379fa48bf34cfa961e6f5ec19c0c38757a30b9aa884212ef28dc29b5061c64ed
  [brain1_image.nrrd]=fffdb111ee8b428ede7256707393c927a7d5be912f0604cf3c6f1bd5fc9644cf
)
FILES=(lung1_image.nrrd brain1_image.nrrd)
SDIST_SHA256=47c57f441d6cb7973fa3b2ea48d3948df78e3348e1c69e1e2ff19001601fc2f5
SDIST_NAME=pyradiomics-3.0.1.tar.gz
SDIST_DIR=pyradiomics-3.0.1/data

DEST_DIR="${SHADOWLESS_ROOT}/.cache/data"
SHARED_DATA="${SHADOWLESS_SHARED_DATA:-${SHADOWLESS_ROOT}/../shared/data}"

force=0
case "${1:-}" in
  --force) force=1 ;;
  "") ;;
  *) die "usage: scripts/fetch_data.sh [--force]" ;;
esac

sha256_of() { sha256sum "$1" | cut -d' ' -f1; }

# check_sha FILE EXPECTED WHAT: die with a clear message on mismatch.
check_sha() {
  local got
  got="$(sha256_of "$1")"
  [[ "${got}" == "$2" ]] || die "sha256 mismatch for $3 ($1):
  expected ${2}
  got      ${got}"
}

mkdir -p "${DEST_DIR}"
TMP="$(mktemp -d "${DEST_DIR}/.fetch.XXXXXX")"
trap 'rm -rf "${TMP}"' EXIT

# download_sdist: the sdist into ${TMP}/dl once, checked.
tarball="${TMP}/dl/${SDIST_NAME}"
download_sdist() {
  [[ -f "${tarball}" ]] && return 0
  log "downloading the pyradiomics 3.0.1 sdist from PyPI"
  [[ -x "${SYSTEM_PYTHON}" ]] || die "${SYSTEM_PYTHON} not found (install python3 python3-venv)"
  # pip needs the sdist's build requirements to read its metadata, so the
  # download runs in a throwaway venv with them installed (no build isolation).
  "${SYSTEM_PYTHON}" -m venv "${TMP}/venv" \
    || die "could not create a venv with ${SYSTEM_PYTHON} (is python3-venv installed?)"
  "${TMP}/venv/bin/python" -m pip install -q versioneer numpy wheel
  "${TMP}/venv/bin/python" -m pip download -q --no-deps --no-build-isolation \
    --no-binary :all: pyradiomics==3.0.1 -d "${TMP}/dl"
  [[ -f "${tarball}" ]] || die "pip download did not produce ${SDIST_NAME} (got: $(ls "${TMP}/dl"))"
  check_sha "${tarball}" "${SDIST_SHA256}" "the pyradiomics 3.0.1 sdist"
}

# obtain NAME: .cache/data/NAME with its checksum, from the shared copy or the sdist.
obtain() {
  local name="$1" sha="${FILE_SHA256[$1]}" dest="${DEST_DIR}/$1"
  if [[ -f "${dest}" && "${force}" == 0 ]]; then
    if [[ "$(sha256_of "${dest}")" == "${sha}" ]]; then
      log "data present: ${dest#"${SHADOWLESS_ROOT}"/} (sha256 ok)"
      return 0
    fi
    warn "${dest} has the wrong sha256; fetching it again"
  fi
  if [[ -f "${SHARED_DATA}/${name}" ]]; then
    log "copying ${name} from ${SHARED_DATA}"
    check_sha "${SHARED_DATA}/${name}" "${sha}" "the shared copy of ${name}"
    cp "${SHARED_DATA}/${name}" "${TMP}/${name}"
  else
    log "no ${SHARED_DATA}/${name}"
    download_sdist
    mkdir -p "${TMP}/x"
    tar -xzf "${tarball}" -C "${TMP}/x" "${SDIST_DIR}/${name}"
    mv "${TMP}/x/${SDIST_DIR}/${name}" "${TMP}/${name}"
  fi
  check_sha "${TMP}/${name}" "${sha}" "${name}"
  chmod 0644 "${TMP}/${name}"
  mv -f "${TMP}/${name}" "${dest}"
  log "data ready: ${dest#"${SHADOWLESS_ROOT}"/} (sha256 ${sha})"
}

for f in "${FILES[@]}"; do
  obtain "${f}"
done
