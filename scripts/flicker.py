#!/usr/bin/env python3
"""Temporal stability of animations: frame-to-frame change of the model
against the teacher on the same turntable.

For each structure: 8 consecutive turntable frames 3° apart (the first 8 of
`prot2prot animate --kind turntable --frames 120`, a fixed camera distance),
and the teacher (training/teacher/render.py) on the scene JSON of the same
views (`prot2prot sketch --scene-out`). Reports the mean |Δ| between
consecutive frames (grey levels, all channels) for both and their ratio
(goal: model ≤ 1.5 × teacher: no more flicker than the motion itself).

    training/.venv/bin/python scripts/flicker.py [--style chalk] [--size 512]
"""

from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "prot2prot"
RENDER = ROOT / "training" / "teacher" / "render.py"
SHARED = ROOT.parent / "shared" / "structures"
# Held-out structures (training/dataset/holdout.txt): never trained on.
STRUCTURES = ("examples/5iy4.pdb", "train/1bd2.pdb.gz", "train/3pwp.pdb.gz")
STEP_DEG, FRAMES = 3, 8


def run(cmd: list[str]) -> str:
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"{cmd[0]} failed: {p.stderr.strip()[-1500:]}")
    return p.stdout


def fitted_dist(structure: Path, size: int, tmp: Path) -> float:
    """The fit distance of the start view, with room for the turn."""
    out = run([BIN, "sketch", structure, "--size", size, "--viewport", '{"fit": true}', "--out", tmp / "fit.png"])
    return round(json.loads(out.strip().splitlines()[-1])["dist"] * 1.1, 1)


def model_frames(structure: Path, dist: float, style: str, size: int, tmp: Path) -> list[np.ndarray]:
    out = tmp / "model.zip"
    run([BIN, "animate", structure, "--kind", "turntable", "--frames", 360 // STEP_DEG, "--style", style,
         "--size", size, "--viewport", json.dumps({"dist": dist}), "--format", "zip", "--out", out])
    with zipfile.ZipFile(out) as z:
        return [np.asarray(Image.open(io.BytesIO(z.read(f"frame_{k:05d}.png"))).convert("RGB")) for k in range(FRAMES)]


def teacher_frames(structure: Path, dist: float, style: str, size: int, tmp: Path) -> list[np.ndarray]:
    frames = []
    for k in range(FRAMES):
        # The turntable's frame k: R = Ry(3k°) from the identity start view.
        vp = {"dist": dist, "euler": {"y": STEP_DEG * k}}
        scene, png = tmp / f"scene{k}.json", tmp / f"teacher{k}.png"
        run([BIN, "sketch", structure, "--size", size, "--viewport", json.dumps(vp), "--out", tmp / "s.png",
             "--scene-out", scene])
        run([sys.executable, RENDER, "--scene", scene, "--style", style, "--out", png, "--seed", "1", "--quiet"])
        frames.append(np.asarray(Image.open(png).convert("RGB")))
    return frames


def change(frames: list[np.ndarray]) -> float:
    return float(np.mean([np.abs(a.astype(np.int16) - b).mean() for a, b in zip(frames, frames[1:])]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--style", default="chalk")
    ap.add_argument("--size", type=int, default=512)
    a = ap.parse_args()
    rows = []
    for rel in STRUCTURES:
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d)
            structure = SHARED / rel
            dist = fitted_dist(structure, a.size, tmp)
            m = change(model_frames(structure, dist, a.style, a.size, tmp))
            t = change(teacher_frames(structure, dist, a.style, a.size, tmp))
            rows.append((rel, dist, t, m))
            print(f"{rel}: dist {dist} Å, frame-to-frame mean |Δ| teacher {t:.2f}, model {m:.2f} grey levels, "
                  f"ratio {m / t:.2f}", flush=True)
    ratio = np.mean([m / t for _, _, t, m in rows])
    print(f"{a.style} {a.size}², {FRAMES} frames {STEP_DEG}° apart: mean ratio model/teacher {ratio:.2f} (goal ≤ 1.5)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
