#!/usr/bin/env python3
"""What the OpenVINO plugin leaves on the table where it skips the CPU (AMD):
median latency of a shipped generator on ONNX Runtime's CPU EP (what the
service runs there) against the OpenVINO runtime used on its own (the
`openvino` package pinned to the plugin's bundled release) in f32 and bf16.

Input: the model's golden sketch scaled (nearest) to each size; the max |diff|
column is against the CPU EP's output (tensor units, 1/127.5 = one grey level).

    training/pix2pix/.venv/bin/python training/pix2pix/ov_runtime_speed.py \\
        [--manifest models/manifest.json --id simple_surf-512 --sizes 512,1024 --runs 7 --threads 2]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
from PIL import Image

from p2p import cpuinfo
from p2p.bf16 import image_tensor
from p2p.sessions import make_session


def median_ms(run, runs: int) -> float:
    run()  # warm-up: first-run allocations and kernel selection
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return 1000 * statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--manifest", type=Path, default=Path("models/manifest.json"))
    ap.add_argument("--id", default="simple_surf-512")
    ap.add_argument("--sizes", default="512,1024")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()

    import openvino as ov

    entry = next((m for m in json.loads(args.manifest.read_text())["models"] if m["id"] == args.id), None)
    if entry is None:
        raise SystemExit(f"{args.manifest}: no model with id {args.id!r}")
    root = args.manifest.parent
    model, output = root / entry["file"], entry["output"]
    golden = Image.open(root / entry["golden"]["input"])

    core = ov.Core()
    print(f"{cpuinfo.vendor()} CPU ({core.get_property('CPU', 'FULL_DEVICE_NAME')}), {args.threads} threads, "
          f"OpenVINO {ov.__version__}; {args.id}, medians of {args.runs}")
    print("| size | CPU EP f32 | OpenVINO alone f32 | OpenVINO alone bf16 | bf16 vs CPU EP | bf16 max |diff| |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    cpu = make_session(model, "cpu", threads=args.threads)
    for size in (int(s) for s in args.sizes.split(",")):
        x = image_tensor(golden.resize((size, size), Image.NEAREST))
        ref = cpu.run([output], {entry["input"]: x})[0]
        row = {"cpu": median_ms(lambda: cpu.run([output], {entry["input"]: x}), args.runs)}
        graph = core.read_model(str(model))
        graph.reshape({entry["input"]: [1, 3, size, size]})
        diff = None  # bf16 against the CPU EP; stays None where this CPU computes no bf16
        for prec in ("f32", "bf16"):
            compiled = core.compile_model(graph, "CPU", {"INFERENCE_PRECISION_HINT": prec,
                                                         "INFERENCE_NUM_THREADS": args.threads,
                                                         "PERFORMANCE_HINT": "LATENCY"})
            if prec == "bf16" and compiled.get_property("INFERENCE_PRECISION_HINT") != ov.Type.bf16:
                row[prec] = None  # the plugin would not run bf16 here either
                continue
            request = compiled.create_infer_request()
            if prec == "bf16":
                diff = float(np.abs(request.infer({0: x})[compiled.output(output)] - ref).max())
            row[prec] = median_ms(lambda: request.infer({0: x}), args.runs)
        cells = [f"{row['cpu']:.0f} ms", f"{row['f32']:.0f} ms"]
        cells += ([f"{row['bf16']:.0f} ms", f"{row['cpu'] / row['bf16']:.1f}×", f"{diff:.3f}"]
                  if row["bf16"] else ["no bf16 on this CPU", "–", "–"])
        print(f"| {size}² | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
