#!/usr/bin/env python3
"""Live reference check: runs Python onnxruntime on the exact input tensor
the Rust pipeline built, and post-processes the output the way the original
does, so a Rust test can compare tensors (expected bit-identical) and PNG
pixels. Also rebuilds the input tensor from the sketch PNG to check the Rust
pre-processing.

usage: ort_reference.py --model M.onnx --input in.npy --sketch sketch.png
                        --output out.npy --png out.png
Prints one JSON line: {"input_max_abs_diff": ..., "providers": [...]}.
"""
import argparse
import json

import numpy as np
import onnxruntime as ort
from PIL import Image


def main() -> None:
    ap = argparse.ArgumentParser()
    for name in ("model", "input", "sketch", "output", "png"):
        ap.add_argument("--" + name, required=True)
    ap.add_argument("--input-name", default="sketch")
    ap.add_argument("--output-name", default="render")
    a = ap.parse_args()

    x = np.load(a.input)
    img = np.asarray(Image.open(a.sketch).convert("RGB"), dtype=np.float32)
    from_png = (img / np.float32(127.5) - np.float32(1.0)).transpose(2, 0, 1)[None]

    session = ort.InferenceSession(a.model, providers=["CPUExecutionProvider"])
    y = session.run([a.output_name], {a.input_name: x})[0]
    np.save(a.output, y)

    # pixel = (y + 1) * 127.5, rounded half up, clamped (as the Rust side).
    px = np.clip(np.floor((y[0] + 1.0) * 127.5 + 0.5), 0, 255).astype(np.uint8)
    Image.fromarray(px.transpose(1, 2, 0)).save(a.png)
    print(json.dumps({
        "input_max_abs_diff": float(np.abs(from_png - x).max()),
        "onnxruntime": ort.__version__,
        "providers": session.get_providers(),
    }))


if __name__ == "__main__":
    main()
