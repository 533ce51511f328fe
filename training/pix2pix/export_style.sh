#!/usr/bin/env bash
# Export one style's trained 512² generator into models/ (fp16-stored weights when
# the output stays within half a grey level), serving 256, 512 and 1024, then
# measure it on the held-out test split at each size and store the results in
# its manifest entry. Sizes without test views (e.g. no 1024² teacher renders
# yet) are reported and skipped.
#
#   training/pix2pix/export_style.sh chalk
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
py="$here/.venv/bin/python"
style="${1:?usage: export_style.sh STYLE (simple_surf, chalk or chalk_shadow)}"
RUNS="${RUNS:-$HOME/.cache/prot2prot/runs}"
MODELS="${MODELS:-$repo/models}"
DATA="${PROT2PROT_DATA:-$HOME/.cache/prot2prot/dataset}"
[ -x "$py" ] || { echo "error: run $here/setup.sh first" >&2; exit 1; }

"$py" "$here/export.py" --checkpoint "$RUNS/$style-512" --manifest "$MODELS/manifest.json" --id "$style" \
    --sizes 256,512,1024 --fp16-weights
for size in 256 512 1024; do
    source=$(( size < 512 ? 512 : size ))
    if ! compgen -G "$DATA/test/$source/views/*/meta.json" >/dev/null; then
        echo "== $style $size²: no test views at $DATA/test/$source, not evaluated"
        continue
    fi
    timing=""
    [ "$size" = 512 ] && timing="256,512,1024"
    "$py" "$here/evaluate.py" --manifest "$MODELS/manifest.json" --id "$style" --size "$size" \
        --source-size "$source" --data-dir "$DATA" --timing-sizes "$timing" --timing-runs 7 --write-quality
done
