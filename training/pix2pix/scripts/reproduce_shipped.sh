#!/usr/bin/env bash
# Re-run the exact training chains of the shipped models (README.md, "Shipped
# models"), from the dataset of `make dataset`, then export them into models/:
#
# simple_surf-512, chalk-512: round 4, one generator for the two styles on sketch
#   version p2p-surface-1 (train_style.sh's defaults: L1 + 50·SSIM, no jitter;
#   --lambda-rare 10). The dataset grew during the run, so the 256² stage runs in
#   the segments it ran in:
#   256²: 12000 steps; train views 0-784 to step 9000 and 0-792 to step 9150 on
#         one thread, then 0-797 on two threads;
#   512²: 3000 steps from those weights, + PatchGAN λ 0.1, views 0-799, two threads.
# chalk_shadow-512: chalk-512's graph plus the computed floor shadow (src/floor.rs):
#   export_style.sh writes that entry with round 4's export (floor_entry.py).
# Each export writes its own manifest entries (round 4: two graphs on all-512.weights).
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

