#!/usr/bin/env python3
"""How much a shipped generator uses the sketch's depth precision: a controlled test.

depth_precision.py correlates close-up SSIM with the depth step, which is
confounded with the structure's extent. This perturbs the input instead: on
the views of one distance bucket it rounds the molecule's blue (the depth)
to multiples of 2, 4 and 8 levels (each halves the precision again), and, as
controls, shifts it by +1 and +3 levels (the same size of change, precision
kept). If the generator were limited by the depth step, the first halving
would cost about what a doubling could gain.

    training/pix2pix/.venv/bin/python training/pix2pix/depth_coarsening.py \\
        --manifest models/manifest.json --id chalk-512
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from skimage.metrics import structural_similarity
from tqdm import tqdm

from p2p import data as D
from p2p.sessions import make_session

PERTURBATIONS = {
    "round to 2": lambda b: 2 * np.round(b / 2),
    "round to 4": lambda b: 4 * np.round(b / 4),
    "round to 8": lambda b: 8 * np.round(b / 8),
    "shift +1": lambda b: b + 1,
    "shift +3": lambda b: b + 3,
}


def perturbed(sketch: np.ndarray) -> dict[str, np.ndarray]:
    """The sketch and its variants, blue changed on the molecule only (the background stays black)."""
    molecule = sketch.max(axis=2) > 0
    blue = sketch[..., 2].astype(np.float32)
    out = {"sketch as drawn": sketch}
    for name, f in PERTURBATIONS.items():
        s = sketch.copy()
        s[..., 2] = np.where(molecule, np.clip(f(blue), 0, 255), blue).astype(np.uint8)
        out[name] = s
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--manifest", type=Path, required=True)
    ap.add_argument("--id", required=True)
    ap.add_argument("--data-dir", type=Path, default=D.DEFAULT_DATA_DIR)
    ap.add_argument("--split", default="test")
    ap.add_argument("--size", type=int, default=512, help="the views' size, evaluated at it")
    ap.add_argument("--bucket", default="close", choices=[b[0] for b in D.BUCKETS])
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    entry = next((m for m in json.loads(a.manifest.read_text())["models"] if m["id"] == a.id), None)
    if entry is None:
        raise SystemExit(f"error: no model {a.id!r} in {a.manifest}")
    try:
        views = [v for v in D.list_views(a.data_dir, a.split, a.size, entry["style"]) if v.bucket == a.bucket]
        if not views:
            raise D.DataError(f"no {a.bucket} views in {a.split}")
        sketches, targets = D.load_arrays(views, a.split, a.size, a.size, entry["style"],
                                          version=entry["sketch_version"])
    except D.DataError as e:
        raise SystemExit(f"error: {e}") from None
    sess = make_session(a.manifest.parent / entry["file"], "cpu", a.threads)
    output = entry.get("output", "render")
    ssim: dict[str, list[float]] = {}
    for i in tqdm(range(len(views)), desc=f"{a.id} on {a.bucket} views", unit="view"):
        teacher = np.asarray(targets[i])
        for name, s in perturbed(np.asarray(sketches[i])).items():
            out = D.to_image_np(sess.run([output], {"sketch": D.to_tensor_np(s)})[0])
            ssim.setdefault(name, []).append(structural_similarity(teacher, out, channel_axis=-1, data_range=255))
    base = np.array(ssim["sketch as drawn"])
    print(f"{a.id}, {len(views)} {a.bucket} views of {a.split} at {a.size}²: mean SSIM (change)")
    for name, vals in ssim.items():
        print(f"  {name:16s} {np.mean(vals):.4f} ({np.mean(np.array(vals) - base):+.4f})")


if __name__ == "__main__":
    main()
