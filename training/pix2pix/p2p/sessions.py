"""ONNX Runtime sessions as the Rust loader makes them, on each backend.

backend: "cpu" (the CPU EP in f32, the reference path), "openvino-f32" or
"openvino-bf16" (the OpenVINO plugin EP from onnxruntime-ep-openvino, its
precision and threads in `load_config`, as src/generator/backend.rs sets).
"""

from __future__ import annotations

import json
from pathlib import Path

import onnxruntime as ort

from . import cpuinfo

BACKENDS = ("cpu", "openvino-f32", "openvino-bf16")


class BackendUnavailable(RuntimeError):
    """The backend cannot run on this machine (not a fault of the model)."""


_registered = False  # the plugin library is registered once per process (a second time is an error)


def _openvino_cpu_devices():
    import onnxruntime_ep_openvino as ovep

    global _registered
    if not _registered and not any(d.ep_name == ovep.get_ep_name() for d in ort.get_ep_devices()):
        ort.register_execution_provider_library("openvino", ovep.get_library_path())
    _registered = True  # also where it lists no device, e.g. on an AMD CPU
    devices = [d for d in ort.get_ep_devices()
               if d.ep_name == ovep.get_ep_name() and d.ep_metadata.get("ov_device") == "CPU"]
    if not devices:
        # Its device factory skips CPUs of other vendors (as the Rust loader reports, runtime.rs).
        raise BackendUnavailable(f"the OpenVINO plugin offers no CPU device: it serves Intel CPUs only, and this "
                                 f"CPU's vendor is {cpuinfo.vendor()}")
    return devices


def make_session(path: Path, backend: str = "cpu", threads: int = 0) -> ort.InferenceSession:
    if backend not in BACKENDS:
        raise ValueError(f"backend {backend!r}: expected one of {BACKENDS}")
    so = ort.SessionOptions()
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL  # as the Rust loader
    if threads:
        so.intra_op_num_threads = threads
    if backend == "cpu":
        return ort.InferenceSession(str(path), so, providers=["CPUExecutionProvider"])
    cfg = {"INFERENCE_PRECISION_HINT": backend.split("-")[1]}
    if threads:
        cfg["INFERENCE_NUM_THREADS"] = str(threads)
    so.add_provider_for_devices(_openvino_cpu_devices(), {"load_config": json.dumps({"CPU": cfg})})
    return ort.InferenceSession(str(path), so)
