"""A model's bf16 reference-check tolerance (used by export.py and bf16_tolerance.py).

The Rust loader serves a model in bf16 (ONNX Runtime's OpenVINO plugin EP)
only if the manifest records a bf16 tolerance for it and the golden input,
run in bf16, stays within it of the f32 golden output. `measure` runs the
golden input with the same plugin and precision and returns

    max_abs  = max(MIN_MAX_ABS, MARGIN x measured max |diff|)   (tensor units)
    mean_abs = one grey level (1/127.5), the quality bound; refused if exceeded
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from .sessions import make_session

GREY_LEVEL = 1 / 127.5
MEAN_ABS = GREY_LEVEL
MIN_MAX_ABS = 0.05  # AMX and AVX512-BF16 kernels round differently: room for both
MARGIN = 2.0


def to_tensor(png: Path) -> np.ndarray:
    img = np.asarray(Image.open(png).convert("RGB"), dtype=np.float32)
    return (img / np.float32(127.5) - np.float32(1.0)).transpose(2, 0, 1)[None].copy()


def measure(model: Path, golden_in: Path, golden_out: Path, output: str = "render") -> dict:
    """The bf16 tolerance entry for the manifest (with what was measured) of the graph's `output`."""
    y = make_session(model, "openvino-bf16").run([output], {"sketch": to_tensor(golden_in)})[0]
    d = np.abs(y - np.load(golden_out))
    max_d, mean_d = float(d.max()), float(d.mean())
    if mean_d > MEAN_ABS:
        raise ValueError(f"{model.name}: bf16 mean |diff| {mean_d:.4f} exceeds one grey level ({MEAN_ABS:.4f})")
    return {"max_abs": round(max(MIN_MAX_ABS, MARGIN * max_d), 4), "mean_abs": round(MEAN_ABS, 5),
            "measured": {"max_abs": round(max_d, 5), "mean_abs": round(mean_d, 6)}}
