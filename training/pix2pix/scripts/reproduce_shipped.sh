#!/usr/bin/env bash
# Re-run the exact training chains of the shipped models (README.md, "Shipped
# models"), from the dataset of `make dataset`, then export them into models/:
#
# simple_surf-512, chalk-512: round 3, one generator for the three styles
#   (train_style.sh's defaults for STYLE=all, with the jitter and the view lists pinned):
#   256²: 18000 steps, L1 + 50·SSIM, train views 0-618,620-848 (view 619 was
#         rendered later than the views after it), one thread;
#   512²: 4500 steps from those weights, L1 + 50·SSIM + PatchGAN λ 0.1, views
#         0-618,620-1089, two threads.
# chalk_shadow-512: round 2, its own generator, L1 only (the shared generator's
#   chalk_shadow output drew a phantom shadow in the background, so it did not ship):
#   round 1: 256² 4000 steps, then 512² 1200 steps, on the first 182 train views;
#   round 2: 512² 1500 steps more on the first 600 train views at lr 1e-4.
# The chalk_shadow export comes last, so its entry replaces the shared file's.
# Resumable like train_style.sh (rerun after an interruption). Runs go under
# $ROOT (default ~/.cache/prot2prot/repro); models/ is overwritten only by the
# exports (MODELS= to write elsewhere). Weights match the shipped ones to float
# rounding, not bitwise, unless the thread counts and the CPU match.
#
#   training/pix2pix/scripts/reproduce_shipped.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="${ROOT:-$HOME/.cache/prot2prot/repro}"

export JITTER=1.1171875  # the shipped models were trained with pix2pix's jitter (286/256)
RUNS="$ROOT/runs" STAGES=256 THREADS=1 "$here/train_style.sh" all --views 0-618,620-848
RUNS="$ROOT/runs" STAGES=512 THREADS=2 "$here/train_style.sh" all --views 0-618,620-1089
RUNS="$ROOT/runs" "$here/export_style.sh" all

export LAMBDA_SSIM=0 LAMBDA_GAN_512=0  # round 2 was trained on L1 alone
RUNS="$ROOT/runs" STEPS_256=4000 STEPS_512=1200 THREADS=1 \
    "$here/train_style.sh" chalk_shadow --max-views 182 --val-every 500 --ckpt-every 250
RUNS="$ROOT/runs-v2" INIT_RUNS="$ROOT/runs" STAGES=512 STEPS_512=1500 THREADS=2 \
    "$here/train_style.sh" chalk_shadow --lr 1e-4 --max-views 600 --val-every 300 --ckpt-every 150
RUNS="$ROOT/runs-v2" "$here/export_style.sh" chalk_shadow
