#!/usr/bin/env python3
"""Evaluate an exported generator on held-out structures.

    training/pix2pix/.venv/bin/python training/pix2pix/evaluate.py \
        --manifest /tmp/models/manifest.json --id chalk-512 --write-quality

Runs the ONNX model with Python onnxruntime on every view of the held-out
split (`test`, structures listed in training/dataset/holdout.txt), converts
the output to bytes exactly as the Rust CLI does, and compares it with the
teacher render: SSIM and PSNR (scikit-image, data_range 255, channels last),
overall, by camera distance (close < 100 Å <= mid < 250 Å <= far) and for
nucleic-acid views. Also times inference at 256/512/1024 (median of
--timing-runs runs after one warm-up).

Writes <out-dir>/report.json, <out-dir>/contact_sheet.png (sketch | teacher |
model | |model - teacher| x2, one row per chosen view: the closest, the
farthest, a nucleic acid if present, the median distance) and
<out-dir>/worst_views.png (the same columns for the 10 lowest-SSIM views).
--write-quality stores the summary in the manifest entry's `quality`.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import onnxruntime as ort
from PIL import Image, ImageDraw
from skimage.metrics import peak_signal_noise_ratio, structural_similarity
from tqdm import tqdm

from p2p import data as D
from p2p import fidelity as F
from p2p.paths import DEFAULT_EVAL_DIR
from p2p.sessions import BACKENDS, BackendUnavailable, make_session

PSNR_CAP = 100.0  # identical images have infinite PSNR, which JSON cannot hold


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--manifest", type=Path, help="manifest.json holding the model")
    ap.add_argument("--id", help="model id in --manifest")
    ap.add_argument("--model", type=Path, help="ONNX file (instead of --manifest/--id; needs --style and --size)")
    ap.add_argument("--style", choices=D.STYLES)
    ap.add_argument("--output", default="render", help="with --model: the graph output to measure")
    ap.add_argument("--sketch-version", default=None,
                    help="with --model: the sketch version it was trained on (default: the dataset's own)")
    ap.add_argument("--size", type=int, help="evaluation size (default: the model's first size)")
    ap.add_argument("--infer-size", type=int, default=None,
                    help="run the model on the sketch drawn at this size and resize its output to --size "
                         "(Lanczos), as the service serves sizes a model does not list (models::Scaling)")
    ap.add_argument("--data-dir", type=Path, default=D.DEFAULT_DATA_DIR)
    ap.add_argument("--split", default="test")
    ap.add_argument("--source-size", type=int, default=512)
    ap.add_argument("--cache-dir", type=Path, default=D.DEFAULT_CACHE_DIR)
    ap.add_argument("--sketch-resize", choices=("native", "downscale"), default="native")
    ap.add_argument("--bin", type=Path, default=D.DEFAULT_BIN)
    ap.add_argument("--max-views", type=int, default=None)
    ap.add_argument("--extra-split", default="nucleic",
                    help="also measure this split (new views of a training structure, e.g. the only RNA) and "
                         "report it apart; its views may fill the contact sheet's nucleic-acid row ('' = off)")
    ap.add_argument("--out-dir", type=Path, default=None, help="default ~/.cache/prot2prot/eval/<id>")
    ap.add_argument("--no-fidelity", dest="fidelity", action="store_false",
                    help="skip the sharpness, element-colour, blotch and checkerboard measures (faster)")
    ap.add_argument("--backend", choices=BACKENDS, default="cpu",
                    help="the path that runs the model (the service serves on openvino-bf16 where it can)")
    ap.add_argument("--against", choices=BACKENDS, default=None,
                    help="also run this backend on every view and report the SSIM between the two outputs "
                         "(e.g. --backend openvino-bf16 --against cpu: what bf16 changes)")
    ap.add_argument("--write-quality", action="store_true", help="store the results in the manifest entry")
    ap.add_argument("--threads", type=int, default=0, help="onnxruntime intra-op threads (0 = all cores)")
    ap.add_argument("--timing-sizes", default="256,512,1024", help="comma-separated; empty to skip")
    ap.add_argument("--timing-runs", type=int, default=5)
    ap.add_argument("--sheet-tile", type=int, default=256, help="tile size in the contact sheet")
    a = ap.parse_args(argv)
    if a.model is None and (a.manifest is None or a.id is None):
        ap.error("give --manifest and --id, or --model with --style and --size")
    if a.model is not None and (a.style is None or a.size is None):
        ap.error("--model needs --style and --size")
    if a.write_quality and (a.manifest is None or a.id is None):
        ap.error("--write-quality needs --manifest and --id")
    if a.timing_runs < 5:
        ap.error("--timing-runs must be at least 5")
    return a


def metrics(teacher: np.ndarray, model: np.ndarray) -> tuple[float, float]:
    ssim = structural_similarity(teacher, model, channel_axis=-1, data_range=255)
    if np.array_equal(teacher, model):
        return float(ssim), PSNR_CAP
    return float(ssim), min(PSNR_CAP, float(peak_signal_noise_ratio(teacher, model, data_range=255)))


def summary(rows: list[dict]) -> dict:
    if not rows:
        return {"n": 0}
    out = {"n": len(rows), "ssim": round(statistics.fmean(r["ssim"] for r in rows), 4),
           "psnr_db": round(statistics.fmean(r["psnr_db"] for r in rows), 2)}
    for key in ("sharpness_ratio", "checkerboard_ratio"):
        vals = [r[key] for r in rows if r.get(key) is not None]
        if vals:
            out[key] = round(statistics.fmean(vals), 3)
    if any("largest_blotch" in r for r in rows):
        out["blotch_views"] = sum(r.get("largest_blotch", 0) > F.BLOTCH_FRACTION for r in rows)
    if any("largest_phantom" in r for r in rows):
        out["phantom_views"] = sum(r.get("largest_phantom", 0) > F.PHANTOM_FRACTION for r in rows)
    shadows = [r["shadow_darkness"] for r in rows if r.get("shadow_darkness")]
    if shadows:
        out["shadow_ratio"] = round(sum(m for m, _ in shadows) / sum(t for _, t in shadows), 3)
        out["shadow_views"] = len(shadows)
    sums: dict[str, list[float]] = {}
    for r in rows:
        for g, (total, n) in r.get("element_error", {}).items():
            acc = sums.setdefault(g, [0.0, 0])
            acc[0] += total
            acc[1] += n
    if sums:
        out["element_colour_error"] = {g: {"mean": round(t / n, 2), "atoms": n}
                                       for g in F.ELEMENT_GROUPS if g in sums for t, n in [sums[g]]}
    return out


def contact_sheet(path: Path, picks: list[tuple[str, int]], rows: list[dict], images: dict, tile: int) -> None:
    cols = ("sketch", "teacher", "model", "|diff| x2")
    head = 18
    sheet = Image.new("RGB", (tile * 4, head + tile * len(picks)), "white")
    draw = ImageDraw.Draw(sheet)
    for c, name in enumerate(cols):
        draw.text((c * tile + 4, 3), name, fill="black")
    for r, (why, i) in enumerate(picks):
        sk, te, mo = images[i]
        diff = np.clip(np.abs(mo.astype(np.int16) - te.astype(np.int16)).max(-1) * 2, 0, 255).astype(np.uint8)
        tiles = [sk, te, mo, np.repeat(diff[..., None], 3, -1)]
        for c, t in enumerate(tiles):
            im = Image.fromarray(t)
            if im.size != (tile, tile):
                im = im.resize((tile, tile), Image.Resampling.LANCZOS)
            sheet.paste(im, (c * tile, head + r * tile))
        row = rows[i]
        label = f"{row['view']} {why}: {row['dist']:.0f} A  SSIM {row['ssim']:.3f}  PSNR {row['psnr_db']:.1f}"
        draw.rectangle((0, head + r * tile, 8 + 6 * len(label), head + r * tile + 13), fill="black")
        draw.text((3, head + r * tile + 1), label, fill="white")
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(path)


def timings(sess: ort.InferenceSession, output: str, sizes: list[int], runs: int) -> dict:
    out = {}
    rng = np.random.default_rng(0)
    for s in sizes:
        x = rng.uniform(-1, 1, (1, 3, s, s)).astype(np.float32)  # the cost does not depend on content
        sess.run([output], {"sketch": x})  # warm-up (allocations, kernel selection)
        ts = []
        for _ in range(runs):
            t0 = time.perf_counter()
            sess.run([output], {"sketch": x})
            ts.append(time.perf_counter() - t0)
        out[str(s)] = {"median_s": round(statistics.median(ts), 4), "min_s": round(min(ts), 4), "runs": runs}
        print(f"onnxruntime {s}x{s}: median {statistics.median(ts):.3f} s over {runs} runs")
    return out


def main(argv=None) -> int:
    args = parse_args(argv)
    manifest = entry = None
    if args.manifest is not None:
        manifest = json.loads(args.manifest.read_text())
        entry = next((m for m in manifest.get("models", []) if m.get("id") == args.id), None)
        if entry is None:
            print(f"error: no model {args.id!r} in {args.manifest}", file=sys.stderr)
            return 2
    if args.model is not None:
        model_path, style, model_id, output = args.model, args.style, args.id or args.model.stem, args.output
        version = args.sketch_version
        if version is None:
            print("note: --model without --sketch-version is fed the dataset's own sketch version",
                  file=sys.stderr)
    else:
        model_path, style, model_id = args.manifest.parent / entry["file"], entry["style"], entry["id"]
        output = entry.get("output", "render")  # a multi-style file has one output per style
        version = entry["sketch_version"]  # the model is fed the sketches it was trained on
    floor_shadow = bool(entry and entry.get("floor_shadow"))
    size = args.size or entry["sizes"][0]
    if not model_path.is_file():
        print(f"error: model file not found: {model_path}", file=sys.stderr)
        return 2
    out_dir = args.out_dir or DEFAULT_EVAL_DIR / (f"{model_id}-{size}" + (f"-from-{args.infer_size}" if args.infer_size else ""))
    try:
        views = D.list_views(args.data_dir, args.split, args.source_size, style)[: args.max_views]
        sk, tg = D.load_arrays(views, args.split, args.source_size, size, style, cache_dir=args.cache_dir,
                               sketch_resize=args.sketch_resize, binary=args.bin, version=version, progress=tqdm)
        sk_in = sk
        if args.infer_size:
            sk_in, _ = D.load_arrays(views, args.split, args.source_size, args.infer_size, style,
                                  cache_dir=args.cache_dir, sketch_resize=args.sketch_resize, binary=args.bin, version=version,
                                  progress=tqdm)
        try:
            train = {v.meta["structure"] for v in D.list_views(args.data_dir, "train", args.source_size, style)}
        except D.DataError:
            train = set()
    except D.DataError as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    overlap = sorted({v.meta["structure"] for v in views} & train)
    if overlap:
        print(f"warning: {len(overlap)} {args.split} structures also occur in train: {overlap[:5]}", file=sys.stderr)

    extra_views, esk, etg = [], None, None
    if args.extra_split and not args.infer_size:  # the extra split is for the model at its own size
        try:
            extra_views = D.list_views(args.data_dir, args.extra_split, args.source_size, style)
            esk, etg = D.load_arrays(extra_views, args.extra_split, args.source_size, size, style,
                                     cache_dir=args.cache_dir, sketch_resize=args.sketch_resize, binary=args.bin, version=version,
                                     progress=tqdm)
        except D.DataError:
            extra_views = []  # optional: not built at this size

    try:
        sess = make_session(model_path, args.backend, args.threads)
        other = make_session(model_path, args.against, args.threads) if args.against else None
    except BackendUnavailable as e:
        print(f"error: --backend/--against: {e}", file=sys.stderr)
        return 4  # as the Rust CLI for an execution provider it cannot use

    def measure(vs, sks, tgs, split, ins=None):
        ins = sks if ins is None else ins
        out_rows, out_images = [], []
        for i, v in enumerate(tqdm(vs, desc=f"{model_id} on {split}", unit="view")):
            x = D.to_tensor_np(np.asarray(ins[i]))
            out = D.to_image_np(sess.run([output], {"sketch": x})[0])
            teacher = np.asarray(tgs[i])
            if out.shape != teacher.shape:  # --infer-size: upscale the model's output
                out = np.asarray(Image.fromarray(out).resize(teacher.shape[1::-1], Image.LANCZOS))
            if floor_shadow:  # as the service serves the entry: the computed floor added to the render
                out = D.add_floor_shadow(v, out, args.bin)
            ssim, psnr = metrics(teacher, out)
            sketch = np.asarray(sks[i])
            out_rows.append({"view": v.id, "split": split, "structure": v.meta["structure"], "dist": round(v.dist, 2),
                             "bucket": v.bucket, "nucleic": D.is_nucleic(v), "ssim": round(ssim, 5),
                             "psnr_db": round(psnr, 3)})
            if args.fidelity:
                sharp = F.sharpness_ratio(out, teacher, sketch)
                checker = F.checkerboard_ratio(out, teacher)
                errs = F.atom_centre_errors(json.loads((v.dir / "scene.json").read_text()), out, teacher)
                out_rows[-1].update({
                    "sharpness_ratio": None if sharp is None else round(sharp, 4),
                    "checkerboard_ratio": None if checker is None else round(checker, 4),
                    "largest_blotch": round(F.largest_blotch(out, teacher), 5),
                    "largest_phantom": round(F.largest_phantom(out, teacher, sketch), 5),
                    "shadow_darkness": (None if (sd := F.shadow_darkness(out, teacher, sketch)) is None
                                        else [round(sd[0], 2), round(sd[1], 2)]),
                    "element_error": {g: [round(sum(e), 2), len(e)] for g, e in errs.items()},
                })
            if other is not None:
                alt = D.to_image_np(other.run([output], {"sketch": x})[0])
                out_rows[-1][f"ssim_vs_{args.against}"] = round(metrics(alt, out)[0], 5)
                out_rows[-1][f"mean_abs_vs_{args.against}"] = round(float(np.abs(alt.astype(np.int16) - out).mean()), 4)
            out_images.append((np.asarray(sks[i]), teacher, out))
        return out_rows, out_images

    rows, imgs = measure(views, sk, tg, args.split, sk_in)
    images = dict(enumerate(imgs))
    extra_rows, extra_imgs = measure(extra_views, esk, etg, args.extra_split) if extra_views else ([], [])

    # Contact-sheet rows: closest, farthest, a nucleic acid, median distance (distinct views).
    order = sorted(range(len(rows)), key=lambda i: (rows[i]["dist"], rows[i]["view"]))
    picks: list[tuple[str, int]] = []
    cands = [("closest", order[0]), ("farthest", order[-1])]
    nuc = [i for i in order if rows[i]["nucleic"]]
    if nuc:
        cands.append(("nucleic acid", nuc[len(nuc) // 2]))
    cands.append(("median distance", order[len(order) // 2]))
    for why, i in cands:
        if i not in [p[1] for p in picks]:
            picks.append((why, i))
    sheet_rows = list(rows)
    enuc = [j for j, r in enumerate(extra_rows) if r["nucleic"]]
    if not nuc and enuc:
        # No held-out nucleic acid exists: show a new view of the training RNA, labelled as such.
        j = enuc[0]
        sheet_rows.append(extra_rows[j])
        images[len(sheet_rows) - 1] = extra_imgs[j]
        picks.insert(2, (f"nucleic acid ({args.extra_split} split: structure seen in training)", len(sheet_rows) - 1))
    contact_sheet(out_dir / "contact_sheet.png", picks, sheet_rows, images, args.sheet_tile)

    sizes = [int(s) for s in args.timing_sizes.split(",") if s.strip()]
    quality = {
        "evaluated_with": "training/pix2pix/evaluate.py",
        "split": args.split, "size": size, "n_views": len(rows), "sketch_version": D.fed_version(views, version),
        **({"inferred_at": args.infer_size, "resize": "Lanczos (PIL)"} if args.infer_size else {}),
        "metric": "scikit-image SSIM (channel_axis=-1, data_range=255) and PSNR vs the teacher render",
        "backend": args.backend,
        **{k: v for k, v in summary(rows).items() if k != "n"},
        "by_distance": {name: summary([r for r in rows if r["bucket"] == name]) for name, _, _ in D.BUCKETS},
        "nucleic_acid": summary([r for r in rows if r["nucleic"]]),
    }
    if extra_rows:
        quality[f"{args.extra_split}_split"] = {
            **summary(extra_rows), "note": "new views of structures that are in the training split"}
    if other is not None:
        key = f"ssim_vs_{args.against}"
        vals = [r[key] for r in rows + extra_rows]
        quality[f"vs_{args.against}"] = {
            "ssim_min": min(vals), "ssim_mean": round(statistics.mean(vals), 5),
            "mean_abs_grey_max": max(r[f"mean_abs_vs_{args.against}"] for r in rows + extra_rows), "n": len(vals)}
        print(f"{args.backend} vs {args.against}: SSIM min {min(vals):.4f}, mean {statistics.mean(vals):.4f} "
              f"over {len(vals)} views")
    if sizes:
        quality["onnxruntime_python_s"] = timings(sess, output, sizes, args.timing_runs)
        quality["timing_machine"] = {"cpus": os.cpu_count(), "intra_op_threads": args.threads or "all"}
    worst = sorted(range(len(rows)), key=lambda i: (rows[i]["ssim"], rows[i]["view"]))[:10]
    quality["worst_views"] = [{k: rows[i][k] for k in ("view", "structure", "dist", "ssim")} for i in worst]
    # The failures, not a sample: where the next round should look.
    contact_sheet(out_dir / "worst_views.png", [(f"worst {k + 1} ({rows[i]['structure']})", i)
                                                 for k, i in enumerate(worst)], rows, images, args.sheet_tile * 3 // 4)
    report = {"model": model_id, "file": str(model_path), "quality": quality, "views": rows + extra_rows,
              "contact_sheet_rows": [{"why": w, "view": sheet_rows[i]["view"], "split": sheet_rows[i]["split"]}
                                     for w, i in picks]}
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"{model_id} on {args.split} ({len(rows)} views at {size}²): SSIM {quality['ssim']:.4f}, "
          f"PSNR {quality['psnr_db']:.2f} dB; " + ", ".join(
              f"{k} {v['ssim']:.3f}/{v['psnr_db']:.1f} (n={v['n']})" for k, v in quality["by_distance"].items() if v["n"]))
    if args.fidelity:
        print("  sharpness ratio {}, checkerboard ratio {}, blotch views {}, phantom views {}, shadow ratio {} "
              "({} views); colour error at atom centres: {}".format(
            quality.get("sharpness_ratio"), quality.get("checkerboard_ratio"), quality.get("blotch_views"),
            quality.get("phantom_views"), quality.get("shadow_ratio"), quality.get("shadow_views", 0),
            ", ".join(f"{g} {e['mean']} (n={e['atoms']})" for g, e in quality.get("element_colour_error", {}).items())))
    print(f"wrote {out_dir / 'report.json'}, {out_dir / 'contact_sheet.png'} and {out_dir / 'worst_views.png'}")

    if args.write_quality:
        # One model may serve several sizes: results are kept per evaluated size.
        q = entry.get("quality") if isinstance(entry.get("quality"), dict) else {}
        q = q if "by_size" in q else {}
        q.setdefault("by_size", {})[str(size)] = quality
        q["by_size"] = dict(sorted(q["by_size"].items(), key=lambda kv: int(kv[0])))
        entry["quality"] = q
        tmp = args.manifest.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(manifest, indent=2) + "\n")
        tmp.replace(args.manifest)
        print(f"stored the quality of {model_id!r} in {args.manifest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
