#!/usr/bin/env bash
# Quick start: set everything up (scripts/setup.sh), then render the real chest
# CT with precomputed ambient lighting and print the run's statistics (timings).
# Writes out/lung1_ct-bone.png (8-bit image), out/lung1_ct-bone.exr (float image)
# and out/lung1_ct-bone.json (statistics).
set -euo pipefail
# shellcheck source=scripts/common.sh
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "${SHADOWLESS_ROOT}"

bash scripts/setup.sh

CT=.cache/data/lung1_image.nrrd
OUT=out
NAME=lung1_ct-bone
[[ -f "${CT}" ]] || die "${CT} is missing (scripts/fetch_data.sh should have made it)"
[[ -x "${VENV}/bin/shadowless" ]] || die ".venv/bin/shadowless is missing (scripts/setup.sh should have written it)"
mkdir -p "${OUT}"
rm -f "${OUT}/${NAME}.png" "${OUT}/${NAME}.exr" "${OUT}/${NAME}.json"

log "rendering ${CT} (preset ct-bone, 512x512, precomputed ambient lighting)"
run_display "${VENV}/bin/shadowless" render "${CT}" --preset ct-bone \
  -o "${OUT}/${NAME}.png" --exr "${OUT}/${NAME}.exr" --stats "${OUT}/${NAME}.json" \
  --size 512x512 --elevation -90

for f in "${OUT}/${NAME}.png" "${OUT}/${NAME}.exr" "${OUT}/${NAME}.json"; do
  [[ -s "${f}" ]] || die "the render did not write ${f}"
done

log "statistics (${OUT}/${NAME}.json):"
"${VENV}/bin/python" -m json.tool "${OUT}/${NAME}.json"
log "wrote ${OUT}/${NAME}.png, ${OUT}/${NAME}.exr, ${OUT}/${NAME}.json"
