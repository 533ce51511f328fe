#!/usr/bin/env python3
"""Side-by-side crops, to judge model rounds by eye where a mean hides it: per test
view, the teacher's crop then each model set's render of it, on one row, enlarged
with nearest-neighbour so that pixels stay pixels. Each set is fed the sketch
version its manifest entry records, as the service would.

  crops.py --style chalk --manifests models/manifest.json,/tmp/r5/manifest.json \\
      --view 000140:300:150 --view 000141:300:100 --out /tmp/chalk.png

A view is ID:X:Y, the crop's top-left corner in the render at --size.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from p2p import data as D
from p2p.sessions import make_session


def view_spec(text: str) -> tuple[str, int, int]:
    try:
        vid, x, y = text.split(":")
        return vid, int(x), int(y)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected ID:X:Y (e.g. 000140:300:150), got {text!r}") from None


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--style", required=True)
    p.add_argument("--manifests", required=True, help="comma-separated manifest.json paths, one column each")
    p.add_argument("--view", type=view_spec, action="append", required=True, help="ID:X:Y (repeatable)")
    p.add_argument("--out", type=Path, required=True, help="PNG to write")
    p.add_argument("--size", type=int, default=512, help="render size (default 512)")
    p.add_argument("--source-size", type=int, help="the dataset folder's size (default --size; larger: resized)")
    p.add_argument("--crop", type=positive, default=192, help="crop side in pixels (default 192)")
    p.add_argument("--zoom", type=positive, default=2, help="nearest-neighbour enlargement (default 2)")
    p.add_argument("--data-dir", type=Path, default=D.DEFAULT_DATA_DIR)
    p.add_argument("--bin", type=Path, default=D.DEFAULT_BIN, help="the CLI, for chalk_shadow's floor")
    p.add_argument("--split", default="test")
    return p.parse_args(argv)


def entry_for(manifest: Path, style: str, size: int) -> dict:
    """The manifest's entry that serves STYLE at SIZE (a listed size), as models::select picks it."""
    try:
        models = json.loads(manifest.read_text()).get("models", [])
    except (OSError, ValueError) as e:
        raise SystemExit(f"error: {manifest}: {e}") from None
    for e in models:
        if e.get("style") == style and size in e.get("sizes", []):
            if not (manifest.parent / e["file"]).is_file():
                raise SystemExit(f"error: {manifest}: entry {e['id']!r} names {e['file']}, which is missing")
            return e
    raise SystemExit(f"error: {manifest} has no {style} model listing size {size}")


def positive(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text}")
    return v


def row(view, entries, sessions, args, source) -> list[np.ndarray]:
    """The teacher's image of VIEW, then each entry's render of it (at --size)."""
    tiles = []
    for i, (e, sess) in enumerate(zip(entries, sessions)):
        sk, tg = D.load_arrays([view], args.split, source, args.size, args.style, version=e["sketch_version"])
        if i == 0:
            tiles.append(np.asarray(tg[0]))
        out = D.to_image_np(sess.run([e.get("output", "render")], {"sketch": D.to_tensor_np(np.asarray(sk[0]))})[0])
        if e.get("floor_shadow"):  # as the service serves the entry
            out = D.add_floor_shadow(view, out, args.bin)
        tiles.append(out)
    return tiles


def main(argv=None) -> int:
    args = parse_args(argv)
    source = args.source_size or args.size
    manifests = [Path(m) for m in args.manifests.split(",")]
    entries = [entry_for(m, args.style, args.size) for m in manifests]
    try:
        views = {v.id: v for v in D.list_views(args.data_dir, args.split, source, args.style)}
    except D.DataError as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    sessions = [make_session(m.parent / e["file"], "cpu") for m, e in zip(manifests, entries)]
    c = args.crop
    rows = []
    for vid, x, y in args.view:
        if vid not in views:
            print(f"error: no {args.split} view {vid} with {args.style} at {source}² in {args.data_dir}",
                  file=sys.stderr)
            return 3
        if not (0 <= x <= args.size - c and 0 <= y <= args.size - c):
            print(f"error: view {vid}: a {c}px crop at ({x}, {y}) leaves the {args.size}² image", file=sys.stderr)
            return 2
        try:
            tiles = row(views[vid], entries, sessions, args, source)
        except D.DataError as e:
            print(f"error: view {vid}: {e}", file=sys.stderr)
            return 3
        rows.append(np.concatenate([t[y:y + c, x:x + c] for t in tiles], axis=1))
    img = Image.fromarray(np.concatenate(rows, axis=0))
    img = img.resize((img.width * args.zoom, img.height * args.zoom), Image.NEAREST)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    img.save(args.out)
    print(f"wrote {args.out} ({img.width}x{img.height}): columns teacher, "
          + ", ".join(str(m) for m in manifests) + "; rows " + ", ".join(v for v, _, _ in args.view))
    return 0


if __name__ == "__main__":
    sys.exit(main())
