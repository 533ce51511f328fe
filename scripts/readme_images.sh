#!/usr/bin/env bash
# Regenerate the README's images (docs/images/) from the shipped models:
# 5IY4 in each style through the CLI (the same pipeline the service runs),
# coloured by selection, with a transparent background composited on a dark
# and a checkered background, the two animations, and the evaluation contact
# sheets and worst views written by evaluate.py (make export).
#
#   scripts/readme_images.sh [styles] [colors] [transparent] [animations] [eval]   (default: all)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
bin=target/release/prot2prot
eval_dir="${PROT2PROT_EVAL:-$HOME/.cache/prot2prot/eval}"
pdb=../shared/structures/examples/5iy4.pdb
parts="${*:-styles colors transparent animations eval}"
[ -x "$bin" ] || { echo "error: $bin missing (make build)" >&2; exit 1; }
mkdir -p docs/images
render() { "$bin" render "$pdb" --models models --size 512 --viewport '{"fit":true}' "$@" >/dev/null; }
for part in $parts; do
  case "$part" in
    styles)
      for style in simple_surf chalk chalk_shadow; do
          render --style "$style" --out "docs/images/5iy4-$style-512.png"
      done
      render --style chalk --color '#33aa55' --out docs/images/5iy4-chalk-green-512.png
      ;;
    colors)
      render --style chalk --color-by chain --color-strength 1 --out docs/images/5iy4-chalk-by-chain-512.png
      render --style chalk \
          --colors '[{"chains": ["B", "D", "F"], "color": "#d55e00", "strength": 1}, {"residues": "A:1-120", "color": "#0072b2", "strength": 1}]' \
          --out docs/images/5iy4-chalk-colors-512.png
      ;;
    transparent)
      tmp="$(mktemp -d)"
      for style in chalk chalk_shadow; do
          render --style "$style" --background transparent --out "$tmp/$style.png"
      done
      # Dark: #1f2430; checkered: 16 px squares of #ffffff and #c8c8c8.
      .venv/bin/python - "$tmp" <<'PY'
import sys
from PIL import Image
tmp = sys.argv[1]
for style in ("chalk", "chalk_shadow"):
    fg = Image.open(f"{tmp}/{style}.png")
    assert fg.mode == "RGBA", fg.mode
    dark = Image.new("RGBA", fg.size, (0x1F, 0x24, 0x30, 255))
    checker = Image.new("RGBA", fg.size)
    checker.putdata([(255, 255, 255, 255) if (x // 16 + y // 16) % 2 == 0 else (200, 200, 200, 255)
                     for y in range(fg.size[1]) for x in range(fg.size[0])])
    for name, bg in (("dark", dark), ("checker", checker)):
        Image.alpha_composite(bg, fg).convert("RGB").save(f"docs/images/5iy4-{style}-transparent-{name}-512.png", optimize=True)
PY
      rm -r "$tmp"
      ;;
    animations)
      "$bin" animate "$pdb" --models models --kind turntable --frames 24 --style chalk --size 256 \
          --viewport '{"fit": true, "euler": {"x": -20}}' --out docs/images/5iy4-turntable.gif >/dev/null
      "$bin" animate ../shared/structures/frames/2juy_nmr_24models.pdb --models models --kind turntable \
          --frames 48 --style simple_surf --size 512 --viewport '{"fit": true}' \
          --out docs/images/2juy-nmr-turntable.mp4 >/dev/null
      ;;
    eval)
      for style in simple_surf chalk chalk_shadow; do
          for sheet in contact_sheet worst_views; do
              src="$eval_dir/$style-512-512/$sheet.png"
              if [ ! -f "$src" ] && [ "$sheet" = worst_views ]; then
                  echo "warning: $src missing (evaluated before evaluate.py drew it): skipped" >&2
                  continue
              fi
              [ -f "$src" ] || { echo "error: $src missing (make export STYLE=$style)" >&2; exit 1; }
              dst="docs/images/eval-$style-512.jpg"
              [ "$sheet" = worst_views ] && dst="docs/images/worst-$style-512.jpg"
              # The 10-row worst-views sheet at 2/3 scale: ~0.25 MB of git history per style and round.
              .venv/bin/python -c 'import sys; from PIL import Image
im = Image.open(sys.argv[1]).convert("RGB"); k = float(sys.argv[3])
im.resize((round(im.width * k), round(im.height * k)), Image.LANCZOS).save(sys.argv[2], quality=85, optimize=True)' \
                  "$src" "$dst" "$([ "$sheet" = worst_views ] && echo 0.6667 || echo 1)"
          done
      done
      ;;
    *) echo "error: unknown part $part (styles, colors, transparent, animations, eval)" >&2; exit 2 ;;
  esac
done
ls -l docs/images
