#!/usr/bin/env python3
"""Contact sheet of dataset views: one row per view, sketch | simple_surf | chalk | chalk_shadow.

    python contact_sheet.py VIEW_DIR [VIEW_DIR ...] --out sheet.png [--tile 256]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from PIL import Image, ImageDraw

COLUMNS = ("sketch", "simple_surf", "chalk", "chalk_shadow")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("views", nargs="+", type=Path)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--tile", type=int, default=256)
    a = ap.parse_args(argv)
    t, pad, head = a.tile, 4, 18
    sheet = Image.new("RGB", (len(COLUMNS) * (t + pad) + pad, head + len(a.views) * (t + pad) + pad), (128, 128, 128))
    draw = ImageDraw.Draw(sheet)
    for c, name in enumerate(COLUMNS):
        draw.text((pad + c * (t + pad) + 4, 3), name, fill=(255, 255, 255))
    for r, v in enumerate(a.views):
        for c, name in enumerate(COLUMNS):
            p = v / f"{name}.png"
            x, y = pad + c * (t + pad), head + pad + r * (t + pad)
            if name != "sketch" and not p.is_file():
                # A style not rendered yet (make_dataset.py --styles): the tile says so.
                draw.text((x + 4, y + t // 2), "not rendered", fill=(255, 255, 255))
                continue
            if not p.is_file():
                raise SystemExit(f"error: {p} missing")
            im = Image.open(p).convert("RGB").resize((t, t), Image.LANCZOS)
            sheet.paste(im, (x, y))
    a.out.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(a.out, optimize=True)


if __name__ == "__main__":
    main()
