"""One ONNX graph per output of a multi-style generator, the weights shared.

A multi-style generator's graph ends in Conv(9 channels) -> Tanh -> one Slice
per style. ONNX Runtime (CPU and OpenVINO EP) runs every node whatever output
is asked for, so a request for one style paid for all three heads: at 1024²
the shared file took 156 ms against 131 ms for a single-style file of the
same trunk (OpenVINO bf16, service timings). Here each output gets its own
graph whose last Conv computes only its 3 channels (the weight rows of that
slice), and the tensors every graph uses are written once, to one external
data file (ONNX external data, offsets 4 KiB-aligned) that all of them name:
the bytes in git stay those of one network.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import google.protobuf.message
import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

ALIGN = 4096
# A split graph's own last convolution: f"{output}{HEAD}weight" / f"{output}{HEAD}bias" (p2p/onnx_import.py
# reads them back), stored as float16 under that name + STORED when the trunk is.
HEAD, STORED = ".head.", "__stored"


class SplitError(Exception):
    pass


def weights_name(stem: str) -> str:
    """The shared weights file of the graphs split from `<stem>.onnx`."""
    return f"{stem}.weights"


def _consts(g: onnx.GraphProto) -> dict[str, np.ndarray]:
    out = {i.name: numpy_helper.to_array(i) for i in g.initializer}
    for n in g.node:
        if n.op_type == "Constant":
            out[n.output[0]] = numpy_helper.to_array(n.attribute[0].t)
    return out


def _producer(g: onnx.GraphProto, name: str) -> onnx.NodeProto:
    for n in g.node:
        if name in n.output:
            return n
    raise SplitError(f"no node produces {name!r}")


def _weight_source(g: onnx.GraphProto, consts: dict[str, np.ndarray], name: str) -> np.ndarray:
    """The stored array behind a Conv input: an initializer, or one behind a Cast (float16 weights)."""
    if name in consts:
        return consts[name]
    n = _producer(g, name)
    if n.op_type == "Cast" and n.input[0] in consts:
        return consts[n.input[0]]
    raise SplitError(f"Conv input {name!r} is neither an initializer nor a Cast of one")


def _prune(g: onnx.GraphProto) -> None:
    """Drops the nodes and initializers no graph output depends on."""
    needed = {o.name for o in g.output}
    keep = []
    for n in reversed(list(g.node)):
        if any(o in needed for o in n.output):
            keep.append(n)
            needed.update(i for i in n.input if i)
    del g.node[:]
    g.node.extend(reversed(keep))
    inits = [i for i in g.initializer if i.name in needed]
    del g.initializer[:]
    g.initializer.extend(inits)


# Element-wise ops on one input commute with a channel slice.
UNARY = ("Tanh", "Sigmoid", "Relu", "Identity")


def split_outputs(model: onnx.ModelProto) -> dict[str, onnx.ModelProto]:
    """One model per graph output. An output made as Slice(axis 1, s:e) of a Conv or
    ConvTranspose, with element-wise ops before or after the Slice (export.py's Tanh
    before it: the U-Net ends in Tanh and PerStyle slices that), becomes the same ops on a convolution that
    computes only channels s:e (its weight and bias rows s:e); what that output
    does not need is dropped."""
    g = model.graph
    consts = _consts(g)
    outputs = {o.name for o in g.output}
    if len(outputs) < 2:
        raise SplitError(f"the graph has {len(outputs)} output(s): nothing to split")
    out: dict[str, onnx.ModelProto] = {}
    for o in g.output:
        ops, sl, n = [], None, _producer(g, o.name)
        while n.op_type in UNARY or (n.op_type == "Slice" and sl is None):
            if n.op_type == "Slice":
                sl = n
            else:
                ops.append(n)
            n = _producer(g, n.input[0])
        conv = n
        if sl is None or conv.op_type not in ("Conv", "ConvTranspose") or len(conv.input) != 3:
            raise SplitError(f"output {o.name!r}: expected a Conv or ConvTranspose with a bias, a channel Slice and "
                             f"element-wise ops ({', '.join(UNARY)}), found {conv.op_type}")
        bounds = [name for name in sl.input[1:5] if name]
        if len(bounds) < 3 or any(name not in consts for name in bounds):
            raise SplitError(f"output {o.name!r}: its Slice needs constant starts, ends and axes")
        starts, ends, axes = (consts[name] for name in bounds[:3])
        steps = consts[bounds[3]] if len(bounds) > 3 else np.ones(1, np.int64)
        if list(axes) != [1] or list(steps) != [1]:
            raise SplitError(f"output {o.name!r}: expected a Slice on axis 1 with step 1, got axes {axes}, steps {steps}")
        if any(a.name == "group" and a.i != 1 for a in conv.attribute):
            raise SplitError(f"output {o.name!r}: a grouped {conv.op_type} cannot be split by output channel")
        s, e = int(starts[0]), int(ends[0])
        w = _weight_source(g, consts, conv.input[1])
        b = _weight_source(g, consts, conv.input[2])
        # Output channels are the weight's axis 0 for Conv, axis 1 for ConvTranspose.
        w_k = w[s:e] if conv.op_type == "Conv" else w[:, s:e]
        m = onnx.ModelProto()
        m.CopyFrom(model)
        mg = m.graph
        wk, bk = f"{o.name}{HEAD}weight", f"{o.name}{HEAD}bias"
        head = []  # the head's rows in their stored precision, cast to float32 like the trunk's
        for name, arr in ((wk, w_k), (bk, b[s:e])):
            arr = np.ascontiguousarray(arr)
            if arr.dtype == np.float32:
                mg.initializer.append(numpy_helper.from_array(arr, name))
            else:
                mg.initializer.append(numpy_helper.from_array(arr, name + STORED))
                head.append(helper.make_node("Cast", [name + STORED], [name], to=TensorProto.FLOAT))
        conv_k = onnx.NodeProto()
        conv_k.CopyFrom(conv)
        conv_k.name, conv_k.input[1], conv_k.input[2] = f"{o.name}/head/{conv.op_type}", wk, bk
        x = conv_k.output[0] = f"{o.name}/head/{conv.op_type}_output_0"
        tail = [conv_k]
        for k, op in enumerate(reversed(ops)):  # graph order; a copy keeps attributes and domain
            y = o.name if k == len(ops) - 1 else f"{o.name}/head/{op.op_type}_{k}_output_0"
            node = onnx.NodeProto()
            node.CopyFrom(op)
            node.name, node.input[0], node.output[0] = f"{o.name}/head/{op.op_type}_{k}", x, y
            tail.append(node)
            x = y
        if not ops:
            tail.append(helper.make_node("Identity", [x], [o.name], name=f"{o.name}/head/Identity"))
        # The old output nodes go (their names are reused); the rest is pruned below.
        nodes = [n for n in mg.node if not outputs.intersection(n.output)]
        del mg.node[:]
        mg.node.extend(head + nodes + tail)
        keep_out = [x for x in mg.output if x.name == o.name]
        del mg.output[:]
        mg.output.extend(keep_out)
        _prune(mg)
        onnx.checker.check_model(m)
        out[o.name] = m
    return out


def _digest(t: onnx.TensorProto) -> tuple:
    return (t.name, t.data_type, tuple(t.dims), hashlib.sha256(t.raw_data).hexdigest())


def save_shared(models: dict[Path, onnx.ModelProto], weights: Path) -> None:
    """Writes each model to its path; the initializers that all of them hold (same
    name, type, shape, bytes) go once into `weights` (next to the models) as
    external data, the rest stays inside each graph."""
    if any(p.parent != weights.parent for p in models):
        raise SplitError("the graphs and their weights file must share a folder (external data paths are relative)")
    for m in models.values():
        for t in m.graph.initializer:
            if not t.HasField("raw_data"):
                # numpy_helper round trip puts the bytes in raw_data, the form external data needs.
                t.CopyFrom(numpy_helper.from_array(numpy_helper.to_array(t), t.name))
    sets = [{_digest(t) for t in m.graph.initializer} for m in models.values()]
    shared = set.intersection(*sets) if sets else set()
    offsets: dict[tuple, tuple[int, int]] = {}
    tmp = weights.with_suffix(weights.suffix + ".tmp")
    with tmp.open("wb") as f:
        first = next(iter(models.values()))
        for t in first.graph.initializer:  # graph order: deterministic
            key = _digest(t)
            if key in shared and key not in offsets:
                pad = -f.tell() % ALIGN
                f.write(b"\0" * pad)
                offsets[key] = (f.tell(), len(t.raw_data))
                f.write(t.raw_data)
    for path, m in models.items():
        for t in m.graph.initializer:
            key = _digest(t)
            if key in offsets:
                off, length = offsets[key]
                t.ClearField("raw_data")
                t.data_location = TensorProto.EXTERNAL
                del t.external_data[:]
                for k, v in (("location", weights.name), ("offset", str(off)), ("length", str(length))):
                    entry = t.external_data.add()
                    entry.key, entry.value = k, v
        ptmp = path.with_suffix(".tmp.onnx")
        onnx.save(m, str(ptmp))
        ptmp.replace(path)
    tmp.replace(weights)


def split_file(src: Path, graphs: dict[str, Path], weights: Path) -> None:
    """Splits the graph in `src`: for each output name in `graphs`, its own graph at that
    path; what they all use goes once into `weights`."""
    try:
        parts = split_outputs(onnx.load(str(src)))
    except (OSError, onnx.checker.ValidationError, google.protobuf.message.DecodeError) as e:
        raise SplitError(f"{src}: {e}") from e
    missing = set(graphs) - set(parts)
    if missing:
        raise SplitError(f"{src}: no output {sorted(missing)}; it has {sorted(parts)}")
    save_shared({path: parts[name] for name, path in graphs.items()}, weights)
