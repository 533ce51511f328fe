"""A model's bf16 reference-check tolerance (used by export.py and bf16_tolerance.py).

The Rust loader serves a model in bf16 (ONNX Runtime's OpenVINO plugin EP)
only if the manifest records a bf16 tolerance for it and the golden input,
run in bf16, stays within it of the f32 golden output. `measure` runs the
golden input with the same plugin and precision and returns

    max_abs  = max(MIN_MAX_ABS, MARGIN x measured max |diff|)   (tensor units)
    mean_abs = one grey level (1/127.5), the quality bound; refused if exceeded

The plugin's device list skips CPUs of other vendors (AMD), though the OpenVINO
CPU plugin inside it runs bf16 there too (AVX512-BF16). On such a CPU `measure`
runs the same OpenVINO release on its own (the `openvino` package pinned to the
plugin's bundled runtime), with the precision hint the plugin is given. On round
4's generator the two agree: max |diff| 0.0437 (plugin, Intel AMX) and 0.0448
(runtime alone, AMD AVX512-BF16) for simple_surf, 0.023 for chalk, so both give
the same tolerance to the third decimal. The Rust loader and tests/reference.rs
check the served path against the recorded tolerance on every Intel host.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from .sessions import BackendUnavailable, make_session

GREY_LEVEL = 1 / 127.5
MEAN_ABS = GREY_LEVEL
MIN_MAX_ABS = 0.05  # AMX and AVX512-BF16 kernels round differently: room for both
MARGIN = 2.0


def image_tensor(image: Image.Image) -> np.ndarray:
    """An RGB sketch as the generator's input: NCHW float32 in [-1, 1]."""
    img = np.asarray(image.convert("RGB"), dtype=np.float32)
    return (img / np.float32(127.5) - np.float32(1.0)).transpose(2, 0, 1)[None].copy()


def to_tensor(png: Path) -> np.ndarray:
    return image_tensor(Image.open(png))


def run_openvino_runtime(model: Path, x: np.ndarray, output: str) -> np.ndarray:
    """The graph's `output` in bf16 on OpenVINO's CPU plugin, without ONNX Runtime around it."""
    import openvino as ov

    compiled = ov.Core().compile_model(str(model), "CPU", {"INFERENCE_PRECISION_HINT": "bf16"})
    if compiled.get_property("INFERENCE_PRECISION_HINT") != ov.Type.bf16:
        raise BackendUnavailable("OpenVINO's CPU plugin does not run bf16 on this CPU")
    return compiled(x)[compiled.output(output)]


def measure(model: Path, golden_in: Path, golden_out: Path, output: str = "render") -> dict:
    """The bf16 tolerance entry for the manifest (with what was measured, and by which engine) of the
    graph's `output`."""
    x = to_tensor(golden_in)
    try:
        y, engine = make_session(model, "openvino-bf16").run([output], {"sketch": x})[0], "plugin EP"
    except BackendUnavailable as e:
        try:
            y, engine = run_openvino_runtime(model, x, output), "OpenVINO runtime alone: the plugin skips this CPU"
        except ImportError:
            raise e from None
    d = np.abs(y - np.load(golden_out))
    max_d, mean_d = float(d.max()), float(d.mean())
    if mean_d > MEAN_ABS:
        raise ValueError(f"{model.name}: bf16 mean |diff| {mean_d:.4f} exceeds one grey level ({MEAN_ABS:.4f})")
    return {"max_abs": round(max(MIN_MAX_ABS, MARGIN * max_d), 4), "mean_abs": round(MEAN_ABS, 5),
            "measured": {"max_abs": round(max_d, 5), "mean_abs": round(mean_d, 6), "engine": engine}}
