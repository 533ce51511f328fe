#!/usr/bin/env bash
# Train one style's generator with the two-stage curriculum, resumably:
#   stage 1: whole views downscaled to 256² (4x cheaper steps: shapes, shading, fog)
#   stage 2: 512², warm-started from stage 1 (the nets are fully convolutional)
# Rerun the same command after an interruption: a finished stage is skipped, an
# unfinished one (also one stopped by --max-steps) resumes from its latest checkpoint.
#
#   training/pix2pix/scripts/train_style.sh chalk
#   STEPS_256=6000 STEPS_512=1500 THREADS=1 training/pix2pix/scripts/train_style.sh chalk_shadow
#   DEVICE=cuda training/pix2pix/scripts/train_style.sh simple_surf     # same script on a GPU
#   RUNS=~/.cache/prot2prot/runs-v2 INIT_RUNS=~/.cache/prot2prot/runs STEPS_256=1000 STEPS_512=1200 \
#       training/pix2pix/scripts/train_style.sh chalk --lr 1e-4    # continue earlier runs (e.g. on a grown dataset)
#
# INIT_RUNS: each stage warm-starts from $INIT_RUNS/<style>-<size> instead of
# stage 2 from stage 1; the manifest's provenance keeps the whole chain.
# INIT_ONNX=MANIFEST:ID[,ID...]: fine-tune shipped generators instead (train.py
# --init-from-onnx, an entry per style in canonical order: simple_surf, chalk,
# chalk_shadow); only the 512² stage runs, and RUNS defaults to
# ~/.cache/prot2prot/runs-from-onnx (never a from-scratch run's folder), e.g.
#   INIT_ONNX=models/manifest.json:simple_surf-512,chalk-512 training/pix2pix/scripts/train_style.sh simple_surf,chalk
# Run folders are <styles>-<size>: chalk-512, all-512, simple_surf+chalk-512.
# A run started before JITTER existed resumes only with JITTER=1.1171875 (its jitter).
# STAGES="512" runs only that stage (default "256 512"; "512" with INIT_ONNX).
# D_WARMUP_512=N: N discriminator-only steps before the 512² stage starts (train.py --d-warmup;
# the 256² stage has no GAN, so it cannot take the option), e.g. for a fine-tune with a fresh D.
#
# Defaults: L1 + 50 x (1 - SSIM) (LAMBDA_SSIM; it beat L1 alone and L1 + PatchGAN at
# equal steps, README.md "Loss comparison"), no GAN at 256² and a weak one (LAMBDA_GAN_512 0.1) at 512²
# (sharper at equal SSIM, README.md "Loss comparison"), bf16 autocast,
# batch 1, no resize-and-crop jitter (JITTER 1: the targets keep the teacher's pixels; README.md
# "Jitter"). The shipped models were trained with pix2pix's jitter (286/256) and round 2 on L1
# only: reproduce_shipped.sh sets JITTER=1.1171875, and LAMBDA_SSIM=0 LAMBDA_GAN_512=0 for round 2.
# STYLE "all" trains one generator for the three styles (an output per style),
# with 3x the steps (18000 + 4500).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/.." && pwd)"  # training/pix2pix
py="$top/.venv/bin/python"
style="${1:?usage: train_style.sh STYLE [train.py options for both stages]}"
shift
extra=("$@")  # e.g. --data-dir DIR --lambda-gan 1
INIT_ONNX="${INIT_ONNX:-}"
RUNS="${RUNS:-$HOME/.cache/prot2prot/runs${INIT_ONNX:+-from-onnx}}"
THREADS="${THREADS:-0}"
DEVICE="${DEVICE:-cpu}"
INIT_RUNS="${INIT_RUNS:-}"
[ -z "$INIT_RUNS" ] || [ -z "$INIT_ONNX" ] || { echo "error: set INIT_RUNS or INIT_ONNX, not both" >&2; exit 1; }
STAGES="${STAGES:-$([ -n "$INIT_ONNX" ] && echo 512 || echo "256 512")}"
LAMBDA_SSIM="${LAMBDA_SSIM:-50}"
LAMBDA_GAN_512="${LAMBDA_GAN_512:-0.1}"  # a weak PatchGAN in the last stage only (0 = none)
D_WARMUP_512="${D_WARMUP_512:-0}"
JITTER="${JITTER:-1}"  # train.py --jitter: resize factor before the random crop (1 = off)
[ -x "$py" ] || { echo "error: run $here/setup.sh first" >&2; exit 1; }
# shellcheck source=styles.sh
source "$here/styles.sh"
read_styles "$style"
name=$(run_name "$style")
# Steps per style learnt: a shared generator gets the steps of one run per style
# (README.md "One generator for all styles": twice as many already beat them).
n_styles=$(wc -w <<<"$styles")
STEPS_256="${STEPS_256:-$((6000 * n_styles))}"
STEPS_512="${STEPS_512:-$((1500 * n_styles))}"

stage() {
    local size="$1" steps="$2"; shift 2
    local dir="$RUNS/$name-$size"
    [[ " $STAGES " == *" $size "* ]] || return 0
    # Finished means done at its planned steps: a --max-steps stop resumes.
    if grep -q "\"type\": \"done\", \"step\": $steps," "$dir/log.jsonl" 2>/dev/null; then
        echo "== $style $size²: finished earlier ($dir)"
        return
    fi
    local start=("$@")
    if compgen -G "$dir/checkpoints/ckpt-*.pt" >/dev/null; then start=(--resume); fi
    echo "== $style $size²: $steps steps -> $dir"
    local gan=0 warmup=0
    [ "$size" = 512 ] && gan="$LAMBDA_GAN_512" && warmup="$D_WARMUP_512"
    "$py" "$top/train.py" --style "$style" --size "$size" --steps "$steps" --bf16 --lambda-gan "$gan" --d-warmup "$warmup" --lambda-ssim "$LAMBDA_SSIM" --jitter "$JITTER" --device "$DEVICE" \
        --threads "$THREADS" --run-dir "$dir" "${start[@]}" "${extra[@]}"
}

if [ -n "$INIT_ONNX" ]; then
    [ "$STAGES" = 512 ] || { echo "error: INIT_ONNX fine-tunes the 512² stage only (STAGES=512)" >&2; exit 1; }
    stage 512 "$STEPS_512" --init-from-onnx "$INIT_ONNX"
elif [ -n "$INIT_RUNS" ]; then
    stage 256 "$STEPS_256" --init-from "$INIT_RUNS/$name-256"
    stage 512 "$STEPS_512" --init-from "$INIT_RUNS/$name-512"
else
    stage 256 "$STEPS_256"
    stage 512 "$STEPS_512" --init-from "$RUNS/$name-256"
fi
echo "== $style trained: export with RUNS=$RUNS training/pix2pix/scripts/export_style.sh $style"
