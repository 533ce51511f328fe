#!/usr/bin/env python3
"""Live reference check: runs Python onnxruntime on the exact input tensor
the Rust pipeline built, and post-processes the output the way the original
does, so a Rust test can compare tensors (expected bit-identical) and PNG
pixels. Also rebuilds the input tensor from the sketch PNG to check the Rust
pre-processing.

usage: ort_reference.py [--ep cpu|openvino-bf16|openvino-f32] --model M.onnx
                        --input in.npy --sketch sketch.png --output out.npy --png out.png

--ep openvino-*: the OpenVINO plugin EP (onnxruntime-ep-openvino) at that
precision, configured as the Rust loader configures it.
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
    ap.add_argument("--ep", default="cpu", choices=("cpu", "openvino-bf16", "openvino-f32"))
    a = ap.parse_args()

    x = np.load(a.input)
    img = np.asarray(Image.open(a.sketch).convert("RGB"), dtype=np.float32)
    from_png = (img / np.float32(127.5) - np.float32(1.0)).transpose(2, 0, 1)[None]

    so = ort.SessionOptions()
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL  # as the Rust loader
    if a.ep == "cpu":
        session = ort.InferenceSession(a.model, so, providers=["CPUExecutionProvider"])
    else:
        import onnxruntime_ep_openvino as ovep

        ort.register_execution_provider_library("openvino", ovep.get_library_path())
        cpu = [d for d in ort.get_ep_devices()
               if d.ep_name == ovep.get_ep_name() and d.ep_metadata.get("ov_device") == "CPU"]
        precision = a.ep.split("-")[1]
        so.add_provider_for_devices(cpu, {"load_config": json.dumps({"CPU": {"INFERENCE_PRECISION_HINT": precision}})})
        session = ort.InferenceSession(a.model, so)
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
