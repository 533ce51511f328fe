#!/usr/bin/env bash
# Generator losses compared at equal steps: one style, the same views, seed and
# schedule for each variant; each run is exported to a scratch manifest and
# measured with evaluate.py on the held-out test split (SSIM, PSNR, sharpness
# ratio, checkerboard ratio, colour error at atom centres). Resumable: a
# finished run is skipped, an unfinished one resumes. Never writes models/.
#
#   training/pix2pix/scripts/compare_losses.sh                 # chalk, 256², 3000 steps, the first 300 train views
#   STYLE=simple_surf SIZE=512 STEPS=1500 VIEWS=600 training/pix2pix/scripts/compare_losses.sh
#   VARIANTS="l1 l1_ssim50 l1_ssim50_grad100 l1_ssim50_gan0.1" training/pix2pix/scripts/compare_losses.sh
#   STYLE=all VARIANTS=l1_ssim50 training/pix2pix/scripts/compare_losses.sh   # one generator for all styles
#   INIT_ONNX=models/manifest.json:simple_surf-512 STYLE=simple_surf VARIANTS="l1_ssim50 l1_ssim50_rare10" \
#       training/pix2pix/scripts/compare_losses.sh   # fine-tunes of the shipped generator
#   TRAIN_ARGS="--lr 1e-4" ...                      # train.py options common to every variant
#
# Results: $OUT/<variant>/eval/report.json and contact_sheet.png (a multi-style
# STYLE: eval-<style>/ for each), and the table $OUT/summary.md (also printed).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/.." && pwd)"  # training/pix2pix
py="$top/.venv/bin/python"
STYLE="${STYLE:-chalk}"
SIZE="${SIZE:-256}"
STEPS="${STEPS:-3000}"
VIEWS="${VIEWS:-300}"
THREADS="${THREADS:-0}"
DEVICE="${DEVICE:-cpu}"
VARIANTS="${VARIANTS:-l1 l1_ssim50 l1_gan}"
TRAIN_ARGS="${TRAIN_ARGS:-}"
INIT_ONNX="${INIT_ONNX:-}"  # MANIFEST:ID[,ID...]: every variant starts from these shipped weights (train.py --init-from-onnx)
[ -x "$py" ] || { echo "error: run $here/setup.sh first" >&2; exit 1; }
# shellcheck source=styles.sh
source "$here/styles.sh"
read_styles "$STYLE"
# Named as train_style.sh names runs (styles in canonical order); fine-tunes go to a
# folder of their own, so they never resume (or report) a from-scratch run.
OUT="${OUT:-$HOME/.cache/prot2prot/compare/$(run_name "$STYLE")-$SIZE-$STEPS${INIT_ONNX:+-from-onnx}}"
eval_dir() { if [ -n "$multi" ]; then echo "$1/eval-$2"; else echo "$1/eval"; fi; }

# The variants: train.py loss options; the rest is train.py's defaults (jitter 286/256 unless
# nojitter, unlike train_style.sh since round 4), plus TRAIN_ARGS.
# A variant is terms joined by "_", each a loss and its weight: l1 (always on),
# ssimN (1 - SSIM), gradN (gradient difference), rareN (L1 of rare elements'
# pixels weighted 1 + N), ganN (PatchGAN; "gan" alone is the paper's weight 1),
# nodrop (no dropout in the generator's inner decoder blocks: the trained
# network is then the served one) and nojitter (no resize-and-crop jitter: the
# targets keep the teacher's pixels), near (sketches of version p2p-near-1, depth
# from the nearest atom surface, redrawn from each view's scene.json) and surface
# (version p2p-surface-1: the visible sphere surfaces, depth-tested per pixel),
# surface2 (p2p-surface-2: surface's blue on a square-root depth scale), surface3
# (p2p-surface-3: surface2 with a line where two spheres intersect), innerN
# (the U-Net's levels at 1/16 of the size and below N·ngf wide; pix2pix: 8),
# lowres (--upsample lowres: the decoder convolves before upsampling) and ngfN
# (the U-Net's width: N channels at full size, multiples of N below; 32 here,
# pix2pix 64), e.g.
# l1_ssim50_grad100, l1_ssim50_gan0.1, l1_ssim50_rare10, l1_ssim50_nodrop,
# l1_ssim50_nojitter, l1_ssim50_nojitter_near, l1_ssim50_nojitter_surface2_inner16,
# l1_ssim50_nojitter_surface2_lowres_ngf48.
args_of() {
    local gan=0 term args=""
    IFS=_ read -ra terms <<<"$1"
    [ "${terms[0]}" = l1 ] || { echo "error: variant $1 must start with l1" >&2; return 1; }
    for term in "${terms[@]:1}"; do
        case "$term" in
            ssim[0-9]*) args+=" --lambda-ssim ${term#ssim}" ;;
            grad[0-9]*) args+=" --lambda-grad ${term#grad}" ;;
            rare[0-9]*) args+=" --lambda-rare ${term#rare}" ;;
            nodrop) args+=" --no-dropout" ;;
            nojitter) args+=" --jitter 1" ;;
            near) args+=" --sketch-version p2p-near-1" ;;
            surface) args+=" --sketch-version p2p-surface-1" ;;
            surface2) args+=" --sketch-version p2p-surface-2" ;;
            surface3) args+=" --sketch-version p2p-surface-3" ;;
            inner[0-9]*) args+=" --inner-mult ${term#inner}" ;;
            lowres) args+=" --upsample lowres" ;;
            ngf[0-9]*) args+=" --ngf ${term#ngf}" ;;
            gan) gan=1 ;;
            gan[0-9]*) gan="${term#gan}" ;;
            *) echo "error: unknown term $term in variant $1 (ssimN, gradN, rareN, gan, ganN, nodrop, nojitter, near, surface, surface2, surface3, innerN, lowres, ngfN)" >&2; return 1 ;;
        esac
    done
    echo "--lambda-gan $gan$args"
}

mkdir -p "$OUT"
for v in $VARIANTS; do
    args=$(args_of "$v")
    dir="$OUT/$v"
    if ! grep -q '"type": "done"' "$dir/log.jsonl" 2>/dev/null; then
        start=()
        if compgen -G "$dir/checkpoints/ckpt-*.pt" >/dev/null; then start=(--resume)
        elif [ -n "$INIT_ONNX" ]; then start=(--init-from-onnx "$INIT_ONNX"); fi
        echo "== $v: $STEPS steps at $SIZE² ($args)"
        # shellcheck disable=SC2086
        "$py" "$top/train.py" --style "$STYLE" --size "$SIZE" --steps "$STEPS" --max-views "$VIEWS" --bf16 \
            --device "$DEVICE" --threads "$THREADS" --run-dir "$dir" --val-every 1000000 $args $TRAIN_ARGS "${start[@]}"
    fi
    template="$([ -n "$multi" ] && echo '{style}' || echo "$STYLE")-$SIZE-$v"
    for st in $styles; do
        [ -f "$(eval_dir "$dir" "$st")/report.json" ] && continue
        if ! grep -q "\"id\": \"${template/\{style\}/$st}\"" "$OUT/models/manifest.json" 2>/dev/null; then
            "$py" "$top/export.py" --checkpoint "$dir" --manifest "$OUT/models/manifest.json" --id "$template" \
                --sizes "$SIZE"
        fi
        "$py" "$top/evaluate.py" --manifest "$OUT/models/manifest.json" --id "${template/\{style\}/$st}" \
            --size "$SIZE" --source-size 512 --timing-sizes "" --out-dir "$(eval_dir "$dir" "$st")"
    done
done

"$py" - "$OUT" "$multi" "$styles" $VARIANTS <<'EOF' | tee "$OUT/summary.md"
import json, sys
from pathlib import Path
out, multi, styles, variants = Path(sys.argv[1]), sys.argv[2], sys.argv[3].split(), sys.argv[4:]
print("| variant | style | CPU s/step | SSIM | close | mid | far | PSNR dB | sharpness | checkerboard | "
      "colour error C/N/O/S/P |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
for v in variants:
    log = [json.loads(l) for l in (out / v / "log.jsonl").read_text().splitlines()]
    steps = [r for r in log if r.get("type") == "train"]
    sps = sum(r["cpu_s_per_step"] for r in steps) / max(1, len(steps))
    for st in styles:
        q = json.loads((out / v / (f"eval-{st}" if multi else "eval") / "report.json").read_text())["quality"]
        d = q["by_distance"]
        err = q.get("element_colour_error", {})
        cols = "/".join(str(err.get(g, {}).get("mean", "-")) for g in ("C", "N", "O", "S", "P"))
        print(f"| {v} | {st} | {sps:.3f} | {q['ssim']:.4f} | {d['close'].get('ssim', float('nan')):.4f} | "
              f"{d['mid'].get('ssim', float('nan')):.4f} | {d['far'].get('ssim', float('nan')):.4f} | "
              f"{q['psnr_db']:.2f} | {q.get('sharpness_ratio')} | {q.get('checkerboard_ratio')} | {cols} |")
EOF
