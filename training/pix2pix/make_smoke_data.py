#!/usr/bin/env python3
"""Builds a tiny dataset in the make_dataset.py layout from training/samples/,
for smoke tests of train/export/evaluate only (never for a real model).

    training/pix2pix/.venv/bin/python training/pix2pix/make_smoke_data.py --out /tmp/p2p-smoke-data

The samples carry the sketch, JPEG renders and meta.json but no scene JSON, so
each view's sketch and scene are re-drawn by the CLI from meta.json's
structure, viewport and flags (views whose hydrogens were added by Reduce get
no hydrogens, and rare-element substitutions are not redone, so those
sketches differ a little from their renders). The JPEG renders become PNGs.
Each sample goes to the split its meta.json names.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
from PIL import Image

from p2p.data import STYLES
from p2p.paths import DEFAULT_BIN, REPO

SAMPLES = REPO / "training" / "samples"
STRUCTURES = REPO.parent / "shared" / "structures"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--bin", type=Path, default=DEFAULT_BIN)
    args = ap.parse_args()
    samples = sorted(p.parent for p in SAMPLES.glob("*/meta.json"))
    splits: dict[str, list[tuple[Path, dict]]] = {}
    for src in samples:
        meta = json.loads((src / "meta.json").read_text())
        splits.setdefault(meta["split"], []).append((src, meta))
    for need in ("train", "test"):
        if need not in splits:
            raise SystemExit(f"error: no {need} sample under {SAMPLES}")
    for split, items in splits.items():
        root = args.out / split / "512"
        if root.exists():
            shutil.rmtree(root)
        lines = []
        for k, (src, meta) in enumerate(items):
            name = src.name
            d = root / "views" / f"{k:06d}"
            d.mkdir(parents=True)
            cmd = [str(args.bin), "sketch", str(STRUCTURES / meta["structure"]), "--size", "512",
                   "--viewport", json.dumps(meta["viewport"]), *meta["cli_flags"], "--out", str(d / "sketch.png"),
                   "--simple-out", str(d / "simple.png"), "--scene-out", str(d / "scene.json")]
            subprocess.run(cmd, check=True, capture_output=True)
            a = np.asarray(Image.open(src / "sketch.png").convert("RGB"), np.int16)
            b = np.asarray(Image.open(d / "sketch.png").convert("RGB"), np.int16)
            print(f"{split}/{k:06d} <- {name} ({meta['structure']}, {meta['augmentation']['hydrogens']} H, "
                  f"rare {meta['augmentation'].get('rare_fraction', 0):.2f}): "
                  f"re-drawn sketch differs from the sample's in {(np.abs(a - b).max(-1) > 0).mean():.1%} of pixels")
            for style in STYLES:
                Image.open(src / f"{style}.jpg").convert("RGB").save(d / f"{style}.png")
            meta = dict(meta, split=split, view=k,
                        files={"sketch": "sketch.png", "simple": "simple.png", "scene": "scene.json",
                               **{s: f"{s}.png" for s in STYLES}})
            (d / "meta.json").write_text(json.dumps(meta, indent=1))
            lines.append(json.dumps(meta))
        (root / "metadata.jsonl").write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
