#!/usr/bin/env python3
"""What a fixed sharpening filter buys, and which frequency band holds a model's error.

    training/pix2pix/.venv/bin/python training/pix2pix/sharpen_probe.py \
        --manifest models/manifest.json --id chalk-512

Runs one manifest entry on the held-out split at its first size (as evaluate.py does) and scores,
by distance bucket, SSIM and the sharpness ratio of:
  * the render under an unsharp mask, out + k * (out - gauss(out, sigma)), for each --unsharp
    SIGMA:K: the yardstick a sharper model must beat, since it buys sharpness without learning;
  * two band swaps at --band-sigma: the teacher's low band with the model's detail, and the
    model's low band with the teacher's detail. Whichever lifts SSIM more holds more of the
    model's error (broad shading, fog and brightness, or fine detail).
--depth-bias also prints the model's mean luminance minus the teacher's by the sketch's blue
(depth) level, in steps of 16, over the close-ups and for each --view.
Nothing is written. README.md "What a sharpening filter buys".
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np
from scipy.ndimage import gaussian_filter
from skimage.metrics import structural_similarity
from tqdm import tqdm

from p2p import data as D
from p2p import fidelity as F
from p2p.sessions import make_session

BUCKETS = ("all", "close", "mid", "far")
DEPTH_BINS = 16  # blue levels 0-15, 16-31, ...


def sigma_k(text: str) -> tuple[float, float]:
    try:
        s, k = (float(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected SIGMA:K (e.g. 1:0.5), got {text!r}") from None
    if s <= 0 or k < 0:
        raise argparse.ArgumentTypeError(f"SIGMA must be > 0 and K >= 0, got {text!r}")
    return s, k


def blur(img: np.ndarray, sigma: float) -> np.ndarray:
    return gaussian_filter(img, sigma=(sigma, sigma, 0))  # per channel, not across channels


def to_u8(img: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)  # as a served PNG would hold it


def ssim(a: np.ndarray, b: np.ndarray) -> float:
    return float(structural_similarity(a, b, channel_axis=-1, data_range=255))  # evaluate.py's


def add_depth_bias(acc: np.ndarray, model: np.ndarray, teacher: np.ndarray, sketch: np.ndarray) -> None:
    """Adds [pixels, sum of luma(model) - luma(teacher)] per blue bin over the atoms (sketch non-black)."""
    atoms = sketch.max(-1) > 0
    bins = sketch[..., 2][atoms].astype(np.int64) * DEPTH_BINS // 256
    diff = (F.luma(model) - F.luma(teacher))[atoms]
    acc[:, 0] += np.bincount(bins, minlength=DEPTH_BINS)
    acc[:, 1] += np.bincount(bins, weights=diff, minlength=DEPTH_BINS)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifest", type=Path, required=True)
    ap.add_argument("--id", required=True, help="model id in --manifest")
    ap.add_argument("--unsharp", type=sigma_k, action="append", default=None, metavar="SIGMA:K",
                    help="unsharp masks to score (repeatable; default 1:0.25, 1:0.5, 1:1, 2:0.5)")
    ap.add_argument("--band-sigma", type=float, default=3.0, help="Gaussian sigma that splits low band from detail")
    ap.add_argument("--data-dir", type=Path, default=D.DEFAULT_DATA_DIR)
    ap.add_argument("--split", default="test")
    ap.add_argument("--max-views", type=int, default=None)
    ap.add_argument("--threads", type=int, default=0, help="onnxruntime intra-op threads (0 = all cores)")
    ap.add_argument("--depth-bias", action="store_true", help="luminance bias by sketch depth (close-ups, --view)")
    ap.add_argument("--view", action="append", default=[], metavar="ID", help="with --depth-bias: a view of its own")
    a = ap.parse_args(argv)
    masks = a.unsharp or [(1.0, 0.25), (1.0, 0.5), (1.0, 1.0), (2.0, 0.5)]
    if a.band_sigma <= 0:
        ap.error("--band-sigma must be > 0")
    if a.view and not a.depth_bias:
        ap.error("--view is for --depth-bias")

    entry = next((m for m in json.loads(a.manifest.read_text()).get("models", []) if m.get("id") == a.id), None)
    if entry is None:
        print(f"error: no model {a.id!r} in {a.manifest}", file=sys.stderr)
        return 2
    if entry.get("floor_shadow"):
        print(f"error: {a.id} is a computed-floor entry; probe the entry it was made from", file=sys.stderr)
        return 2
    size = entry["sizes"][0]
    try:
        views = D.list_views(a.data_dir, a.split, size, entry["style"])[: a.max_views]
        sk, tg = D.load_arrays(views, a.split, size, size, entry["style"], version=entry["sketch_version"],
                               progress=tqdm)
    except D.DataError as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    sess = make_session(a.manifest.parent / entry["file"], "cpu", a.threads)
    output = entry.get("output", "render")

    cols = ["model"] + [f"unsharp {s:g}:{k:g}" for s, k in masks] + ["teacher's low band", "teacher's detail"]
    rows = []  # (bucket, {column: (ssim, sharpness)})
    bias = {}  # "close" or a view id -> per blue bin [pixels, sum of model - teacher luminance]
    for i, v in enumerate(tqdm(views, desc=f"{a.id} on {a.split}", unit="view")):
        sketch, teacher = np.asarray(sk[i]), np.asarray(tg[i])
        out = D.to_image_np(sess.run([output], {"sketch": D.to_tensor_np(sketch)})[0]).astype(np.float64)
        t = teacher.astype(np.float64)
        blurred = {s: blur(out, s) for s in {s for s, _ in masks} | {a.band_sigma}}  # each sigma once
        lo_out, lo_t = blurred[a.band_sigma], blur(t, a.band_sigma)
        imgs = [out] + [out + k * (out - blurred[s]) for s, k in masks]
        imgs += [lo_t + (out - lo_out), lo_out + (t - lo_t)]
        scores = {}
        for c, im in zip(cols, imgs):
            u8 = to_u8(im)
            scores[c] = (ssim(u8, teacher), F.sharpness_ratio(u8, teacher, sketch))
        rows.append((v.bucket, scores))
        if a.depth_bias:
            keys = (["close"] if v.bucket == "close" else []) + ([v.id] if v.id in a.view else [])
            for key in keys:
                add_depth_bias(bias.setdefault(key, np.zeros((DEPTH_BINS, 2))), out, teacher, sketch)

    print(f"{a.id} on {len(views)} {a.split} views at {size}²: SSIM / sharpness ratio "
          f"(band swaps at sigma {a.band_sigma:g})")
    print("| | " + " | ".join(f"{b} (n)" for b in BUCKETS) + " |")
    print("|---" * (len(BUCKETS) + 1) + "|")
    for c in cols:
        cells = []
        for b in BUCKETS:
            sel = [r for bucket, r in rows if b in ("all", bucket)]
            sharp = [r[c][1] for r in sel if r[c][1] is not None]
            cells.append(f"{statistics.fmean(r[c][0] for r in sel):.4f} / "
                         f"{statistics.fmean(sharp) if sharp else float('nan'):.3f} ({len(sel)})" if sel else "–")
        print(f"| {c} | " + " | ".join(cells) + " |")
    for key, acc in bias.items():
        print(f"luminance bias (model - teacher) by sketch blue, {key}: " + "  ".join(
            f"{b * 256 // DEPTH_BINS}-{(b + 1) * 256 // DEPTH_BINS - 1}: {t / n:+.1f} ({int(n)} px)"
            for b, (n, t) in enumerate(acc) if n))
    missing = sorted(set(a.view) - set(bias))
    if missing:
        print(f"note: --view not in the split: {', '.join(missing)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
