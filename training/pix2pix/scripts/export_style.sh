#!/usr/bin/env bash
# Export one style's two trained generators into models/ (fp16-stored weights when
# the output stays within half a grey level): <style>-256 serves 256,
# <style>-512 serves 512 and 1024, and scaled sizes (multiples of 256 up to the largest
# size measured, 2048 from `make dataset-2048`) where their SSIM reaches SCALE_MIN_SSIM; then measure them on the held-out test split
# at each size and store the results in their manifest entries. Sizes without test views (e.g. no 1024² teacher renders
# yet) are reported and skipped.
#
#   training/pix2pix/scripts/export_style.sh chalk
#   RUNS=~/.cache/prot2prot/runs-v2 STAGES=512 training/pix2pix/scripts/export_style.sh chalk   # only <style>-512
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/.." && pwd)"  # training/pix2pix
repo="$(cd "$top/../.." && pwd)"
py="$top/.venv/bin/python"
style="${1:?usage: export_style.sh STYLE (simple_surf, chalk or chalk_shadow)}"
RUNS="${RUNS:-$HOME/.cache/prot2prot/runs}"
MODELS="${MODELS:-$repo/models}"
DATA="${PROT2PROT_DATASET:-$HOME/.cache/prot2prot/dataset}"
STAGES="${STAGES:-256 512}"
# The least SSIM vs the teacher at which a scaled size is served (models/manifest.json `scaling`).
SCALE_MIN_SSIM="${SCALE_MIN_SSIM:-0.88}"
[ -x "$py" ] || { echo "error: run $here/setup.sh first" >&2; exit 1; }
want() { [[ " $STAGES " == *" $1 "* ]]; }

# Per-size models, as in the paper: the 256² stage serves 256 (it measured better
# there than the 512² model), the 512² stage serves 512 and 1024.
for stage in 256 512; do
    want "$stage" || continue
    id="$style-$stage"
    sizes=$([ "$stage" = 256 ] && echo 256 || echo 512,1024)
    scale=$([ "$stage" = 256 ] && echo "" || echo "--scale-step 256 --scale-min-ssim $SCALE_MIN_SSIM")
    # shellcheck disable=SC2086
    "$py" "$top/export.py" --checkpoint "$RUNS/$id" --manifest "$MODELS/manifest.json" --id "$id" \
        --sizes "$sizes" --fp16-weights $scale
    timing="$sizes"  # timed once, with the model's first evaluation
    evaluated="$sizes$([ -n "$scale" ] && echo ,2048)"
    for size in ${evaluated//,/ }; do
        source=$(( size < 512 ? 512 : size ))
        if ! compgen -G "$DATA/test/$source/views/*/meta.json" >/dev/null; then
            echo "== $id $size²: no test views at $DATA/test/$source, not evaluated"
            continue
        fi
        # Scaled sizes are served from the 1024² render, resized (models::Scaling): measured the same way.
        scaled=()
        if [ "$size" -gt 1024 ]; then scaled=(--infer-size 1024 --extra-split ""); fi
        "$py" "$top/evaluate.py" --manifest "$MODELS/manifest.json" --id "$id" --size "$size" \
            --source-size "$source" --data-dir "$DATA" --timing-sizes "$timing" --timing-runs 7 --write-quality \
            "${scaled[@]}"
        timing=""
    done
done
