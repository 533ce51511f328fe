"""Dataset access shared by train.py, export.py, evaluate.py and the tools (numpy only, no torch).

Reads the layout written by training/dataset/make_dataset.py:

    <data-dir>/<split>/<source-size>/views/NNNNNN/{sketch.png, <style>.png, scene.json, meta.json}

and returns uint8 arrays [N, S, S, 3] of sketches and teacher renders at the
training size S, cached as .npy files so later runs start at once.

Sizes below the source size: the teacher render is downscaled (PIL LANCZOS,
like the paper's ImageMagick step), but the sketch is *re-drawn* at S by the
prot2prot CLI from the view's scene JSON. A downscaled 512² sketch is not the
sketch the CLI draws at 256² (its 1 px outlines become 0.5 px, the edge ramps
blur): on 5IY4 the two differ by 6 grey levels on average and by 70 at the
99th percentile, a train/inference mismatch. The re-drawn sketch equals the
CLI's native 256² sketch (checked: 0.01 % of pixels differ, by depth ties).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from .paths import DEFAULT_BIN, DEFAULT_CACHE_DIR, DEFAULT_DATA_DIR, REPO  # noqa: F401 (re-exported)

STYLES = ("simple_surf", "chalk", "chalk_shadow")
CACHE_VERSION = "p2p-cache-2"  # 2: sketches re-drawn from scene.json by `prot2prot redraw`

# Distance buckets (Å, the viewport's camera distance) for evaluation.
BUCKETS = (("close", 0.0, 100.0), ("mid", 100.0, 250.0), ("far", 250.0, math.inf))


class DataError(Exception):
    """A dataset problem the user must fix (missing files, wrong layout)."""


def parse_styles(text: str) -> tuple[str, ...]:
    """'chalk', 'chalk,simple_surf' or 'all' -> styles in STYLES order (DataError if unknown or empty)."""
    names = list(STYLES) if text.strip() == "all" else [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in names if s not in STYLES]
    if bad or not names:
        raise DataError(f"unknown style(s) {bad or text!r}: expected {', '.join(STYLES)}, a comma-separated "
                        "list of them, or 'all'")
    return tuple(s for s in STYLES if s in names)


def styles_tag(styles) -> str:
    """A run's name part: the style, or 'all' / 'a+b' for a multi-style generator."""
    styles = tuple(styles)
    return "all" if styles == STYLES else "+".join(styles)


@dataclass
class View:
    id: str
    dir: Path
    meta: dict

    @property
    def dist(self) -> float:
        return float(self.meta["viewport"]["dist"])

    @property
    def bucket(self) -> str:
        for name, lo, hi in BUCKETS:
            if lo <= self.dist < hi:
                return name
        raise AssertionError(self.dist)


def list_views(data_dir: Path, split: str, source_size: int, style: str | tuple[str, ...]) -> list[View]:
    """Finished views (those with meta.json) that have a render in `style` (every style of a tuple), sorted by id."""
    styles = (style,) if isinstance(style, str) else tuple(style)
    root = data_dir / split / str(source_size) / "views"
    if not root.is_dir():
        raise DataError(f"no views at {root} (build them with training/dataset/make_dataset.py)")
    views = []
    for d in sorted(p for p in root.iterdir() if p.is_dir()):
        meta_path = d / "meta.json"
        if not meta_path.is_file():
            continue  # still being built
        meta = json.loads(meta_path.read_text())
        files = meta.get("files", {})
        if not all(s in files and (d / files[s]).is_file() for s in styles):
            continue
        if not (d / files.get("sketch", "sketch.png")).is_file():
            raise DataError(f"{d}: meta.json lists no readable sketch")
        views.append(View(d.name, d, meta))
    if not views:
        raise DataError(f"no finished views with a {'/'.join(styles)} render under {root}")
    versions = {v.meta.get("sketch_version") for v in views}
    if len(versions) != 1 or None in versions:
        raise DataError(f"{root}: views disagree on sketch_version: {sorted(map(str, versions))}")
    return views


def parse_ids(spec: str) -> list[int]:
    """View ids from '0-618,620-1089' (ids or inclusive ranges, comma-separated; zero-padded ids as well)."""
    ids = []
    for part in spec.split(","):
        lo, _, hi = part.strip().partition("-")
        try:
            a, b = int(lo), int(hi or lo)
        except ValueError:
            raise DataError(f"--views: {part.strip()!r} is not an id or a range like 620-1089") from None
        if b < a:
            raise DataError(f"--views: range {part.strip()!r} ends before it starts")
        ids.extend(range(a, b + 1))
    return ids


def id_ranges(ids: list[str]) -> str:
    """'000000-000618,000620-001089' for those view ids (the inverse of parse_ids, keeping the padding)."""
    runs: list[list[str]] = []
    for i in ids:
        if runs and int(i) == int(runs[-1][-1]) + 1:
            runs[-1][-1] = i
        else:
            runs.append([i, i])
    return ",".join(a if a == b else f"{a}-{b}" for a, b in runs)


def select_views(views: list, spec: str) -> list:
    """The views of --views, in id order; a DataError naming the ids that are not finished views."""
    by_id = {int(v.id): v for v in views}
    wanted = sorted(set(parse_ids(spec)))
    missing = [i for i in wanted if i not in by_id]
    if missing:
        raise DataError(f"--views: {len(missing)} listed views are not finished in the split "
                        f"(first: {missing[:5]}); render them with make dataset")
    return [by_id[i] for i in wanted]


def sketch_version(views: list[View]) -> str:
    return views[0].meta["sketch_version"]


def fed_version(views: list[View], version: str | None) -> str:
    """The sketch version a model is fed: `version`, or by default the views' own."""
    return version or sketch_version(views)


def _load_rgb(path: Path, size: int | None = None) -> np.ndarray:
    img = Image.open(path).convert("RGB")
    if size is not None and img.size != (size, size):
        img = img.resize((size, size), Image.Resampling.LANCZOS)
    return np.asarray(img, dtype=np.uint8)


def redraw_sketch(view: View, size: int, binary: Path, version: str | None = None) -> np.ndarray:
    """The sketch of `view` drawn natively at `size` by the CLI from scene.json (`prot2prot redraw`:
    the same camera-space atoms; bit-identical to sketch.png at the view's own size), in sketch
    version `version` (default: the view's own)."""
    scene_path = view.dir / view.meta.get("files", {}).get("scene", "scene.json")
    if not scene_path.is_file():
        raise DataError(f"{view.dir}: no scene.json, needed to re-draw the sketch at {size}² "
                        "(or pass --sketch-resize downscale)")
    if not binary.is_file():
        raise DataError(f"prot2prot CLI not found at {binary} (cargo build --release, or pass --bin)")
    with tempfile.TemporaryDirectory(prefix="p2p-redraw-") as tmp:
        out = Path(tmp) / "sketch.png"
        cmd = [str(binary), "redraw", str(scene_path), "--size", str(size), "--out", str(out)]
        if version is not None:
            cmd += ["--sketch-version", version]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            raise DataError(f"{view.dir}: re-drawing the sketch failed (rc {p.returncode}): {p.stderr.strip()[-400:]}")
        return _load_rgb(out)


def add_floor_shadow(view: View, render: np.ndarray, binary: Path) -> np.ndarray:
    """`render` (a render of `view` over white, any size) with chalk_shadow's floor shadow added by the
    CLI from scene.json (`prot2prot floor`: what the service does for a manifest entry with
    `floor_shadow`)."""
    scene_path = view.dir / view.meta.get("files", {}).get("scene", "scene.json")
    if not scene_path.is_file():
        raise DataError(f"{view.dir}: no scene.json, needed for the floor shadow")
    if not binary.is_file():
        raise DataError(f"prot2prot CLI not found at {binary} (cargo build --release, or pass --bin)")
    with tempfile.TemporaryDirectory(prefix="p2p-floor-") as tmp:
        src, out = Path(tmp) / "render.png", Path(tmp) / "floor.png"
        Image.fromarray(render).save(src)
        p = subprocess.run([str(binary), "floor", str(scene_path), "--render", str(src), "--out", str(out)],
                           capture_output=True, text=True)
        if p.returncode != 0:
            raise DataError(f"{view.dir}: adding the floor shadow failed (rc {p.returncode}): {p.stderr.strip()[-400:]}")
        return _load_rgb(out)


def _cache_key(views: list[View], parts: list[str]) -> str:
    h = hashlib.sha256(CACHE_VERSION.encode())
    for p in parts:
        h.update(p.encode())
    for v in views:
        for name in sorted(set(v.meta.get("files", {}).values())):
            f = v.dir / name
            if f.is_file():
                st = f.stat()
                h.update(f"{v.id}/{name}:{st.st_size}:{st.st_mtime_ns}".encode())
    return h.hexdigest()[:16]


def _cached(path: Path, build) -> np.ndarray:
    if path.is_file():
        return np.load(path, mmap_mode="r")
    arr = build()
    path.parent.mkdir(parents=True, exist_ok=True)
    # Per-process temporary name: runs of several styles build the shared sketch cache at once.
    tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
    np.save(tmp, arr)
    os.replace(tmp, path)  # atomic: an interrupted build never leaves a half cache
    return np.load(path, mmap_mode="r")


def load_arrays(views: list[View], split: str, source_size: int, size: int, style: str, *,
                cache_dir: Path = DEFAULT_CACHE_DIR, sketch_resize: str = "native",
                binary: Path = DEFAULT_BIN, version: str | None = None,
                progress=None) -> tuple[np.ndarray, np.ndarray]:
    """(sketches, targets) as uint8 [N, size, size, 3], built once and cached. `version`: the
    sketch version to feed (default: the views' own); sketches of another version are drawn
    natively from each view's scene.json, at every size."""
    if size > source_size or size % 128:
        raise DataError(f"--size {size} must be a multiple of 128 and at most the source size {source_size}")
    if sketch_resize not in ("native", "downscale"):
        raise DataError(f"unknown sketch resize mode {sketch_resize!r}")
    wrap = progress or (lambda it, **kw: it)
    foreign = version if views and fed_version(views, version) != sketch_version(views) else None
    if foreign and sketch_resize == "downscale":
        raise DataError(f"sketch version {foreign} is drawn from each view's scene.json at every size: "
                        "--sketch-resize downscale does not apply")
    # Another version is the CLI's drawing, not a file of the dataset: the binary is part of the key.
    drawn_by = ""
    if foreign and binary.is_file():
        st = binary.stat()
        drawn_by = f"{st.st_size}:{st.st_mtime_ns}"
    key_s = _cache_key(views, [split, str(source_size), str(size), "sketch",
                               sketch_resize if size != source_size and not foreign else "", foreign or "", drawn_by])
    key_t = _cache_key(views, [split, str(source_size), str(size), style])
    base = cache_dir / f"{split}-{source_size}"

    def build_sketches():
        out = np.empty((len(views), size, size, 3), np.uint8)
        for i, v in enumerate(wrap(views, desc=f"{split} sketches at {size}", unit="view")):
            f = v.dir / v.meta["files"].get("sketch", "sketch.png")
            if foreign:
                out[i] = redraw_sketch(v, size, binary, foreign)
            elif size == source_size:
                out[i] = _load_rgb(f)
            elif sketch_resize == "native":
                out[i] = redraw_sketch(v, size, binary)
            else:
                out[i] = _load_rgb(f, size)
        return out

    def build_targets():
        out = np.empty((len(views), size, size, 3), np.uint8)
        for i, v in enumerate(wrap(views, desc=f"{split} {style} at {size}", unit="view")):
            out[i] = _load_rgb(v.dir / v.meta["files"][style], size)
        return out

    sketches = _cached(base / f"sketch-{size}-{key_s}.npy", build_sketches)
    targets = _cached(base / f"{style}-{size}-{key_t}.npy", build_targets)
    return sketches, targets


def to_tensor_np(img: np.ndarray) -> np.ndarray:
    """uint8 HWC (or NHWC) -> float32 NCHW, x/127.5 - 1 (the Rust pipeline's conversion)."""
    a = img[None] if img.ndim == 3 else img
    return (a.astype(np.float32) / np.float32(127.5) - np.float32(1.0)).transpose(0, 3, 1, 2).copy()


def to_image_np(t: np.ndarray) -> np.ndarray:
    """float32 NCHW [1,3,H,W] -> uint8 HWC, (y+1)*127.5 rounded half up, clamped (as in Rust)."""
    y = np.floor((t[0].transpose(1, 2, 0).astype(np.float32) + 1.0) * 127.5 + 0.5)
    return np.clip(np.nan_to_num(y, nan=0.0), 0, 255).astype(np.uint8)


def is_nucleic(view: View) -> bool:
    """Heuristic: nucleic acids carry one P per nucleotide (~3-5 % of atoms);
    proteins with phosphorylated residues or ligands stay far below 1 %."""
    scene_path = view.dir / view.meta.get("files", {}).get("scene", "scene.json")
    if not scene_path.is_file():
        return False
    el = json.loads(scene_path.read_text())["atoms"]["element"]
    return len(el) > 0 and sum(e.upper() == "P" for e in el) / len(el) >= 0.01


def git_commit() -> str | None:
    try:
        p = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        if p.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return p.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None
