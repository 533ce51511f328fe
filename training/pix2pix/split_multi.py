#!/usr/bin/env python3
"""Rewrites a manifest's multi-output model files as export.py now writes them:
a graph per entry that computes only its output, sharing one weights file.

    training/pix2pix/.venv/bin/python training/pix2pix/split_multi.py --manifest models/manifest.json

For models exported before export.py split them (their checkpoints need not
exist). Each file with several outputs becomes <entry id>.onnx per entry
naming it and <file stem>.weights; each new graph must give exactly the old
file's output on the entry's golden input (ONNX Runtime CPU), so the golden
files, tolerances and measured quality stay valid. The old file is removed
once no entry names it; the provenance records where each graph came from.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import google.protobuf.message
import numpy as np
import onnx

from export import MANIFEST_FORMAT, run_ort
from p2p import data as D
from p2p.paths import sha256
from p2p.split_graph import SplitError, split_file, weights_name
from PIL import Image


def split_manifest(manifest_path: Path) -> list[str]:
    """Splits every multi-output file the manifest names; returns what was done, a line each."""
    manifest = json.loads(manifest_path.read_text())
    if manifest.get("format") != MANIFEST_FORMAT or manifest.get("version") != 1:
        raise SplitError(f"{manifest_path}: not a {MANIFEST_FORMAT} version 1 manifest")
    d = manifest_path.parent
    entries = manifest.get("models", [])
    done, old_files = [], []
    for name in dict.fromkeys(e["file"] for e in entries):
        src = d / name
        try:
            graph_outputs = [o.name for o in onnx.load(str(src), load_external_data=False).graph.output]
        except (OSError, google.protobuf.message.DecodeError) as e:
            raise SplitError(f"{src}: {e}") from e
        if len(graph_outputs) < 2:
            continue
        users = [e for e in entries if e["file"] == name]
        graphs = {e["output"]: d / f"{e['id']}.onnx" for e in users}
        taken = {e["file"] for e in entries if e["file"] != name}
        clash = sorted(p.name for p in graphs.values() if p.name in taken or p == src)
        if clash:
            raise SplitError(f"{name}: the new graphs would overwrite files other entries name: {clash}")
        weights = d / weights_name(src.stem)
        split_file(src, graphs, weights)
        for e in users:
            x = D.to_tensor_np(np.asarray(Image.open(d / e["golden"]["input"]).convert("RGB")))
            old = run_ort(src, x, [e["output"]])[0]
            new = run_ort(graphs[e["output"]], x, [e["output"]])[0]
            if not np.array_equal(old, new):
                raise SplitError(f"{graphs[e['output']].name}: differs from {name} on {e['id']}'s golden input "
                                 f"(max |diff| {np.abs(old - new).max():.2e})")
        old_sha = sha256(src)
        for e in users:
            g = graphs[e["output"]]
            new_keys = {"file": g.name, "sha256": sha256(g), "external_data": {"file": weights.name,
                                                                                "sha256": sha256(weights)}}
            # In export.py's key order: the weights file right after the graph's checksum.
            items = [(k, v) for k, v in e.items() if k not in new_keys]
            at = next((i for i, (k, _) in enumerate(items) if k == "input"), len(items))
            e.clear()
            e.update(items[:at] + list(new_keys.items()) + items[at:])
            if isinstance(e.get("provenance"), dict):
                e["provenance"]["split_from"] = {"file": name, "sha256": old_sha,
                                                 "by": "training/pix2pix/split_multi.py"}
        old_files.append(src)
        done.append(f"{name} -> {', '.join(p.name for p in graphs.values())} + {weights.name} "
                    f"({weights.stat().st_size / 1e6:.1f} MB)")
    tmp = manifest_path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    tmp.replace(manifest_path)
    for p in old_files:  # only once the manifest names the new files
        p.unlink()
    return done


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifest", type=Path, required=True)
    args = ap.parse_args(argv)
    try:
        done = split_manifest(args.manifest)
    except (SplitError, OSError, KeyError, TypeError, json.JSONDecodeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print("\n".join(done) if done else f"{args.manifest}: no file with several outputs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
