#!/usr/bin/env bash
# Re-run the exact training chains of the shipped models (README.md, "Shipped
# models"), from the dataset of `make dataset`, then export them into models/:
#
# simple_surf-512, chalk-512: round 8, one generator for the two styles on sketch
#   version p2p-surface-4, fine-tuned in three steps from round 4 (p2p-surface-1;
#   train_style.sh's defaults: L1 + 50·SSIM, no jitter; --lambda-rare 10):
#   round 4, 256²: 12000 steps; train views 0-784 to step 9000 and 0-792 to step
#         9150 on one thread, then 0-797 on two threads (the dataset grew during
#         the run, so the stage runs in the segments it ran in);
#   round 4, 512²: 3000 steps from those weights, + PatchGAN λ 0.1, views 0-799,
#         two threads; exported (its fp16 weights are what round 6f starts from);
#   round 6f: 1500 512² steps from round 4's exported graphs onto p2p-surface-4,
#         PatchGAN λ 0.3 (a fresh D), LR 1e-4, views 0-215;
#   round 7a: 4000 512² steps from round 6f, L1 + SSIM only, LR 1e-4, views 0-417;
#   round 8: 2500 512² steps from round 7a, the same loss and LR, views 0-468 and
#         600-860 (the first views of the grown corpus: make_dataset.py --first 600).
# chalk_shadow-512: chalk-512's graph plus the computed floor shadow (src/floor.rs):
#   export_style.sh writes that entry with each export of chalk-512 (floor_entry.py).
# Each export writes its own manifest entries (two graphs on all-512.weights).
# Resumable like train_style.sh (rerun after an interruption). Runs go under
# $ROOT (default ~/.cache/prot2prot/repro); models/ is overwritten only by the
# exports (MODELS= to write elsewhere). Weights match the shipped ones to float
# rounding, not bitwise, unless the thread counts and the CPU match.
#
#   training/pix2pix/scripts/reproduce_shipped.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="${ROOT:-$HOME/.cache/prot2prot/repro}"

r4=(simple_surf,chalk --sketch-version p2p-surface-1 --lambda-rare 10)
RUNS="$ROOT/runs-r4" STAGES=256 THREADS=1 "$here/train_style.sh" "${r4[@]}" --views 0-784 --max-steps 9000
RUNS="$ROOT/runs-r4" STAGES=256 THREADS=1 "$here/train_style.sh" "${r4[@]}" --views 0-792 --max-steps 9150
RUNS="$ROOT/runs-r4" STAGES=256 THREADS=2 "$here/train_style.sh" "${r4[@]}" --views 0-797
RUNS="$ROOT/runs-r4" STAGES=512 THREADS=2 "$here/train_style.sh" "${r4[@]}" --views 0-799
RUNS="$ROOT/runs-r4" "$here/export_style.sh" simple_surf,chalk
r7=(simple_surf,chalk --sketch-version p2p-surface-4 --lambda-rare 10 --lr 1e-4)
models="${MODELS:-$(cd "$here/../../.." && pwd)/models}"  # where export_style.sh wrote round 4
INIT_ONNX="$models/manifest.json:simple_surf-512,chalk-512" RUNS="$ROOT/runs-r6f" STEPS_512=1500 THREADS=2 \
    LAMBDA_GAN_512=0.3 "$here/train_style.sh" "${r7[@]}" --views 0-215 --val-every 500
RUNS="$ROOT/runs-r7a" INIT_RUNS="$ROOT/runs-r6f" STAGES=512 STEPS_512=4000 THREADS=2 LAMBDA_GAN_512=0 \
    "$here/train_style.sh" "${r7[@]}" --views 0-417 --val-every 1000
RUNS="$ROOT/runs-r8" INIT_RUNS="$ROOT/runs-r7a" STAGES=512 STEPS_512=2500 THREADS=2 LAMBDA_GAN_512=0 \
    "$here/train_style.sh" "${r7[@]}" --views 0-468,600-860 --val-every 1000
RUNS="$ROOT/runs-r8" "$here/export_style.sh" simple_surf,chalk

