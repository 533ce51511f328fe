#!/usr/bin/env python3
"""Measure a model's bf16 reference-check tolerance and record it in the manifest.

The Rust loader serves a model in bf16 (ONNX Runtime's OpenVINO plugin EP)
only if the manifest records a bf16 tolerance for it and the golden input,
run in bf16, stays within it of the f32 golden output. This measures the
bf16 output on the golden input with the same plugin and precision and sets

    max_abs  = max(MIN_MAX_ABS, MARGIN x measured max |diff|)   (tensor units)
    mean_abs = one grey level (1/127.5), the quality bound; refused if exceeded

export.py calls `measure` for every new model; for models already shipped:

    .venv/bin/python training/pix2pix/bf16_tolerance.py --models models
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from sessions import make_session

GREY_LEVEL = 1 / 127.5
MEAN_ABS = GREY_LEVEL
MIN_MAX_ABS = 0.05  # AMX and AVX512-BF16 kernels round differently: room for both
MARGIN = 2.0


def to_tensor(png: Path) -> np.ndarray:
    img = np.asarray(Image.open(png).convert("RGB"), dtype=np.float32)
    return (img / np.float32(127.5) - np.float32(1.0)).transpose(2, 0, 1)[None].copy()


def measure(model: Path, golden_in: Path, golden_out: Path) -> dict:
    """The bf16 tolerance entry for the manifest (with what was measured)."""
    y = make_session(model, "openvino-bf16").run(["render"], {"sketch": to_tensor(golden_in)})[0]
    d = np.abs(y - np.load(golden_out))
    max_d, mean_d = float(d.max()), float(d.mean())
    if mean_d > MEAN_ABS:
        raise ValueError(f"{model.name}: bf16 mean |diff| {mean_d:.4f} exceeds one grey level ({MEAN_ABS:.4f})")
    return {"max_abs": round(max(MIN_MAX_ABS, MARGIN * max_d), 4), "mean_abs": round(MEAN_ABS, 5),
            "measured": {"max_abs": round(max_d, 5), "mean_abs": round(mean_d, 6)}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", type=Path, required=True, help="folder with manifest.json")
    a = ap.parse_args(argv)
    path = a.models / "manifest.json"
    manifest = json.loads(path.read_text())
    for m in manifest["models"]:
        g = m["golden"]
        t = measure(a.models / m["file"], a.models / g["input"], a.models / g["output"])
        measured = t.pop("measured")
        g["bf16"] = t
        print(f"{m['id']}: bf16 max |diff| {measured['max_abs']:.4f}, mean {measured['mean_abs'] * 127.5:.3f} grey "
              f"levels -> tolerance max {t['max_abs']}, mean {t['mean_abs']}")
    path.write_text(json.dumps(manifest, indent=2, ensure_ascii=False) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
