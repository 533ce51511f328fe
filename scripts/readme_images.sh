#!/usr/bin/env bash
# Regenerate the README's images (docs/images/) from the shipped models:
# 5IY4 in each style through the CLI (the same pipeline the service runs) and
# the evaluation contact sheets written by evaluate.py (make export).
#
#   scripts/readme_images.sh
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
bin=target/release/prot2prot
eval_dir="${PROT2PROT_EVAL:-$HOME/.cache/prot2prot/eval}"
pdb=../shared/structures/examples/5iy4.pdb
[ -x "$bin" ] || { echo "error: $bin missing (make build)" >&2; exit 1; }
mkdir -p docs/images
for style in simple_surf chalk chalk_shadow; do
    "$bin" render "$pdb" --models models --style "$style" --size 512 --viewport '{"fit":true}' \
        --out "docs/images/5iy4-$style-512.png"
done
"$bin" render "$pdb" --models models --style chalk --size 512 --viewport '{"fit":true}' --color '#33aa55' \
    --out docs/images/5iy4-chalk-green-512.png
for style in simple_surf chalk chalk_shadow; do
    sheet="$eval_dir/$style-512-512/contact_sheet.png"
    [ -f "$sheet" ] || { echo "error: $sheet missing (make export STYLE=$style)" >&2; exit 1; }
    .venv/bin/python -c 'import sys; from PIL import Image; Image.open(sys.argv[1]).convert("RGB").save(sys.argv[2], quality=85, optimize=True)' \
        "$sheet" "docs/images/eval-$style-512.jpg"
done
ls -l docs/images
