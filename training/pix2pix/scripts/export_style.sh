#!/usr/bin/env bash
# Export a style's trained 512² generator (the curriculum's last stage) into models/ as
# <style>-512 (fp16-stored weights when the output stays within half a grey level),
# then measure it on the held-out test split at every size it may serve and store
# the results in its manifest entry:
#   512, 1024  the network at that size (its listed sizes);
#   256        the 512² render downscaled (it measured better than a 256² model:
#              SSIM 0.88 vs 0.84, README "Sizes");
#   2048       the 1024² render upscaled (needs `make dataset-2048`).
# Scaled sizes (multiples of 256) are served where their SSIM reaches SCALE_MIN_SSIM.
# STYLE "all" exports a shared-trunk generator (train.py --style all): one file,
# one entry per style. Sizes without test views are reported and skipped.
#
#   training/pix2pix/scripts/export_style.sh chalk
#   training/pix2pix/scripts/export_style.sh all
#   RUNS=~/.cache/prot2prot/runs-v2 training/pix2pix/scripts/export_style.sh chalk
#   RUNS=~/.cache/prot2prot/runs-from-onnx training/pix2pix/scripts/export_style.sh simple_surf,chalk   # a fine-tune
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/.." && pwd)"  # training/pix2pix
repo="$(cd "$top/../.." && pwd)"
py="$top/.venv/bin/python"
style="${1:?usage: export_style.sh STYLE (simple_surf, chalk, chalk_shadow, a comma-separated list, or all)}"
RUNS="${RUNS:-$HOME/.cache/prot2prot/runs}"
MODELS="${MODELS:-$repo/models}"
DATA="${PROT2PROT_DATASET:-$HOME/.cache/prot2prot/dataset}"
# The least SSIM vs the teacher at which a scaled size is served (models/manifest.json `scaling`).
SCALE_MIN_SSIM="${SCALE_MIN_SSIM:-0.87}"
[ -x "$py" ] || { echo "error: run $here/setup.sh first" >&2; exit 1; }
# shellcheck source=styles.sh
source "$here/styles.sh"
read_styles "$style"
template=$([ -n "$multi" ] && echo "{style}-512" || echo "$style-512")
run_dir="$RUNS/$(run_name "$style")-512"  # as train_style.sh names it

"$py" "$top/export.py" --checkpoint "$run_dir" --manifest "$MODELS/manifest.json" --id "$template" \
    --sizes 512,1024 --fp16-weights --scale-step 256 --scale-min-ssim "$SCALE_MIN_SSIM"
timing="512,1024"  # timed once, with the file's first evaluation
ids=()
for st in $styles; do ids+=("${template/\{style\}/$st}"); done
# chalk_shadow is served as the chalk generator plus the computed floor (floor_entry.py):
# its entry follows every export of a chalk generator and is measured with it.
if [[ " $styles " == *" chalk "* ]]; then
    "$py" "$top/floor_entry.py" --manifest "$MODELS/manifest.json" --from "${template/\{style\}/chalk}"
    ids+=("chalk_shadow-512")
fi
for id in "${ids[@]}"; do
    st="${id%-*}"  # <style>-512
    for size in 512 1024 256 2048; do
        source=$(( size < 512 ? 512 : size ))
        if ! compgen -G "$DATA/test/$source/views/*/$st.png" >/dev/null; then
            echo "== $id $size²: no $st test views at $DATA/test/$source, not evaluated"
            continue
        fi
        # Scaled sizes are served from a listed size's render, resized (models::Scaling): measured the same way.
        scaled=()
        if [ "$size" = 256 ]; then scaled=(--infer-size 512 --extra-split ""); fi
        if [ "$size" -gt 1024 ]; then scaled=(--infer-size 1024 --extra-split ""); fi
        "$py" "$top/evaluate.py" --manifest "$MODELS/manifest.json" --id "$id" --size "$size" \
            --source-size "$source" --data-dir "$DATA" --timing-sizes "$timing" --timing-runs 7 --write-quality \
            "${scaled[@]}"
        timing=""
    done
done
