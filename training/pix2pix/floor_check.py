#!/usr/bin/env python3
"""The computed floor (src/floor.rs) against the teacher's: each view's teacher chalk render plus
`prot2prot floor`, scored against its teacher chalk_shadow render (SSIM, mean |error| over the
background). README.md "chalk_shadow's floor".

    training/pix2pix/.venv/bin/python training/pix2pix/floor_check.py ~/.cache/prot2prot/dataset/test/512/views/*
    ... --sheets /tmp/floor     # also teacher | ours | 128 + 4·(ours − teacher) per view
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image
from skimage.metrics import structural_similarity

BIN = Path(__file__).resolve().parents[2] / "target" / "release" / "prot2prot"


def rgb(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(np.float64)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("views", nargs="+", type=Path, help="dataset view folders (with chalk and chalk_shadow renders)")
    ap.add_argument("--bin", type=Path, default=BIN)
    ap.add_argument("--sheets", type=Path, default=None, help="folder for a comparison sheet per view")
    args = ap.parse_args(argv)
    rows = []
    for vd in args.views:
        if not (vd / "chalk_shadow.png").is_file() or not (vd / "chalk.png").is_file():
            continue
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "floor.png"
            t0 = time.perf_counter()
            subprocess.run([str(args.bin), "floor", str(vd / "scene.json"), "--render", str(vd / "chalk.png"),
                            "--out", str(out)], check=True)
            seconds = time.perf_counter() - t0
            ours = rgb(out)
        chalk, teacher = rgb(vd / "chalk.png"), rgb(vd / "chalk_shadow.png")
        bg = rgb(vd / "sketch.png").sum(-1) == 0
        err = (lambda a: float(np.abs(a - teacher)[bg].mean())) if bg.any() else (lambda a: np.nan)
        ssim = lambda a: structural_similarity(a, teacher, channel_axis=2, data_range=255)  # noqa: E731
        rows.append((vd.name, ssim(chalk), ssim(ours), err(chalk), err(ours), seconds))
        if args.sheets:
            args.sheets.mkdir(parents=True, exist_ok=True)
            sheet = np.concatenate([teacher, ours, np.clip(128 + 4 * (ours - teacher), 0, 255)], 1)
            Image.fromarray(sheet.astype(np.uint8)).save(args.sheets / f"{vd.name}.png")
    if not rows:
        print("error: no view with chalk and chalk_shadow renders", file=sys.stderr)
        return 1
    r = np.array([x[1:] for x in rows])
    worst = rows[int(r[:, 1].argmin())][0]
    print(f"{len(rows)} views: SSIM vs the teacher's chalk_shadow: its chalk {r[:, 0].mean():.4f}, chalk + floor "
          f"{r[:, 1].mean():.4f} (worst {r[:, 1].min():.4f}, view {worst}); background mean |error| "
          f"{np.nanmean(r[:, 2]):.2f} -> {np.nanmean(r[:, 3]):.2f} levels ({int(np.isfinite(r[:, 2]).sum())} views "
          f"with background); CLI median {np.median(r[:, 4]):.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
