#!/usr/bin/env bash
# Export one style's two trained generators into models/ (fp16-stored weights when
# the output stays within half a grey level): <style>-256 serves 256,
# <style>-512 serves 512 and 1024; then measure them on the held-out test split
# at each size and store the results in their manifest entries. Sizes without test views (e.g. no 1024² teacher renders
# yet) are reported and skipped.
#
#   training/pix2pix/export_style.sh chalk
#   RUNS=~/.cache/prot2prot/runs-v2 STAGES=512 training/pix2pix/export_style.sh chalk   # only <style>-512
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
py="$here/.venv/bin/python"
style="${1:?usage: export_style.sh STYLE (simple_surf, chalk or chalk_shadow)}"
RUNS="${RUNS:-$HOME/.cache/prot2prot/runs}"
MODELS="${MODELS:-$repo/models}"
DATA="${PROT2PROT_DATASET:-$HOME/.cache/prot2prot/dataset}"
STAGES="${STAGES:-256 512}"
[ -x "$py" ] || { echo "error: run $here/setup.sh first" >&2; exit 1; }
want() { [[ " $STAGES " == *" $1 "* ]]; }

# Per-size models, as in the paper: the 256² stage serves 256 (it measured better
# there than the 512² model), the 512² stage serves 512 and 1024.
if want 256; then
    "$py" "$here/export.py" --checkpoint "$RUNS/$style-256" --manifest "$MODELS/manifest.json" --id "$style-256" \
        --sizes 256 --fp16-weights
fi
if want 512; then
    "$py" "$here/export.py" --checkpoint "$RUNS/$style-512" --manifest "$MODELS/manifest.json" --id "$style-512" \
        --sizes 512,1024 --fp16-weights
fi
for size in 256 512 1024; do
    source=$(( size < 512 ? 512 : size ))
    stage=$(( size < 512 ? 256 : 512 ))
    id="$style-$stage"
    want "$stage" || continue
    if ! compgen -G "$DATA/test/$source/views/*/meta.json" >/dev/null; then
        echo "== $id $size²: no test views at $DATA/test/$source, not evaluated"
        continue
    fi
    timing=""
    [ "$size" = 256 ] && timing="256"
    [ "$size" = 512 ] && timing="512,1024"
    "$py" "$here/evaluate.py" --manifest "$MODELS/manifest.json" --id "$id" --size "$size" \
        --source-size "$source" --data-dir "$DATA" --timing-sizes "$timing" --timing-runs 7 --write-quality
done
