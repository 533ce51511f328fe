#!/usr/bin/env python3
"""Builds the plumbing test model: a small U-Net-like ONNX graph (Conv,
InstanceNormalization, LeakyRelu, ConvTranspose, Concat, Tanh) with weights
from a fixed seed, plus its golden output from Python onnxruntime and a
manifest in the product format. It exercises the Rust generator path; it is
never a product model and never listed in models/manifest.json.

With --multi-out it also writes a multi-style model there, shaped as
training/pix2pix/export.py exports one: the same trunk, one last convolution
with 3 channels per style, and a named Tanh output per style, each output its
own manifest entry (own style, own golden output) naming the one file.
With --split-out, that model as export.py ships one: a graph per style
(training/pix2pix/p2p/split_graph.py) whose shared weights sit in one
external data file; each graph's output must equal the multi file's.

usage: build_test_model.py --out DIR --golden-input SKETCH.png [--multi-out DIR [--split-out DIR]]
"""
import argparse
import hashlib
import json
import pathlib
import sys

import numpy as np
import onnx
import onnxruntime as ort
from onnx import TensorProto, helper, numpy_helper
from PIL import Image

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "training" / "pix2pix"))
from p2p.split_graph import save_shared, split_outputs, weights_name  # noqa: E402 (after the path it is found on)

SEED = 20221212
# The multi-style model: (id suffix, style, output name, sizes). One entry
# serves fewer sizes, so warm-up covers the union of the sizes of a session.
MULTI = [
    ("a", "test_a", "render_a", [64, 128, 256]),
    ("b", "test_b", "render_b", [64, 128, 256]),
    ("c", "test_c", "render_c", [64, 128]),
]


def build_graph(rng: np.random.Generator, outputs=("render",)) -> onnx.ModelProto:
    inits = []
    nodes = []

    def weight(name, shape):
        fan_in = int(np.prod(shape[1:]))
        w = rng.normal(0.0, 1.0 / np.sqrt(fan_in), size=shape).astype(np.float32)
        inits.append(numpy_helper.from_array(w, name))
        return name

    def bias(name, n):
        inits.append(numpy_helper.from_array(rng.normal(0, 0.05, n).astype(np.float32), name))
        return name

    def conv(x, y, cin, cout, transpose=False):
        shape = (cin, cout, 4, 4) if transpose else (cout, cin, 4, 4)
        op = "ConvTranspose" if transpose else "Conv"
        nodes.append(
            helper.make_node(
                op, [x, weight(y + "_w", shape), bias(y + "_b", cout)], [y],
                kernel_shape=[4, 4], strides=[2, 2], pads=[1, 1, 1, 1],
            )
        )
        return y

    def inorm(x, y, c):
        inits.append(numpy_helper.from_array(np.ones(c, np.float32), y + "_s"))
        inits.append(numpy_helper.from_array(np.zeros(c, np.float32), y + "_o"))
        nodes.append(
            helper.make_node("InstanceNormalization", [x, y + "_s", y + "_o"], [y], epsilon=1e-5)
        )
        return y

    def act(x, y, op, **kw):
        nodes.append(helper.make_node(op, [x], [y], **kw))
        return y

    e1 = act(conv("sketch", "e1c", 3, 8), "e1", "LeakyRelu", alpha=0.2)
    e2 = act(inorm(conv(e1, "e2c", 8, 16), "e2n", 16), "e2", "LeakyRelu", alpha=0.2)
    d1 = act(inorm(conv(e2, "d1c", 16, 8, transpose=True), "d1n", 8), "d1", "Relu")
    nodes.append(helper.make_node("Concat", [d1, e1], ["skip"], axis=1))
    # A single output draws exactly the weights it always did (same file, same sha256).
    out = conv("skip", "d2c", 16, 3 * len(outputs), transpose=True)
    if len(outputs) == 1:
        act(out, outputs[0], "Tanh")
    else:
        # Both shapes split_graph.py must handle: export.py's for the first output (Tanh on every
        # channel, then its Slice), Slice then Tanh for the others; and the head's weight stored
        # float16 behind a Cast, as export.py stores weights.
        i = next(k for k, t in enumerate(inits) if t.name == "d2c_w")
        w16 = numpy_helper.to_array(inits[i]).astype(np.float16)
        inits[i] = numpy_helper.from_array(w16, "d2c_w__fp16")
        nodes.insert(0, helper.make_node("Cast", ["d2c_w__fp16"], ["d2c_w"], to=TensorProto.FLOAT))
        act(out, "all_tanh", "Tanh")
        for k, name in enumerate(outputs):
            ends = [name + "_start", name + "_end", name + "_axis"]
            for n, v in zip(ends, [3 * k, 3 * k + 3, 1]):
                inits.append(numpy_helper.from_array(np.array([v], np.int64), n))
            if k == 0:
                nodes.append(helper.make_node("Slice", ["all_tanh", *ends], [name]))
            else:
                nodes.append(helper.make_node("Slice", [out, *ends], [name + "_rgb"]))
                act(name + "_rgb", name, "Tanh")

    dims = [1, 3, "height", "width"]
    graph = helper.make_graph(
        nodes,
        "prot2prot_test_unet" if len(outputs) == 1 else "prot2prot_test_unet_multi",
        [helper.make_tensor_value_info("sketch", TensorProto.FLOAT, dims)],
        [helper.make_tensor_value_info(n, TensorProto.FLOAT, dims) for n in outputs],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    return model


def to_tensor(png: pathlib.Path) -> np.ndarray:
    img = np.asarray(Image.open(png).convert("RGB"), dtype=np.float32)
    return (img / np.float32(127.5) - np.float32(1.0)).transpose(2, 0, 1)[None].copy()


def write_multi(out: pathlib.Path, golden_input: pathlib.Path, split_out: pathlib.Path | None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    model_path = out / "test-multi.onnx"
    names = [name for _, _, name, _ in MULTI]
    model = build_graph(np.random.default_rng(SEED + 1), tuple(names))
    onnx.save(model, model_path)

    golden_in = out / "test-multi.golden-in.png"
    Image.open(golden_input).convert("RGB").save(golden_in)
    session = ort.InferenceSession(str(model_path), providers=["CPUExecutionProvider"])
    goldens = session.run(names, {"sketch": to_tensor(golden_in)})
    for a, b in zip(goldens, goldens[1:]):
        assert np.abs(a - b).max() > 0.01, "the styles must differ"
    files = {name: (model_path, None) for name in names}
    write_entries(out, golden_in, goldens, files, "one file, one graph output per style.", "--multi-out")
    print(f"wrote {model_path} ({len(names)} outputs) and manifest ({model_path.stat().st_size} bytes)")
    if split_out is None:
        return

    split_out.mkdir(parents=True, exist_ok=True)
    weights = split_out / weights_name("test-split")
    graphs = {name: split_out / f"test-split-{suffix}.onnx" for suffix, _, name, _ in MULTI}
    parts = split_outputs(model)
    for name, m in parts.items():
        # The point of the split: each graph computes its own 3 channels, nothing sliced off.
        ops = [n.op_type for n in m.graph.node]
        head = next(t for t in m.graph.initializer if t.name.startswith(name + ".head.weight"))
        assert "Slice" not in ops and head.dims[1] == 3, f"{name}: ops {ops}, head {list(head.dims)}"
    save_shared({graphs[name]: m for name, m in parts.items()}, weights)
    split_in = split_out / "test-split.golden-in.png"
    split_in.write_bytes(golden_in.read_bytes())
    for name, golden in zip(names, goldens):
        y = ort.InferenceSession(str(graphs[name]), providers=["CPUExecutionProvider"]).run(
            [name], {"sketch": to_tensor(split_in)})[0]
        assert np.array_equal(y, golden), f"split graph {graphs[name].name} differs from the multi file's {name}"
    write_entries(split_out, split_in, goldens, {n: (graphs[n], weights) for n in names},
                  "one graph per style, the weights shared in one external data file.", "--split-out")
    print(f"wrote {len(graphs)} graphs sharing {weights} ({weights.stat().st_size} bytes) and manifest")


def write_entries(out: pathlib.Path, golden_in: pathlib.Path, goldens: list, files: dict, what: str,
                  flag: str) -> None:
    """The manifest of the multi-style test models: an entry per style, `files` its (graph, weights or None)."""
    digest = lambda p: hashlib.sha256(p.read_bytes()).hexdigest()  # noqa: E731
    entries = []
    prefix = golden_in.name.removesuffix(".golden-in.png")
    for (suffix, style, name, sizes), golden in zip(MULTI, goldens):
        gout = f"{prefix}-{suffix}.golden-out.npy"
        np.save(out / gout, golden.astype(np.float32))
        graph, weights = files[name]
        entry = {
            "id": f"{prefix}-{suffix}",
            "style": style,
            "display_name": f"Test multi {suffix}",
            "description": f"Random fixed-seed weights; {what}",
            "sizes": sizes,
            "file": graph.name,
            "sha256": digest(graph),
            "input": "sketch",
            "output": name,
            "sketch_version": "p2p-precise-1",
            "golden": {"input": golden_in.name, "output": gout, "tolerance": 1e-4},
            "provenance": {"built_by": f"tests/reference/build_test_model.py {flag}",
                           "seed": SEED + 1, "golden_size": Image.open(golden_in).size[0]},
            "quality": {},
        }
        if weights:
            entry["external_data"] = {"file": weights.name, "sha256": digest(weights)}
        entries.append(entry)
    manifest = {"format": "prot2prot-models", "version": 1, "models": entries}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=pathlib.Path, required=True)
    ap.add_argument("--golden-input", type=pathlib.Path, required=True)
    ap.add_argument("--multi-out", type=pathlib.Path, help="also write the multi-style test model here")
    ap.add_argument("--split-out", type=pathlib.Path, help="with --multi-out: also write it split, one graph per style")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    model_path = args.out / "test-unet.onnx"
    onnx.save(build_graph(np.random.default_rng(SEED)), model_path)

    golden_in = args.out / "test-unet.golden-in.png"
    Image.open(args.golden_input).convert("RGB").save(golden_in)
    session = ort.InferenceSession(str(model_path), providers=["CPUExecutionProvider"])
    golden = session.run(["render"], {"sketch": to_tensor(golden_in)})[0]
    np.save(args.out / "test-unet.golden-out.npy", golden.astype(np.float32))

    size = Image.open(golden_in).size[0]
    manifest = {
        "format": "prot2prot-models",
        "version": 1,
        "models": [
            {
                "id": "test-unet",
                "style": "test",
                "display_name": "Test U-Net (plumbing only)",
                "description": "Random fixed-seed weights; exercises the ONNX path, not a look.",
                "sizes": [64, 128, 256, 512, 1024],
                "file": model_path.name,
                "sha256": hashlib.sha256(model_path.read_bytes()).hexdigest(),
                "input": "sketch",
                "output": "render",
                "sketch_version": "p2p-precise-1",
                "golden": {
                    "input": golden_in.name,
                    "output": "test-unet.golden-out.npy",
                    "tolerance": 1e-4,
                },
                "provenance": {"built_by": "tests/reference/build_test_model.py", "seed": SEED,
                               "golden_size": size},
                "quality": {},
            }
        ],
    }
    (args.out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    print(f"wrote {model_path} and manifest ({model_path.stat().st_size} bytes)")
    if args.multi_out:
        write_multi(args.multi_out, args.golden_input, args.split_out)


if __name__ == "__main__":
    main()
