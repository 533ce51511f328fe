"""A generator's weights back from shipped ONNX models (train.py --init-from-onnx).

Checkpoints live outside the repository and can be lost with the machine; the
models in models/ cannot. This reads the float16-stored weights of manifest
entries back into a U-Net state dict, so that a new round can start from the
shipped generator instead of from scratch (the discriminator starts fresh).

    --init-from-onnx models/manifest.json:simple_surf-512,chalk-512,chalk-512

names one entry per style of the new run, in its style order: the trunk is the
first entry's, each style's last convolution the head of its entry (so a style
without a shipped head of this generator can start from a related style's, as
chalk_shadow from chalk above). Every entry must hold the same trunk. The
export's parameter names are the U-Net's (export.py: `G.` for a multi-style
generator, `__fp16` for float16 storage; split_graph.py: `<output>.head.*`),
and each entry's files must match the manifest's sha256.
The import is checked: the rebuilt generator must reproduce each entry's
golden output.
"""

from __future__ import annotations

import json
from pathlib import Path

import google.protobuf.message
import numpy as np
import onnx
import torch
from onnx import numpy_helper
from PIL import Image

from .networks import head_of
from .paths import sha256
from .split_graph import HEAD as SPLIT_HEAD
from .split_graph import STORED


class OnnxImportError(Exception):
    pass


def parse_spec(spec: str) -> tuple[Path, list[str]]:
    """'models/manifest.json:a,b,c' -> (manifest path, entry ids)."""
    path, sep, ids = spec.rpartition(":")
    if not sep or not path or not ids:
        raise OnnxImportError(f"--init-from-onnx {spec!r}: expected MANIFEST:ID[,ID...]")
    return Path(path), [i for i in ids.split(",") if i]


def _entries(manifest: Path, ids: list[str]) -> list[dict]:
    try:
        models = json.loads(manifest.read_text())["models"]
    except (OSError, ValueError, KeyError) as e:
        raise OnnxImportError(f"{manifest}: {e}") from e
    by_id = {m["id"]: m for m in models}
    missing = [i for i in ids if i not in by_id]
    if missing:
        raise OnnxImportError(f"{manifest}: no entry {missing}; it has {sorted(by_id)}")
    return [by_id[i] for i in ids]


def _tensors(d: Path, entry: dict) -> dict[str, np.ndarray]:
    """The entry's initializers by U-Net parameter name (float32), a split head under its output name;
    its files checked against the manifest's sha256 first."""
    files = [(entry["file"], entry["sha256"])]
    if entry.get("external_data"):
        files.append((entry["external_data"]["file"], entry["external_data"]["sha256"]))
    for name, expected in files:
        if sha256(d / name) != expected:
            raise OnnxImportError(f"{d / name}: sha256 differs from the manifest's ({entry['id']})")
    g = onnx.load(str(d / entry["file"])).graph  # external data too, resolved next to the graph
    out = {}
    for t in g.initializer:
        name = t.name.removesuffix("__fp16").removesuffix(STORED).removeprefix("G.")
        out[name] = numpy_helper.to_array(t).astype(np.float32)
    return out


def _is_head(key: str, head: str) -> bool:
    return key.startswith(head + ".") or SPLIT_HEAD in key


def _head(t: dict[str, np.ndarray], output: str, head: str, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """The 3-channel last convolution serving `output`: a split graph's head, or a one-head graph's."""
    if f"{output}{SPLIT_HEAD}weight" in t:
        return t[f"{output}{SPLIT_HEAD}weight"], t[f"{output}{SPLIT_HEAD}bias"]
    if f"{head}.weight" not in t:
        raise OnnxImportError(f"output {output!r}: no head {head!r} in the graph (another architecture?)")
    w, b = t[f"{head}.weight"], t[f"{head}.bias"]
    if w.shape[axis] != 3:
        raise OnnxImportError(f"output {output!r}: a {w.shape[axis]}-channel head without a per-output split")
    return w, b


def load(spec: str, G: torch.nn.Module) -> dict:
    """Loads the weights named by `spec` into G (strict) and checks G against each entry's golden
    output; returns the provenance record for init_from.json and the checkpoints."""
    from . import data as D  # numpy-only; late so that this module's import stays light

    manifest, ids = parse_spec(spec)
    entries = _entries(manifest, ids)
    try:
        head, axis = head_of(G)
    except ValueError as e:
        raise OnnxImportError(str(e)) from e
    n_styles = G.state_dict()[f"{head}.weight"].shape[axis] // 3
    if len(entries) != n_styles:
        raise OnnxImportError(f"--init-from-onnx names {len(entries)} entries for a generator of {n_styles} "
                              f"style(s): one per style, in the run's style order")
    d = manifest.parent
    try:
        loaded = [_tensors(d, e) for e in entries]
    except (OSError, KeyError, TypeError, google.protobuf.message.DecodeError) as e:
        raise OnnxImportError(f"{manifest}: {e!r}") from e
    trunk = {k: v for k, v in loaded[0].items() if not _is_head(k, head)}
    for e, t in zip(entries[1:], loaded[1:]):
        other = {k: v for k, v in t.items() if not _is_head(k, head)}
        if other.keys() != trunk.keys() or any(not np.array_equal(other[k], trunk[k]) for k in trunk):
            raise OnnxImportError(f"{e['id']} does not share {entries[0]['id']}'s trunk: they are different "
                                  f"generators")
    heads = [_head(t, e["output"], head, axis) for e, t in zip(entries, loaded)]
    state = {k: torch.from_numpy(v) for k, v in trunk.items()}
    state[f"{head}.weight"] = torch.from_numpy(np.concatenate([w for w, _ in heads], axis=axis))
    state[f"{head}.bias"] = torch.from_numpy(np.concatenate([b for _, b in heads]))
    try:
        G.load_state_dict(state, strict=True)
    except RuntimeError as e:
        raise OnnxImportError(f"the weights of {ids} do not fit this generator (--ngf, --inner-mult, --num-downs, "
                           f"--upsample?): {e}") from e

    # Each entry's style, through the rebuilt torch generator, against its golden output.
    was_training = G.training
    G.eval()
    seen = set()
    try:
        for k, e in enumerate(entries):
            if e["id"] in seen:
                continue  # a head reused for another style: checked once, as its own
            seen.add(e["id"])
            try:
                x = D.to_tensor_np(np.asarray(Image.open(d / e["golden"]["input"]).convert("RGB")))
                golden = np.load(d / e["golden"]["output"])
            except (OSError, KeyError, ValueError) as err:
                raise OnnxImportError(f"{e['id']}: golden files: {err!r}") from err
            with torch.no_grad():
                y = G(torch.from_numpy(x).to(next(G.parameters()).device))[:, 3 * k:3 * k + 3].cpu().numpy()
            diff = float(np.abs(y - golden).max())
            if not diff < 1e-3:
                raise OnnxImportError(f"{e['id']}: the imported generator's output differs from the golden output "
                                   f"by {diff:.2e} (> 1e-3)")
    finally:
        G.train(was_training)
    prov = entries[0].get("provenance") or {}
    return {
        # Each entry's files: the graph's sha256, and its weights file's where it has one.
        "onnx": {"manifest": str(manifest), "ids": ids,
                 "sha256": [[e["sha256"]] + ([e["external_data"]["sha256"]] if e.get("external_data") else [])
                            for e in entries]},
        # export.py's chain totals add these: the imported generator's whole training.
        "step": prov.get("total_steps", prov.get("steps", 0)),
        "wall_s": prov.get("total_train_wall_s", prov.get("train_wall_s", 0.0)),
        "size": (prov.get("data") or {}).get("size"),
        "n_train": (prov.get("data") or {}).get("n_train"),
        "sketch_version": entries[0].get("sketch_version"),
        "initialised_from": None,
    }
