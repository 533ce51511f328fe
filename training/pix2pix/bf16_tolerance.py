#!/usr/bin/env python3
"""Measure a model's bf16 reference-check tolerance and record it in the manifest.

The Rust loader serves a model in bf16 (ONNX Runtime's OpenVINO plugin EP)
only if the manifest records a bf16 tolerance for it and the golden input,
run in bf16, stays within it of the f32 golden output; how the tolerance is
set: p2p/bf16.py. export.py measures it for every new model; for models
already shipped:

    .venv/bin/python training/pix2pix/bf16_tolerance.py --models models
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from p2p.bf16 import measure
from p2p.sessions import BackendUnavailable


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", type=Path, required=True, help="folder with manifest.json")
    a = ap.parse_args(argv)
    path = a.models / "manifest.json"
    manifest = json.loads(path.read_text())
    for m in manifest["models"]:
        g = m["golden"]
        try:
            t = measure(a.models / m["file"], a.models / g["input"], a.models / g["output"], m.get("output", "render"))
        except BackendUnavailable as e:
            sys.exit(f"error: {e}; run this on a CPU with AMX or AVX512-BF16")
        measured = t.pop("measured")
        g["bf16"] = t
        print(f"{m['id']}: bf16 max |diff| {measured['max_abs']:.4f}, mean {measured['mean_abs'] * 127.5:.3f} grey "
              f"levels ({measured['engine']}) -> tolerance max {t['max_abs']}, mean {t['mean_abs']}")
    path.write_text(json.dumps(manifest, indent=2, ensure_ascii=False) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
