#!/usr/bin/env python3
"""How close-up SSIM depends on the sketch's depth precision.

The sketch's blue is 255·d/d_max, one byte per disc level, so one level is
d_max/255 Å of depth. Fits, over the close-up views of an evaluate.py report,
SSIM ~ 1 + log(magnification) + log(Å per level) + log(atoms drawn), and the
same fit without the depth step, to show what the depth step explains beyond
how large and how crowded the atoms are.

    training/pix2pix/.venv/bin/python training/pix2pix/depth_precision.py \\
        ~/.cache/prot2prot/eval/chalk-512/report.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from p2p.paths import DEFAULT_DATA_DIR


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("report", type=Path, help="evaluate.py report.json")
    ap.add_argument("--data-dir", type=Path, default=DEFAULT_DATA_DIR)
    ap.add_argument("--source-size", type=int, default=512, help="the size of the views evaluated (evaluate.py's)")
    ap.add_argument("--bucket", default="close")
    a = ap.parse_args()
    report = json.loads(a.report.read_text())
    split = report["quality"]["split"]  # not the extra split's views, which the report also lists
    version = report["quality"].get("sketch_version", "p2p-precise-1")  # reports before it was recorded
    if version != "p2p-precise-1":
        raise SystemExit(f"{a.report}: a model of sketch version {version}; the depth step d_max/255 "
                         "measured here is p2p-precise-1's")
    rows = []
    for v in report["views"]:
        if v["bucket"] != a.bucket or v["split"] != split:
            continue
        scene = json.loads((a.data_dir / split / str(a.source_size) / "views" / v["view"] / "scene.json").read_text())
        z = np.asarray(scene["atoms"]["z"])
        magnification = scene["focal_px"] / np.percentile(z, 5)  # px per Å at the near atoms
        rows.append((v["ssim"], magnification, scene["d_max"] / 255, scene["atoms_drawn"]))
    if len(rows) < 5:
        raise SystemExit(f"{a.report}: only {len(rows)} {a.bucket} views")
    ssim, mag, step, n = np.array(rows).T
    px_per_level = mag * step
    print(f"{len(rows)} {a.bucket} views of {split}; Å per level median {np.median(step):.2f} "
          f"({step.min():.2f}-{step.max():.2f}); px per level at the near atoms median "
          f"{np.median(px_per_level):.1f} ({px_per_level.min():.1f}-{px_per_level.max():.1f})")
    print(f"corr(SSIM, px per level) {np.corrcoef(ssim, px_per_level)[0, 1]:.2f}, "
          f"corr(SSIM, px per Å) {np.corrcoef(ssim, mag)[0, 1]:.2f}")
    low = px_per_level <= np.median(px_per_level)
    print(f"mean SSIM: px per level <= median {ssim[low].mean():.3f}, > median {ssim[~low].mean():.3f}")
    for name, cols in (("with the depth step", [np.log(mag), np.log(step), np.log(n)]),
                       ("without it", [np.log(mag), np.log(n)])):
        x = np.c_[np.ones(len(ssim)), *cols]
        coef, *_ = np.linalg.lstsq(x, ssim, rcond=None)
        resid = float(((x @ coef - ssim) ** 2).sum())
        print(f"SSIM fit {name}: coefficients {np.round(coef[1:], 3).tolist()} "
              f"(log px/Å{', log Å/level' if len(cols) == 3 else ''}, log atoms), residual sum of squares {resid:.3f}")


if __name__ == "__main__":
    main()
