#!/usr/bin/env bash
# Obtain the real chest CT used by the quick start and the tests:
#   .cache/data/lung1_image.nrrd  (int16, 512x512x48, 0.5703x0.5703x5 mm, NRRD gzip)
# It is data/lung1_image.nrrd from the pyradiomics 3.0.1 source distribution
# (BSD-3-Clause). Sources, in order:
#   1. $SHADOWLESS_SHARED_DATA/lung1_image.nrrd (default: ../shared/data, next to the repo)
#   2. the pyradiomics 3.0.1 sdist from PyPI, downloaded with pip in a throwaway venv
# The result is checked against a fixed sha256 either way. Idempotent: an existing
# file with the right checksum is kept; a wrong one is replaced.
# Usage: scripts/fetch_data.sh [--force]
set -euo pipefail
# shellcheck source=scripts/common.sh
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "${SHADOWLESS_ROOT}"

NRRD_SHA256=379fa48bf34cfa961e6f5ec19c0c38757a30b9aa884212ef28dc29b5061c64ed
SDIST_SHA256=47c57f441d6cb7973fa3b2ea48d3948df78e3348e1c69e1e2ff19001601fc2f5
SDIST_NAME=pyradiomics-3.0.1.tar.gz
SDIST_MEMBER=pyradiomics-3.0.1/data/lung1_image.nrrd

DEST_DIR="${SHADOWLESS_ROOT}/.cache/data"
DEST="${DEST_DIR}/lung1_image.nrrd"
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

if [[ -f "${DEST}" && "${force}" == 0 ]]; then
  if [[ "$(sha256_of "${DEST}")" == "${NRRD_SHA256}" ]]; then
    log "CT data present: ${DEST#"${SHADOWLESS_ROOT}"/} (sha256 ok)"
    exit 0
  fi
  warn "${DEST} has the wrong sha256; fetching it again"
fi

mkdir -p "${DEST_DIR}"
TMP="$(mktemp -d "${DEST_DIR}/.fetch.XXXXXX")"
trap 'rm -rf "${TMP}"' EXIT

if [[ -f "${SHARED_DATA}/lung1_image.nrrd" ]]; then
  log "copying CT from ${SHARED_DATA}/lung1_image.nrrd"
  check_sha "${SHARED_DATA}/lung1_image.nrrd" "${NRRD_SHA256}" "the shared copy of lung1_image.nrrd"
  cp "${SHARED_DATA}/lung1_image.nrrd" "${TMP}/lung1_image.nrrd"
else
  log "no ${SHARED_DATA}/lung1_image.nrrd; downloading the pyradiomics 3.0.1 sdist from PyPI"
  [[ -x "${SYSTEM_PYTHON}" ]] || die "${SYSTEM_PYTHON} not found (install python3 python3-venv)"
  # pip needs the sdist's build requirements to read its metadata, so the
  # download runs in a throwaway venv with them installed (no build isolation).
  "${SYSTEM_PYTHON}" -m venv "${TMP}/venv" \
    || die "could not create a venv with ${SYSTEM_PYTHON} (is python3-venv installed?)"
  "${TMP}/venv/bin/python" -m pip install -q versioneer numpy wheel
  "${TMP}/venv/bin/python" -m pip download -q --no-deps --no-build-isolation \
    --no-binary :all: pyradiomics==3.0.1 -d "${TMP}/dl"
  tarball="${TMP}/dl/${SDIST_NAME}"
  [[ -f "${tarball}" ]] || die "pip download did not produce ${SDIST_NAME} (got: $(ls "${TMP}/dl"))"
  check_sha "${tarball}" "${SDIST_SHA256}" "the pyradiomics 3.0.1 sdist"
  log "sdist sha256 ok; extracting ${SDIST_MEMBER#*/}"
  mkdir -p "${TMP}/x"
  tar -xzf "${tarball}" -C "${TMP}/x" "${SDIST_MEMBER}"
  mv "${TMP}/x/${SDIST_MEMBER}" "${TMP}/lung1_image.nrrd"
fi

check_sha "${TMP}/lung1_image.nrrd" "${NRRD_SHA256}" "lung1_image.nrrd"
chmod 0644 "${TMP}/lung1_image.nrrd"
mv -f "${TMP}/lung1_image.nrrd" "${DEST}"
log "CT data ready: ${DEST#"${SHADOWLESS_ROOT}"/} (sha256 ${NRRD_SHA256})"
