#!/usr/bin/env python3
"""Pack a built dataset into one archive, or unpack one (to train elsewhere, e.g. on a GPU machine).

    training/.venv/bin/python training/dataset/pack.py pack --out ~/dataset.tar.gz [--splits train,test,nucleic]
    training/.venv/bin/python training/dataset/pack.py unpack ~/dataset.tar.gz --data-dir DIR

The archive holds, per finished view, meta.json, scene.json and the teacher
renders; the sketches are left out and re-drawn on unpacking from scene.json
by `prot2prot redraw` (bit-identical: unpacking checks the pixels of every
re-drawn sketch, and the bytes of every other file, against the sha256
recorded at packing). `pack.json`, the archive's first
member, lists the views and those checksums. Unpacking is resumable (views
whose files are all there and match are skipped) and writes each split's
metadata.jsonl as make_dataset.py does.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import subprocess
import sys
import tarfile
import time
from pathlib import Path

from make_dataset import rebuild_metadata  # metadata.jsonl as a dataset run writes it (same folder)

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
DEFAULT_DATA = Path(os.environ.get("PROT2PROT_DATASET", "~/.cache/prot2prot/dataset")).expanduser()
DEFAULT_BIN = REPO / "target" / "release" / "prot2prot"
PACK_FORMAT = "prot2prot-dataset-pack"
REDRAWN = ("sketch", "simple")  # files re-drawn from scene.json, not stored


class PackError(Exception):
    pass


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def pixels_sha256(path: Path) -> str:
    """Checksum of a PNG's decoded pixels (mode, size, samples): the PNG encoder's settings may change
    between versions of the CLI while the sketch stays the same."""
    from PIL import Image

    with Image.open(path) as im:
        return sha256(f"{im.mode} {im.size}".encode() + im.tobytes())


def checksum(path: Path, redrawn: bool) -> str:
    return pixels_sha256(path) if redrawn else sha256(path.read_bytes())


def finished_views(size_dir: Path) -> list[Path]:
    """View folders with a meta.json (make_dataset.py writes it last: the mark of a finished view)."""
    return [meta.parent for meta in sorted((size_dir / "views").glob("*/meta.json"))]


def pack(data_dir: Path, splits: list[str], out: Path) -> dict:
    index = {"format": PACK_FORMAT, "version": 1, "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
             "views": []}
    members: list[tuple[str, Path]] = []
    for split in splits:
        split_dir = data_dir / split
        if not split_dir.is_dir():
            raise PackError(f"no split {split!r} under {data_dir}")
        for size_dir in sorted((p for p in split_dir.iterdir() if p.name.isdigit()), key=lambda p: int(p.name)):
            for view in finished_views(size_dir):
                meta = json.loads((view / "meta.json").read_text())
                rel = view.relative_to(data_dir).as_posix()
                files = {}
                for role, name in meta["files"].items():
                    f = view / name
                    if not f.is_file():
                        raise PackError(f"{f}: listed in meta.json but missing")
                    files[name] = checksum(f, role in REDRAWN)
                    if role not in REDRAWN:
                        members.append((f"{rel}/{name}", f))
                members.append((f"{rel}/meta.json", view / "meta.json"))
                index["views"].append({"dir": rel, "size": int(size_dir.name), "files": files,
                                       "redrawn": [meta["files"][r] for r in REDRAWN if r in meta["files"]]})
    if not index["views"]:
        raise PackError(f"no finished views in {splits} under {data_dir}")
    tmp = out.with_name(out.name + ".tmp")
    with tarfile.open(tmp, "w:gz", compresslevel=6) as tar:
        blob = (json.dumps(index, indent=1) + "\n").encode()
        info = tarfile.TarInfo("pack.json")
        info.size, info.mtime = len(blob), int(time.time())
        tar.addfile(info, io.BytesIO(blob))
        for name, path in members:
            tar.add(path, arcname=name, recursive=False)
    tmp.replace(out)
    return index


def redraw(view: Path, size: int, meta: dict, binary: Path) -> None:
    files = meta["files"]
    cmd = [str(binary), "redraw", str(view / files.get("scene", "scene.json")), "--size", str(size),
           "--out", str(view / files["sketch"])]
    if "simple" in files:
        cmd += ["--simple-out", str(view / files["simple"])]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise PackError(f"{view}: prot2prot redraw failed (rc {p.returncode}): {p.stderr.strip()[-400:]}")


def complete(view: Path, entry: dict) -> bool:
    return all((view / n).is_file() and checksum(view / n, n in entry["redrawn"]) == h
               for n, h in entry["files"].items())


def unpack(archive: Path, data_dir: Path, binary: Path) -> tuple[int, int]:
    if not binary.is_file():
        raise PackError(f"prot2prot CLI not found at {binary}: run `cargo build --release` or pass --bin")
    with tarfile.open(archive, "r:gz") as tar:
        first = tar.next()
        if first is None or first.name != "pack.json":
            raise PackError(f"{archive}: not a dataset pack (no pack.json first)")
        index = json.loads(tar.extractfile(first).read())
        if index.get("format") != PACK_FORMAT or index.get("version") != 1:
            raise PackError(f"{archive}: expected {PACK_FORMAT} version 1")
        todo = {v["dir"]: v for v in index["views"] if not complete(data_dir / v["dir"], v)}
        # The "data" filter refuses absolute paths, links out of the folder and device files.
        tar.extractall(data_dir, members=[m for m in tar.getmembers()
                                          if m.name != "pack.json" and m.name.rsplit("/", 1)[0] in todo],
                       filter="data")
    for rel, v in todo.items():
        view = data_dir / rel
        redraw(view, v["size"], json.loads((view / "meta.json").read_text()), binary)
        bad = [n for n, h in v["files"].items() if checksum(view / n, n in v["redrawn"]) != h]
        if bad:
            raise PackError(f"{view}: {', '.join(bad)} differ from the packed checksums after unpacking")
    for size_dir in {(data_dir / v["dir"]).parent.parent for v in index["views"]}:
        rebuild_metadata(size_dir)
    return len(index["views"]), len(todo)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("pack", help="write an archive of the finished views")
    p.add_argument("--data-dir", type=Path, default=DEFAULT_DATA)
    p.add_argument("--splits", default="train,test,nucleic", help="comma-separated")
    p.add_argument("--out", type=Path, required=True)
    u = sub.add_parser("unpack", help="extract an archive and re-draw its sketches")
    u.add_argument("archive", type=Path)
    u.add_argument("--data-dir", type=Path, default=DEFAULT_DATA)
    u.add_argument("--bin", type=Path, default=Path(os.environ.get("PROT2PROT_BIN", DEFAULT_BIN)))
    a = ap.parse_args(argv)
    try:
        if a.cmd == "pack":
            t = time.perf_counter()
            index = pack(a.data_dir.expanduser(), [s for s in a.splits.split(",") if s], a.out)
            print(f"packed {len(index['views'])} views into {a.out} ({a.out.stat().st_size / 2**20:.1f} MiB) "
                  f"in {time.perf_counter() - t:.0f} s")
        else:
            t = time.perf_counter()
            n, done = unpack(a.archive, a.data_dir.expanduser(), a.bin)
            print(f"unpacked {done} of {n} views into {a.data_dir} ({n - done} were already there) "
                  f"in {time.perf_counter() - t:.0f} s")
    except (PackError, OSError, tarfile.TarError, json.JSONDecodeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
