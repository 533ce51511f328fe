#!/usr/bin/env python3
"""The teacher against itself: how much of a generator's error is the teacher's sampling noise.

Cycles with 12 samples and OIDN leaves noise that no generator can predict
from a sketch. This re-renders held-out views with another sampling seed
(the view's render_seed + --seed-offset; the same seed reproduces the dataset
image bit for bit) and scores that render against the dataset's with
evaluate.py's own measures: SSIM, PSNR, the sharpness ratio, colour error at
atom centres, blotches, by distance bucket. A model that learnt the teacher
exactly would score about this well against one sample (better, in fact: it
would predict the mean, without noise of its own). The sharpness of the
two-seed mean, over one sample's, says how much of the teacher's fine detail
(mean |Laplacian|) is noise: detail an L1 or SSIM generator never draws.

    training/pix2pix/.venv/bin/python training/pix2pix/teacher_noise.py --per-bucket 12

Renders are kept under --out-dir/<split>/<view>/ (a rerun reuses them), and
the summary goes to --out-dir/report.json.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image
from tqdm import tqdm

from evaluate import metrics, summary
from p2p import data as D
from p2p import fidelity as F
from p2p.paths import CACHE, REPO

TEACHER_PY = REPO / "training" / ".venv" / "bin" / "python"
RENDER = REPO / "training" / "teacher" / "render.py"


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--data-dir", type=Path, default=D.DEFAULT_DATA_DIR)
    ap.add_argument("--split", default="test")
    ap.add_argument("--size", type=int, default=512, help="the views' size (renders are made at it)")
    ap.add_argument("--styles", default="simple_surf,chalk", help="comma-separated")
    ap.add_argument("--per-bucket", type=int, default=12, help="views per distance bucket (the first by id)")
    ap.add_argument("--seed-offset", type=int, default=1, help="added to each view's render_seed (not 0)")
    ap.add_argument("--threads", type=int, default=1, help="teacher render threads")
    ap.add_argument("--out-dir", type=Path, default=CACHE / "teacher-noise")
    a = ap.parse_args(argv)
    if a.seed_offset == 0:
        ap.error("--seed-offset 0 re-renders the dataset's own image (bit for bit)")
    if a.per_bucket < 1:
        ap.error("--per-bucket must be at least 1")
    return a


def pick(views: list[D.View], per_bucket: int) -> list[D.View]:
    out = []
    for name, _, _ in D.BUCKETS:
        out += [v for v in views if v.bucket == name][:per_bucket]
    return out


def render_other(view: D.View, styles: tuple[str, ...], out: Path, offset: int, threads: int) -> None:
    if all((out / f"{s}.png").is_file() for s in styles):
        return
    out.mkdir(parents=True, exist_ok=True)
    cmd = [str(TEACHER_PY), str(RENDER), "--scene", str(view.dir / "scene.json"), "--style", ",".join(styles),
           "--out", str(out / "{style}.png"), "--seed", str(view.meta["render_seed"] + offset),
           "--threads", str(threads), "--quiet"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"teacher render failed for view {view.id}: {p.stderr.strip()[-1000:]}")


def main(argv=None) -> int:
    a = parse_args(argv)
    try:
        styles = D.parse_styles(a.styles)
        views = pick(D.list_views(a.data_dir, a.split, a.size, styles), a.per_bucket)
    except D.DataError as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    for v in tqdm(views, desc=f"teacher at seed +{a.seed_offset}", unit="view"):
        render_other(v, styles, a.out_dir / a.split / v.id, a.seed_offset, a.threads)
    report = {"tool": "training/pix2pix/teacher_noise.py", "split": a.split, "size": a.size,
              "seed_offset": a.seed_offset, "views": [v.id for v in views], "styles": {}}
    for style in styles:
        sk, tg = D.load_arrays(views, a.split, a.size, a.size, style)
        rows = []
        for i, v in enumerate(views):
            teacher, sketch = np.asarray(tg[i]), np.asarray(sk[i])
            other = np.asarray(Image.open(a.out_dir / a.split / v.id / f"{style}.png").convert("RGB"))
            ssim, psnr = metrics(teacher, other)
            mean2 = ((teacher.astype(np.uint16) + other) // 2).astype(np.uint8)
            errs = F.atom_centre_errors(json.loads((v.dir / "scene.json").read_text()), other, teacher)
            rows.append({"view": v.id, "bucket": v.bucket, "ssim": ssim, "psnr_db": psnr,
                         "sharpness_ratio": F.sharpness_ratio(other, teacher, sketch),
                         "mean_sharpness": F.sharpness_ratio(mean2, teacher, sketch),
                         "largest_blotch": F.largest_blotch(other, teacher),
                         "element_error": {g: [sum(e), len(e)] for g, e in errs.items()}})

        def with_mean(rs):
            out = summary(rs)
            vals = [r["mean_sharpness"] for r in rs if r["mean_sharpness"] is not None]
            if vals:
                out["two_seed_mean_sharpness_ratio"] = round(float(np.mean(vals)), 3)
            return out

        report["styles"][style] = {"all": with_mean(rows),
                                   **{b: with_mean([r for r in rows if r["bucket"] == b]) for b, _, _ in D.BUCKETS}}
    a.out_dir.mkdir(parents=True, exist_ok=True)
    (a.out_dir / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"teacher (seed +{a.seed_offset}) against the dataset's teacher render, {len(views)} {a.split} views "
          f"at {a.size}²:")
    print("| style | bucket | views | SSIM | PSNR | sharpness | two-seed mean sharpness | blotch views | "
          "colour error C / N / O / S / P |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---|")
    for style, parts in report["styles"].items():
        for bucket, s in parts.items():
            col = s.get("element_colour_error", {})
            colours = " / ".join(f"{col[g]['mean']:.1f}" if g in col else "–" for g in ("C", "N", "O", "S", "P"))
            print(f"| {style} | {bucket} | {s['n']} | {s['ssim']:.4f} | {s['psnr_db']:.2f} dB | "
                  f"{s.get('sharpness_ratio', float('nan')):.3f} | {s.get('two_seed_mean_sharpness_ratio', float('nan')):.3f} | "
                  f"{s.get('blotch_views', 0)} | {colours} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
