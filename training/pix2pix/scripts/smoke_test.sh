#!/usr/bin/env bash
# End-to-end smoke test of training/pix2pix on a tiny dataset built from
# training/samples (never a product model): train, interrupt + resume (checked
# bit-identical to an uninterrupted run), export, Rust `verify` and `render`,
# evaluate, a generator for all styles (a graph per style, the weights shared), a fine-tune's
# warmed-up Laplacian-input D, a head tuned on its frozen trunk, and step timings. Everything
# goes under $SMOKE (default /tmp/p2p-smoke); nothing is written to models/. Takes ~10 min on
# 2 busy cores.
#
#   training/pix2pix/scripts/smoke_test.sh            # all
#   STEPS=30 TIMING_REPS=6 training/pix2pix/scripts/smoke_test.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/.." && pwd)"  # training/pix2pix
repo="$(cd "$top/../.." && pwd)"
py="$top/.venv/bin/python"
bin="$repo/target/release/prot2prot"
S="${SMOKE:-/tmp/p2p-smoke}"
STEPS="${STEPS:-30}"
TIMING_REPS="${TIMING_REPS:-6}"
export ORT_DYLIB_PATH="${ORT_DYLIB_PATH:-$repo/.venv/lib/python3.11/site-packages/onnxruntime/capi/libonnxruntime.so.1.31.1}"
[ -x "$py" ] || { echo "error: run $here/setup.sh first" >&2; exit 1; }
[ -x "$bin" ] || { echo "error: $bin missing (cargo build --release)" >&2; exit 1; }
rm -rf "$S"; mkdir -p "$S"
common=(--data-dir "$S/data" --cache-dir "$S/cache")
run() { nice -n 10 "$py" "$top/$1" "${@:2}"; }

echo "== data"
run make_smoke_data.py --out "$S/data"

echo "== train $STEPS steps at 256 (bf16)"
run train.py --style chalk --size 256 "${common[@]}" --run-dir "$S/runs/chalk-256" --bf16 \
    --max-steps "$STEPS" --log-every 5 --val-every 15 --ckpt-every 10 2>"$S/train.stderr"
tail -n 3 "$S/runs/chalk-256/train.log"

echo "== interrupt (SIGTERM) and resume == uninterrupted"
run train.py --style chalk --size 256 "${common[@]}" --run-dir "$S/runs/straight" --bf16 --max-steps 12 \
    --log-every 4 --val-every 1000 2>/dev/null
# Not through run(): $! must be the trainer itself (nice execs it), not a subshell.
nice -n 10 "$py" "$top/train.py" --style chalk --size 256 "${common[@]}" --run-dir "$S/runs/interrupted" --bf16 \
    --max-steps 12 --log-every 1 --val-every 1000 2>/dev/null &
pid=$!
# Stop it once it has logged a few steps.
until [ -f "$S/runs/interrupted/log.jsonl" ] && [ "$(grep -c '"type": "train"' "$S/runs/interrupted/log.jsonl")" -ge 4 ]; do sleep 0.5; done
kill -TERM "$pid"
rc=0; wait "$pid" || rc=$?
echo "interrupted run exited with $rc (143 = SIGTERM): $(grep SIGTERM "$S/runs/interrupted/train.log" | tail -1 | cut -d' ' -f4-)"
[ "$rc" = 143 ] || { echo "error: expected exit 143" >&2; exit 1; }
run train.py --style chalk --size 256 "${common[@]}" --run-dir "$S/runs/interrupted" --bf16 --max-steps 12 \
    --log-every 4 --val-every 1000 --resume 2>/dev/null
run compare_checkpoints.py "$S/runs/straight" "$S/runs/interrupted"

echo "== warm start (continuation run) and the quality curve over the chain"
run train.py --style chalk --size 256 "${common[@]}" --run-dir "$S/runs-v2/chalk-256" --bf16 --max-steps 6 \
    --log-every 3 --val-every 6 --init-from "$S/runs/chalk-256" 2>/dev/null
run curve.py chalk --runs "$S/runs-v2" --size 256 | tee "$S/curve.md"
grep -q '^| runs/chalk-256 | 30 |' "$S/curve.md" && grep -q '^| runs-v2/chalk-256 | 36 |' "$S/curve.md" \
    || { echo "error: curve.py did not follow the warm-start chain" >&2; exit 1; }

echo "== export"
run export.py --checkpoint "$S/runs/chalk-256" --manifest "$S/models/manifest.json" --fp16-weights 2>/dev/null

echo "== Rust CLI"
"$bin" verify --models "$S/models"
"$bin" render "$repo/../shared/structures/examples/5iy4.pdb" --models "$S/models" --style chalk --size 256 \
    --viewport '{"fit":true}' --out "$S/5iy4-chalk-256.png"

echo "== one generator for all styles: train, export (a graph per style, one weights file), Rust CLI"
run train.py --style all --size 256 "${common[@]}" --run-dir "$S/runs/all-256" --bf16 --max-steps 10 \
    --log-every 5 --val-every 10 --lambda-ssim 50 2>/dev/null
run export.py --checkpoint "$S/runs/all-256" --manifest "$S/models-all/manifest.json" --id "{style}-256-all" \
    --fp16-weights 2>/dev/null
"$bin" verify --models "$S/models-all"
for st in simple_surf chalk chalk_shadow; do
    "$bin" render "$repo/../shared/structures/examples/5iy4.pdb" --models "$S/models-all" --style "$st" --size 256 \
        --viewport '{"fit":true}' --out "$S/5iy4-$st-256-all.png"
done
run evaluate.py --manifest "$S/models-all/manifest.json" --id chalk_shadow-256-all "${common[@]}" \
    --out-dir "$S/eval-all" --timing-sizes "" 2>/dev/null

echo "== a new run from the exported models alone (--init-from-onnx; it checks their golden outputs), its fresh"
echo "   Laplacian-input D warmed up first (--d-highpass, --d-warmup)"
run train.py --style all --size 256 "${common[@]}" --run-dir "$S/runs/all-from-onnx" --bf16 --max-steps 2 \
    --d-highpass 10 --d-warmup 3 \
    --init-from-onnx "$S/models-all/manifest.json:simple_surf-256-all,chalk-256-all,chalk_shadow-256-all" 2>/dev/null
grep -q '"step": 10' "$S/runs/all-from-onnx/init_from.json"
grep -q '"type": "d_warmup", "steps": 3,' "$S/runs/all-from-onnx/log.jsonl" \
    || { echo "error: no D warm-up record in all-from-onnx/log.jsonl" >&2; exit 1; }

echo "== one style's head tuned on the frozen trunk (--tune-heads, with --lambda-rare): only its graph changes"
rm -rf "$S/models-tuned"; cp -r "$S/models-all" "$S/models-tuned"
run train.py --style all --size 256 "${common[@]}" --run-dir "$S/runs/all-heads" --bf16 --max-steps 3 \
    --lambda-ssim 50 --lambda-gan 0 --lambda-rare 10 --tune-heads chalk_shadow \
    --init-from-onnx "$S/models-tuned/manifest.json:simple_surf-256-all,chalk-256-all,chalk_shadow-256-all" 2>/dev/null
run export.py --checkpoint "$S/runs/all-heads" --manifest "$S/models-tuned/manifest.json" --id "{style}-256-all" \
    --fp16-weights 2>/dev/null
for f in all-256-all.weights all-256-all.golden-in.png simple_surf-256-all.onnx chalk-256-all.golden-out.npy; do
    cmp "$S/models-all/$f" "$S/models-tuned/$f"
done
if cmp -s "$S/models-all/chalk_shadow-256-all.onnx" "$S/models-tuned/chalk_shadow-256-all.onnx"; then
    echo "error: the tuned head's graph did not change" >&2; exit 1
fi
"$bin" verify --models "$S/models-tuned"

echo "== evaluate"
run evaluate.py --manifest "$S/models/manifest.json" --id chalk-256 "${common[@]}" --out-dir "$S/eval" \
    --write-quality 2>/dev/null
"$bin" verify --models "$S/models"  # the quality update keeps the entry loadable

echo "== crops (teacher | a per-style model | the shared one)"
run crops.py --style chalk --manifests "$S/models/manifest.json,$S/models-all/manifest.json" --size 256 \
    --source-size 512 --crop 64 --view 000000:96:96 --data-dir "$S/data" --out "$S/crops.png"
"$py" -c "from PIL import Image; import sys; w, h = Image.open(sys.argv[1]).size; assert (w, h) == (384, 128), (w, h)" \
    "$S/crops.png"

echo "== step timings"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
run bench_steps.py --sizes 256,512 --reps "$TIMING_REPS"
echo "smoke test passed; outputs under $S"
