#!/usr/bin/env python3
"""Export a trained generator to ONNX, make its golden files, and write its
entry into a models manifest (other entries are kept).

    training/pix2pix/.venv/bin/python training/pix2pix/export.py \
        --checkpoint ~/.cache/prot2prot/runs/chalk-512 --manifest /tmp/models/manifest.json

Writes next to the manifest: <id>.onnx, <id>.golden-in.png (a real sketch
crop), <id>.golden-out.npy (float32 NCHW output of Python onnxruntime
1.31.1, the runtime the Rust CLI loads). The graph takes `sketch`
[N, 3, H, W] float32 (pixel/127.5 - 1) with dynamic N, H, W (H, W multiples
of 128) and returns `render` (tanh, in [-1, 1]).

A multi-style generator (train.py --style all) becomes one graph per style
(<id>.onnx, its output named after the style) that computes only that
style's head, and one external data file <all-id>.weights holding the
weights every graph uses, once (p2p/split_graph.py: ONNX Runtime runs every
node of a graph whatever output is asked for, so one graph with three heads
made each render pay for three); each entry names its graph and the
weights. --id is then a template, default '{style}-<size>'; the weights
file and the golden input are named after it with style 'all'.

The Rust loader refuses a model whose sha256, sketch version or golden
output (max |diff| > tolerance) does not match, so the entry is written
only after the exported file has passed the same check here.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import warnings
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import torch
from onnx import TensorProto, helper, numpy_helper
from PIL import Image

from p2p import data as D
from p2p.bf16 import measure as measure_bf16
from p2p.checkpoint import CheckpointError
from p2p.checkpoint import load as load_checkpoint
from p2p.paths import sha256
from p2p.networks import build_generator
from p2p.sessions import BackendUnavailable, make_session
from p2p.split_graph import SplitError, split_file, weights_name

OPSET = 17
# Known, harmless messages of the TorchScript exporter: dynamo=False is chosen on
# purpose; instance norm always uses the input's statistics (no running stats), which
# is what "train=True" means; the strided-Slice note only skips an optimisation.
for _msg in ("You are using the legacy TorchScript-based ONNX export", "ONNX export mode is set to TrainingMode.EVAL",
             "Constant folding - Only steps=1"):
    warnings.filterwarnings("ignore", message=_msg)
DISPLAY_NAMES = {"simple_surf": "Simple Surface", "chalk": "Chalky", "chalk_shadow": "Chalky Shadow"}
DESCRIPTIONS = {
    "simple_surf": "Glossy space-filling surface in element colours (C silver, O red, N blue, S yellow, "
                   "P orange), soft studio HDRI lighting, ambient occlusion, fade-to-white fog and depth of field.",
    "chalk": "Matte white chalk-like surface, soft key, fill and rim studio lights, ambient occlusion, "
             "fade-to-white fog and depth of field.",
    "chalk_shadow": "Chalky (matte white, studio lights, ambient occlusion, fog, depth of field) standing on "
                    "an over-exposed white floor that catches the molecule's soft grey shadow.",
}
MANIFEST_FORMAT = "prot2prot-models"


class ExportError(Exception):
    pass


def run_ort(path: Path, x: np.ndarray, outputs: list[str]) -> list[np.ndarray]:
    return make_session(path).run(outputs, {"sketch": x})


class PerStyle(torch.nn.Module):
    """A multi-style generator's output split into one RGB tensor per style (the graph's named outputs)."""

    def __init__(self, G: torch.nn.Module, n: int):
        super().__init__()
        self.G, self.n = G, n

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, ...]:
        y = self.G(x)
        return tuple(y[:, 3 * k:3 * k + 3] for k in range(self.n))


def to_fp16_weights(src: Path, dst: Path) -> None:
    """Stores float32 initializers as float16, each followed by a Cast back to
    float32 at load (ONNX Runtime folds the casts once per session)."""
    m = onnx.load(str(src))
    g = m.graph
    casts, keep = [], []
    for init in g.initializer:
        if init.data_type == TensorProto.FLOAT and np.prod(init.dims) > 16:
            a = numpy_helper.to_array(init).astype(np.float16)
            keep.append(numpy_helper.from_array(a, init.name + "__fp16"))
            casts.append(helper.make_node("Cast", [init.name + "__fp16"], [init.name], to=TensorProto.FLOAT))
        else:
            keep.append(init)
    del g.initializer[:]
    g.initializer.extend(keep)
    nodes = casts + list(g.node)
    del g.node[:]
    g.node.extend(nodes)
    onnx.checker.check_model(m)
    onnx.save(m, str(dst))


def pick_golden(ck: dict, args) -> tuple[np.ndarray, str]:
    """A crop of a real sketch at the model's size: the held-out view whose crop
    around the molecule's centre is most covered (deterministic)."""
    if args.golden_sketch is not None:
        img = np.asarray(Image.open(args.golden_sketch).convert("RGB"))
        src = str(args.golden_sketch)
    else:
        info = ck["data"]
        data_dir = Path(args.data_dir or info["data_dir"])
        cfg = ck["config"]
        views, arrays = None, None
        for split in (info["val_split"], info["split"]):
            try:
                style = D.parse_styles(cfg["style"])[0]  # any of them: only the sketches are used
                views = D.list_views(data_dir, split, info["source_size"], style)[:64]
                sk, _ = D.load_arrays(views, split, info["source_size"], info["size"], style,
                                      cache_dir=Path(args.cache_dir or cfg["cache_dir"]),
                                      sketch_resize=cfg["sketch_resize"], binary=Path(args.bin or cfg["bin"]),
                                      version=info["sketch_version"])
                arrays = sk
                break
            except D.DataError:
                continue
        if arrays is None:
            raise ExportError(f"no sketches under {data_dir} for the golden input; pass --golden-sketch PNG")
        best = None
        for i in range(len(views)):
            crop = crop_centre(np.asarray(arrays[i]), args.golden_size)
            cover = float((crop.max(-1) > 0).mean())
            if best is None or cover > best[0] + 1e-9:
                best = (cover, i, crop)
        _, i, img = best
        src = f"{split}/{info['source_size']}/views/{views[i].id} at {info['size']}"
    crop = crop_centre(img, args.golden_size)
    return crop, src


def crop_centre(img: np.ndarray, size: int) -> np.ndarray:
    h, w = img.shape[:2]
    if h < size or w < size:
        raise ExportError(f"golden sketch {w}x{h} is smaller than --golden-size {size}")
    mask = img.max(-1) > 0
    if mask.any():
        ys, xs = np.nonzero(mask)
        cy, cx = int(round(ys.mean())), int(round(xs.mean()))
    else:
        cy, cx = h // 2, w // 2
    y0 = min(max(cy - size // 2, 0), h - size)
    x0 = min(max(cx - size // 2, 0), w - size)
    return np.ascontiguousarray(img[y0:y0 + size, x0:x0 + size])


def chain_totals(ck: dict) -> dict:
    """Steps and training time summed over the warm-start chain (train.py's nested init records)."""
    steps, wall, init = ck["step"], ck["wall_s"], ck.get("init")
    while init:
        steps, wall, init = steps + init["step"], wall + init["wall_s"], init.get("initialised_from")
    return {"total_steps": steps, "total_train_wall_s": round(wall, 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--checkpoint", type=Path, required=True, help="checkpoint file, or a run directory (latest)")
    ap.add_argument("--manifest", type=Path, required=True, help="manifest.json to create or update")
    ap.add_argument("--id", default=None, help="model id (default <style>-<size>); for a multi-style generator a "
                    "template with {style}, e.g. '{style}-512'")
    ap.add_argument("--sizes", default=None, help="comma-separated sizes served (default: the training size)")
    ap.add_argument("--description", default=None)
    ap.add_argument("--scale-step", type=int, default=None,
                    help="also serve multiples of this above the smallest size, where the quality measured "
                         "there (evaluate.py --write-quality at that size) reaches --scale-min-ssim")
    ap.add_argument("--scale-min-ssim", type=float, default=None, help="with --scale-step")
    ap.add_argument("--fp16-weights", action="store_true",
                    help="store weights as float16 if the output stays within --fp16-tolerance of float32")
    # Half a grey level: one 8-bit step is 2/255 in the model's [-1, 1] output.
    ap.add_argument("--fp16-tolerance", type=float, default=1 / 255,
                    help="max |diff| of the float16-weight model's output vs float32 on the golden input")
    ap.add_argument("--tolerance", type=float, default=1e-4, help="golden check tolerance written to the manifest")
    ap.add_argument("--golden-size", type=int, default=128, help="golden crop size (multiple of 128)")
    ap.add_argument("--golden-sketch", type=Path, default=None, help="sketch PNG for the golden input "
                    "(default: a held-out sketch of the training data)")
    ap.add_argument("--data-dir", default=None, help="default: the checkpoint's")
    ap.add_argument("--cache-dir", default=None, help="default: the checkpoint's")
    ap.add_argument("--bin", default=None, help="prot2prot CLI (default: the checkpoint's)")
    args = ap.parse_args(argv)
    try:
        return export(args)
    except (ExportError, CheckpointError, D.DataError, SplitError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1


def export(args) -> int:
    stage: list[Path] = []
    try:
        return _export(args, stage)
    finally:  # a failed export leaves models/ as it was
        for d in stage:
            shutil.rmtree(d, ignore_errors=True)


def _export(args, stage: list[Path]) -> int:
    ck, ck_path = load_checkpoint(args.checkpoint.expanduser())
    cfg, arch = ck["config"], ck["arch"]
    multiple = 2 ** arch["num_downs"]
    if args.golden_size % multiple:
        raise ExportError(f"--golden-size must be a multiple of {multiple}")
    size = cfg["size"]
    styles = list(arch.get("styles") or [cfg["style"]])
    multi = len(styles) > 1
    template = args.id or ("{style}" + f"-{size}")
    if multi and "{style}" not in template:
        raise ExportError(f"a generator of {len(styles)} styles needs --id with '{{style}}' in it, got {template!r}")
    ids = {st: template.format(style=st) for st in styles}
    # A --tune-heads run changed only those styles' heads: only their entries and graphs are written,
    # and the trunk's weights file and the golden input must come out as the ones already there.
    tuned = cfg.get("tune_heads")
    write = [st for st in styles if not tuned or st in tuned.split(",")]
    outputs = {st: st if multi else "render" for st in styles}
    stem = template.format(style="all") if multi else ids[styles[0]]
    sizes = [int(s) for s in args.sizes.split(",")] if args.sizes else [size]
    if any(s % multiple for s in sizes):
        raise ExportError(f"every size must be a multiple of {multiple}: {sizes}")
    final_dir = args.manifest.parent
    final_dir.mkdir(parents=True, exist_ok=True)
    # Everything is written and checked in a folder of its own (graphs name their weights file relative
    # to themselves), and moved beside the manifest only once every check has passed.
    out_dir = final_dir / f".export-{stem}.tmp"
    shutil.rmtree(out_dir, ignore_errors=True)
    out_dir.mkdir()
    stage.append(out_dir)
    onnx_path = out_dir / f"{stem}.onnx"
    gin_path = out_dir / f"{stem}.golden-in.png"
    gout_paths = {st: out_dir / f"{ids[st]}.golden-out.npy" for st in styles}
    names = [outputs[st] for st in styles]

    G = build_generator(arch)
    G.load_state_dict(ck["G"])
    net = PerStyle(G, len(styles)) if multi else G
    # No dropout: the exported generator is deterministic. (The exporter restores the wrapper's mode, and
    # with it G's, afterwards: the wrapper must be in eval mode too.)
    net.eval()

    shared_golden = final_dir / gin_path.name
    if tuned and args.golden_sketch is None and shared_golden.is_file():
        # The other styles' entries check against this input: the tuned heads join them on it (copied,
        # not re-encoded, so it stays the same bytes whatever Pillow writes).
        shutil.copyfile(shared_golden, gin_path)
        golden = np.asarray(Image.open(gin_path).convert("RGB"))
        golden_src = f"{shared_golden.name}, the golden input of the entries whose trunk it shares"
    else:
        golden, golden_src = pick_golden(ck, args)
        Image.fromarray(golden).save(gin_path)
    # Re-read the PNG so the tensor is exactly what the Rust loader will build.
    x = D.to_tensor_np(np.asarray(Image.open(gin_path).convert("RGB")))

    tmp32 = onnx_path.with_suffix(".fp32.tmp.onnx")
    dyn = {0: "batch", 2: "height", 3: "width"}
    with torch.no_grad():
        torch.onnx.export(net, torch.zeros(1, 3, size, size), str(tmp32), dynamo=False, opset_version=OPSET,
                          input_names=["sketch"], output_names=names, do_constant_folding=True,
                          dynamic_axes={"sketch": dyn, **{n: dyn for n in names}})
        ref = G(torch.from_numpy(x)).numpy()
    onnx.checker.check_model(onnx.load(str(tmp32)))
    y32 = np.concatenate(run_ort(tmp32, x, names), axis=1)
    torch_diff = float(np.abs(y32 - ref).max())
    print(f"onnxruntime vs torch on the golden input ({golden.shape[1]}x{golden.shape[0]}): max |diff| {torch_diff:.2e}")
    if not torch_diff < 1e-3:
        raise ExportError(f"exported graph disagrees with torch by {torch_diff} (> 1e-3)")

    weights = "float32"
    if args.fp16_weights:
        tmp16 = onnx_path.with_suffix(".fp16.tmp.onnx")
        to_fp16_weights(tmp32, tmp16)
        d16 = float(np.abs(np.concatenate(run_ort(tmp16, x, names), axis=1) - y32).max())
        if d16 <= args.fp16_tolerance:
            print(f"float16 weights: max |diff| vs float32 {d16:.2e} <= {args.fp16_tolerance}: keeping float16")
            tmp16.replace(tmp32)
            weights = "float16 (Cast to float32 at load)"
        else:
            print(f"float16 weights: max |diff| vs float32 {d16:.2e} > {args.fp16_tolerance}: keeping float32")
            tmp16.unlink()
    tmp32.replace(onnx_path)
    files, external = {st: onnx_path for st in styles}, None
    if multi:
        whole = run_ort(onnx_path, x, names)
        weights_path = out_dir / weights_name(stem)
        files = {st: out_dir / f"{ids[st]}.onnx" for st in styles}
        split_file(onnx_path, {outputs[st]: files[st] for st in styles}, weights_path)
        onnx_path.unlink()
        external = {"file": weights_path.name, "sha256": sha256(weights_path)}
        for st, y in zip(styles, whole):
            if not np.array_equal(run_ort(files[st], x, [outputs[st]])[0], y):
                raise ExportError(f"{files[st].name} disagrees with the graph it was split from")

    ys = [run_ort(files[st], x, [outputs[st]])[0] for st in styles]
    if not all(np.array_equal(y, run_ort(files[st], x, [outputs[st]])[0]) for st, y in zip(styles, ys)):
        raise ExportError("onnxruntime output is not reproducible between two sessions")
    for st, y in zip(styles, ys):
        np.save(gout_paths[st], y.astype(np.float32))
    for s in sorted(set(sizes) | {size}):  # dynamic H/W really work at every served size
        z = np.zeros((1, 3, s, s), np.float32)
        shapes = {run_ort(files[st], z, [outputs[st]])[0].shape for st in styles}
        if shapes != {(1, 3, s, s)}:
            raise ExportError(f"model outputs at {s}x{s} have shapes {sorted(shapes)}")

    # The bf16 fast path (OpenVINO EP) gets a tolerance measured on the golden input, per output;
    # where neither the plugin nor OpenVINO alone runs bf16, none (the service then serves the model in f32 only).
    bf16 = {}
    try:
        for st in styles:
            bf16[st] = measure_bf16(files[st], gin_path, gout_paths[st], outputs[st])
            m = bf16[st].pop("measured")
            print(f"OpenVINO bf16 on the golden input ({outputs[st]}): max |diff| {m['max_abs']:.4f}, "
                  f"mean {m['mean_abs'] * 127.5:.3f} grey levels ({m['engine']})")
    except BackendUnavailable as e:
        bf16 = {}
        print(f"warning: no bf16 tolerance recorded ({e}): the service serves {', '.join(ids.values())} in f32 "
              f"only until `bf16_tolerance.py --models {final_dir}` runs on a CPU with AMX or AVX512-BF16; "
              f"tests/reference.rs refuses shipped models without one on CPUs the plugin serves",
              file=sys.stderr)
    digests = {st: sha256(files[st]) for st in styles}
    spe = ck["schedule"]["steps_per_epoch"]
    provenance = {
        "trainer": "training/pix2pix/train.py (pix2pix, Isola et al. 2017, as in Durrant 2022)",
        "checkpoint": ck_path.name,
        "steps": ck["step"],
        "epochs": round(ck["step"] / spe, 3),
        "planned_steps": ck["schedule"]["const_steps"] + ck["schedule"]["decay_steps"],
        "train_wall_s": round(ck["wall_s"], 1),
        # A warm start (e.g. the same style trained at 256² first): its steps and time add to the above.
        "initialised_from": ck.get("init"),
        **chain_totals(ck),
        "device": cfg["device"], "bf16": cfg["bf16"],
        "data": {k: ck["data"].get(k) for k in ("n_train", "view_ids", "n_val", "split", "val_split",
                                                "source_size", "size", "sketch_resize")},
        "hyperparameters": {"generator": f"unet_{multiple}", **arch, "norm": "instance", "ndf": cfg["ndf"],
                            "discriminator": "patchgan_70" if cfg.get("lambda_gan", 1.0) > 0 else None,
                            "gan_loss": "vanilla" if cfg.get("lambda_gan", 1.0) > 0 else None,
                            "lambda_gan": cfg.get("lambda_gan", 1.0),
                            "lambda_ssim": cfg.get("lambda_ssim", 0.0),
                            "lambda_grad": cfg.get("lambda_grad", 0.0),
                            "lambda_rare": cfg.get("lambda_rare", 0.0),
                            "tune_heads": cfg.get("tune_heads"),
                            "batch_size": cfg["batch_size"], "lr": cfg["lr"], "beta1": cfg["beta1"],
                            "lambda_l1": cfg["lambda_l1"], "epochs_const": cfg["epochs"],
                            "epochs_decay": cfg["epochs_decay"], "jitter": cfg["jitter"], "flips": False,
                            "seed": cfg["seed"]},
        "git_commit": ck.get("git_commit"),
        "export_git_commit": D.git_commit(),
        "torch": ck.get("torch"), "onnx_opset": OPSET, "onnxruntime": ort.__version__, "weights": weights,
        "golden_source": golden_src,
    }

    if tuned:
        _check_tuned_export(tuned, final_dir, args.manifest, external, gin_path,
                            {st: (ids[st], gout_paths[st].name, y) for st, y in zip(styles, ys) if st not in write})
        for st in styles:
            if st not in write:  # their graphs and golden outputs stay as shipped
                files[st].unlink()
                gout_paths[st].unlink()
    if args.manifest.is_file():
        manifest = json.loads(args.manifest.read_text())
        if manifest.get("format") != MANIFEST_FORMAT or manifest.get("version") != 1:
            raise ExportError(f"{args.manifest}: not a {MANIFEST_FORMAT} version 1 manifest")
    else:
        manifest = {"format": MANIFEST_FORMAT, "version": 1, "models": []}
    if args.scale_step and (args.scale_step % multiple or args.scale_min_ssim is None):
        raise ExportError(f"--scale-step must be a multiple of {multiple}, with --scale-min-ssim")
    models = manifest.setdefault("models", [])
    for st in write:
        entry = {
            "id": ids[st],
            "style": st,
            "display_name": DISPLAY_NAMES[st],
            "description": args.description or DESCRIPTIONS[st],
            "sizes": sizes,
            "file": files[st].name,
            "sha256": digests[st],
            **({"external_data": external} if external else {}),
            "input": "sketch",
            "output": outputs[st],
            "sketch_version": ck["data"]["sketch_version"],
            "golden": {"input": gin_path.name, "output": gout_paths[st].name, "tolerance": args.tolerance,
                       **({"bf16": bf16[st]} if st in bf16 else {})},
            "provenance": {**provenance, **({"styles": styles} if multi else {})},
            "quality": {},
        }
        if args.scale_step:
            entry["scaling"] = {"multiple_of": args.scale_step, "min_ssim": args.scale_min_ssim}
        old = next((m for m in models if m.get("id") == ids[st]), None)
        if old is not None and (old.get("sha256"), old.get("external_data")) == (digests[st], external):
            entry["quality"] = old.get("quality", {})  # same weights: the measured quality still holds
        if old is not None:
            models[models.index(old)] = entry
        else:
            models.append(entry)
        print(f"{'updated' if old else 'added'} {ids[st]!r} (output {outputs[st]!r}) in {args.manifest}")
    if tuned:
        print(f"kept the entries and graphs of {', '.join(ids[st] for st in styles if st not in write)} "
              f"(--tune-heads {tuned}: their weights did not change)")
    for p in sorted(out_dir.iterdir()):  # every check passed: into place, then the manifest names them
        p.replace(final_dir / p.name)
    tmp = args.manifest.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    tmp.replace(args.manifest)
    written = [final_dir / p.name for p in sorted({files[st] for st in write})]
    written += [final_dir / external["file"]] if external and not tuned else []
    print(f"wrote {', '.join(f'{p.name} ({p.stat().st_size / 1e6:.1f} MB)' for p in written)} ({weights}), "
          f"{gin_path.name}, {', '.join(gout_paths[st].name for st in write)}")
    stale = unreferenced(args.manifest.parent, manifest)
    if stale:
        # e.g. the per-style files a shared generator replaces: they would ride along in git and the image.
        print(f"note: no manifest entry uses {', '.join(stale)} any more; remove them (git rm)")
    return 0


def _check_tuned_export(tuned: str, final_dir: Path, manifest_path: Path, external: dict | None, gin_path: Path,
                        kept: dict[str, tuple[str, str, np.ndarray]]) -> None:
    """A --tune-heads export joins the models it started from: their weights file and golden input
    must come out unchanged, and each kept style's output must still be its golden output."""
    what = f"--tune-heads {tuned}"
    if external is None:
        raise ExportError(f"{what}: a single-style generator; tuned heads join a multi-style export")
    weights = final_dir / external["file"]
    if weights.is_file() and sha256(weights) != external["sha256"]:
        raise ExportError(f"{what}: the trunk's weights come out different from {weights}: start the run from "
                          f"these models (--init-from-onnx) and export with the same --fp16-weights")
    shipped_in = final_dir / gin_path.name
    if shipped_in.is_file() and shipped_in.read_bytes() != gin_path.read_bytes():
        raise ExportError(f"{what}: the golden input differs from {shipped_in}, which the other entries check "
                          f"against (drop --golden-sketch)")
    entries = {m.get("id"): m for m in (json.loads(manifest_path.read_text()).get("models", [])
                                        if manifest_path.is_file() else [])}
    for st, (mid, gout, y) in kept.items():
        shipped, entry = final_dir / gout, entries.get(mid)
        if entry is None or not shipped.is_file():
            raise ExportError(f"{what}: no entry {mid!r} with {gout} in {manifest_path} (the models the run "
                              f"started from, and the same --id)")
        diff = float(np.abs(np.load(shipped) - y).max())
        if diff > entry["golden"]["tolerance"]:
            raise ExportError(f"{what}: the {st} output differs from {gout} by {diff:.2e} (> its tolerance "
                              f"{entry['golden']['tolerance']}): these are not the models the run started from")


def unreferenced(models_dir: Path, manifest: dict) -> list[str]:
    """Model and golden files in models_dir that no entry of manifest names."""
    used = set()
    for m in manifest.get("models", []):
        used.add(m.get("file"))
        used.add((m.get("external_data") or {}).get("file"))
        used.update((m.get("golden") or {}).get(k) for k in ("input", "output"))
    return sorted(p.name for p in models_dir.iterdir()
                  if p.is_file() and p.name.endswith((".onnx", ".weights", ".golden-in.png", ".golden-out.npy"))
                  and p.name not in used)


if __name__ == "__main__":
    sys.exit(main())
