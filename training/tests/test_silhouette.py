"""Silhouette agreement between the sketch CLI and the teacher renderer.

For several structures and views (near, mid, far, panned), the Cycles render
of the CLI's scene JSON must cover the same pixels as the sketch: IoU >= 0.98
and centroid offset <= 0.5 px. This is what guarantees that a sketch and its
teacher render form a pixel-aligned training pair.

Run:   training/.venv/bin/python -m pytest training/tests/test_silhouette.py -v
  or:  training/.venv/bin/python training/tests/test_silhouette.py [--json results.json]

Needs the release binary (cargo build --release; or PROT2PROT_BIN=...).
Masks compared: the full sketch's non-black pixels and the pixels the render
covers at all (alpha > 0); in the precise sketch the outline lies inside the
disc, so the sketch's footprint is exactly the projected atoms. The simple
sketch vs the render at half pixel coverage is reported alongside.
The render is the test-only "mask" style: coverage alpha, 64 samples, box
filter, no DoF/fog, 256 x 256.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from locations import BIN, RENDER, STRUCTURES
SIZE = 256
IOU_MIN = 0.98
CENTROID_MAX_PX = 0.5

# (id, structure relative to STRUCTURES, viewport)
CASES = [
    ("5iy4-near", "examples/5iy4.pdb", {"dist": 40, "euler": {"x": 20, "y": 30, "z": 0}}),
    ("5iy4-mid", "examples/5iy4.pdb", {"dist": 150, "euler": {"x": 20, "y": 30, "z": 0}}),
    ("5iy4-far", "examples/5iy4.pdb", {"dist": 400, "euler": {"x": -40, "y": 10, "z": 70}}),
    ("5iy4-pan", "examples/5iy4.pdb", {"dist": 120, "euler": {"x": 0, "y": 0, "z": 0}, "pan": {"x": 30, "y": -20}}),
    ("1a28-mid", "train/1a28.pdb.gz", {"dist": 150, "euler": {"x": 90, "y": 0, "z": 45}}),
    ("1ahsA-near", "train/1ahsA.pdb.gz", {"dist": 40, "euler": {"x": 10, "y": 200, "z": 5}}),
    ("6msm-far-pan", "train/6msm.pdb.gz", {"dist": 400, "euler": {"x": 0, "y": 90, "z": 0}, "pan": {"x": -60, "y": 40}}),
]


def _run(cmd: list[str]):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"command failed ({p.returncode}): {' '.join(cmd)}\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    return p


def _centroid(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean() + 0.5, ys.mean() + 0.5])  # pixel centres


def compare(structure: str, viewport: dict, workdir: Path) -> dict:
    if not BIN.is_file():
        raise FileNotFoundError(f"sketch CLI not found at {BIN}: run `cargo build --release` or set PROT2PROT_BIN")
    path = STRUCTURES / structure
    if not path.is_file():
        raise FileNotFoundError(f"structure not found: {path} (set PROT2PROT_STRUCTURES)")
    sketch, simple, scene, alpha = (workdir / n for n in ("sketch.png", "simple.png", "scene.json", "alpha.png"))
    _run([str(BIN), "sketch", str(path), "--viewport", json.dumps(viewport), "--size", str(SIZE),
          "--out", str(sketch), "--simple-out", str(simple), "--scene-out", str(scene)])
    _run(["nice", "-n", "10", sys.executable, str(RENDER), "--scene", str(scene), "--style", "mask",
          "--out", str(alpha), "--quiet"])
    sk = np.asarray(Image.open(sketch).convert("RGB")).max(axis=2)
    si = np.asarray(Image.open(simple).convert("RGB")).max(axis=2)
    al = np.asarray(Image.open(alpha).convert("L"))
    if sk.shape != al.shape or si.shape != al.shape:
        raise AssertionError(f"size mismatch: sketch {sk.shape}, simple {si.shape}, render {al.shape}")
    # Primary (the test): the full sketch's non-black mask vs every
    # pixel the render covers.
    sketch_mask = sk > 0
    render_mask = al > 0
    # Secondary: the simple sketch vs the render, both at half coverage.
    # Every sketch colour has a channel near 255 (R/G for C, N, O; blue =
    # depth for far atoms), so >= 128 is close to 50 % of the edge.
    half_sketch = si >= 128
    half_render = al >= 128
    return {
        "iou": _iou(sketch_mask, render_mask),
        "centroid_offset_px": float(np.linalg.norm(_centroid(sketch_mask) - _centroid(render_mask))),
        "sketch_px": int(sketch_mask.sum()),
        "render_px": int(render_mask.sum()),
        "iou_half_coverage": _iou(half_sketch, half_render),
        "centroid_half_coverage_px": float(np.linalg.norm(_centroid(half_sketch) - _centroid(half_render))),
        "atoms_drawn": json.loads(scene.read_text()).get("atoms_drawn"),
    }


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.logical_or(a, b).sum()
    if union == 0:
        raise AssertionError("both masks are empty")
    return float(np.logical_and(a, b).sum() / union)


@pytest.mark.parametrize("case_id,structure,viewport", CASES, ids=[c[0] for c in CASES])
def test_silhouette(case_id, structure, viewport):
    with tempfile.TemporaryDirectory(prefix="p2p_sil_") as tmp:
        r = compare(structure, viewport, Path(tmp))
    print(f"{case_id}: IoU {r['iou']:.4f}, centroid offset {r['centroid_offset_px']:.3f} px")
    assert r["iou"] >= IOU_MIN, f"{case_id}: IoU {r['iou']:.4f} < {IOU_MIN} ({r})"
    assert r["centroid_offset_px"] <= CENTROID_MAX_PX, f"{case_id}: centroid offset {r['centroid_offset_px']:.3f} px > {CENTROID_MAX_PX} ({r})"


def main(argv: list[str]) -> int:
    out_json = None
    if "--json" in argv:
        out_json = Path(argv[argv.index("--json") + 1])
    rows, ok = [], True
    print(f"{'case':<14} {'IoU':>7} {'centroid':>9} {'sketch px':>10} {'render px':>10} {'IoU(half)':>10} {'centroid':>9}")
    for case_id, structure, viewport in CASES:
        with tempfile.TemporaryDirectory(prefix="p2p_sil_") as tmp:
            r = compare(structure, viewport, Path(tmp))
        passed = r["iou"] >= IOU_MIN and r["centroid_offset_px"] <= CENTROID_MAX_PX
        ok &= passed
        rows.append({"case": case_id, "structure": structure, "viewport": viewport, "pass": passed, **r})
        print(f"{case_id:<14} {r['iou']:7.4f} {r['centroid_offset_px']:8.3f}px {r['sketch_px']:10d} {r['render_px']:10d} "
              f"{r['iou_half_coverage']:10.4f} {r['centroid_half_coverage_px']:8.3f}px {'ok' if passed else 'FAIL'}", flush=True)
    if out_json:
        out_json.write_text(json.dumps(rows, indent=1))
    print("PASS" if ok else "FAIL", f"(IoU >= {IOU_MIN}, centroid <= {CENTROID_MAX_PX} px, {SIZE}x{SIZE})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
