#!/usr/bin/env bash
# Re-run the exact training chain of one shipped style's models (README.md,
# "Shipped models"), from the dataset of `make dataset`, then export them:
#   round 1: 256² 4000 steps, then 512² 1200 steps from those weights, on the
#            first 182 train views (the split was still being rendered);
#   round 2: 512² continued on all 600 train views at lr 1e-4 (1800 steps for
#            simple_surf, 1500 for chalk and chalk_shadow).
# <style>-512 ships from round 2 (it also serves 256², downscaled). Resumable like
# train_style.sh (rerun after an interruption). Runs go under $ROOT (default
# ~/.cache/prot2prot/repro); models/ is overwritten only by the final export
# (MODELS= to write elsewhere). Weights match the shipped ones to float
# rounding, not bitwise, unless THREADS (1 in round 1, 2 in round 2) and the CPU match.
#
#   training/pix2pix/scripts/reproduce_shipped.sh chalk
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
style="${1:?usage: reproduce_shipped.sh STYLE (simple_surf, chalk or chalk_shadow)}"
ROOT="${ROOT:-$HOME/.cache/prot2prot/repro}"
export LAMBDA_SSIM=0 LAMBDA_GAN_512=0  # the shipped models were trained on L1 alone
case "$style" in
    simple_surf) steps2=1800 ;;
    chalk|chalk_shadow) steps2=1500 ;;
    *) echo "error: unknown style '$style' (simple_surf, chalk or chalk_shadow)" >&2; exit 2 ;;
esac
RUNS="$ROOT/runs" STEPS_256=4000 STEPS_512=1200 THREADS="${THREADS:-1}" \
    "$here/train_style.sh" "$style" --max-views 182 --val-every 500 --ckpt-every 250
RUNS="$ROOT/runs-v2" INIT_RUNS="$ROOT/runs" STAGES=512 STEPS_512="$steps2" THREADS="${THREADS:-2}" \
    "$here/train_style.sh" "$style" --lr 1e-4 --val-every 300 --ckpt-every 150
RUNS="$ROOT/runs-v2" "$here/export_style.sh" "$style"
