#!/usr/bin/env python3
"""Summary of a built dataset: views per split and size, render time per
style (median and total), distance buckets, augmentations, disk use.

    training/.venv/bin/python training/dataset/stats.py [--data-dir DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
from collections import Counter
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data-dir", type=Path,
                    default=Path(os.environ.get("PROT2PROT_DATASET", "~/.cache/prot2prot/dataset")).expanduser())
    a = ap.parse_args(argv)
    found = False
    all_views, all_bytes, all_s = 0, 0, 0.0
    splits = [a.data_dir / s for s in ("train", "test", "nucleic") if (a.data_dir / s).is_dir()]
    for split_dir in splits:
        for size_dir in sorted((p for p in split_dir.iterdir() if p.name.isdigit()), key=lambda p: int(p.name)):
            metas = [json.loads(m.read_text()) for m in sorted((size_dir / "views").glob("*/meta.json"))]
            metas = [m for m in metas if "renders" in m]
            if not metas:
                continue
            found = True
            nbytes = sum(f.stat().st_size for f in (size_dir / "views").rglob("*") if f.is_file())
            structures = Counter(m["structure"] for m in metas)
            dists = [m["viewport"]["dist"] for m in metas]
            buckets = Counter("close" if d < 100 else "mid" if d < 250 else "far" for d in dists)
            total_s = sum(sum(v for k, v in m["timings"].items() if k != "render_all_s") for m in metas)
            all_views, all_bytes, all_s = all_views + len(metas), all_bytes + nbytes, all_s + total_s
            print(f"{split_dir.name}/{size_dir.name}: {len(metas)} views of {len(structures)} structures, "
                  f"{nbytes / 2**20:.0f} MiB, {total_s / 3600:.2f} h of sketch + render wall time")
            print(f"  distance {min(dists):.0f}-{max(dists):.0f} Å: " +
                  ", ".join(f"{k} {buckets[k]}" for k in ("close", "mid", "far")))
            aug = Counter()
            for m in metas:
                g = m["augmentation"]
                aug["waters"] += bool(g.get("waters"))
                aug["no hetero"] += bool(g.get("no_hetero"))
                aug[f"hydrogens {g.get('hydrogens')}"] += 1
                aug["rare elements"] += g.get("rare_fraction", 0) > 0
                aug["panned"] += any(abs(v) > 1e-9 for v in (m["viewport"].get("pan") or {}).values())
            print("  " + ", ".join(f"{k} {v}" for k, v in sorted(aug.items())))
            styles = sorted({s for m in metas for s in m["renders"]})
            for s in styles:
                t = [m["renders"][s]["render_s"] for m in metas if s in m["renders"]]
                print(f"  {s}: Cycles render median {statistics.median(t):.1f} s, total {sum(t) / 3600:.2f} h")
    if not found:
        print(f"no finished views under {a.data_dir}")
        return 1
    print(f"total: {all_views} views, {all_bytes / 2**20:.0f} MiB, {all_s / 3600:.2f} h of sketch + render wall time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
