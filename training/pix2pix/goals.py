#!/usr/bin/env python3
"""The round-3 fidelity goals (issue "Fidelity round 3"), model set against model
set, side by side: one markdown table per style from the `quality.by_size` that
export_style.sh stores in each manifest (evaluate.py on the test split).

  goals.py --before OLD_MANIFEST --after models/manifest.json
  git show <rev>:models/manifest.json > /tmp/before.json   # the models of a revision

A style is looked up by its entries' `style`; sizes come from whichever entry
measured them. Inference time (1024² within 150 ms bf16, 1.5 s on the CPU EP)
is measured by scripts/bench_service.py and cargo bench, not here.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

METALS_GOAL_STYLE = "simple_surf"  # the goal for metals is set for the element-coloured style
ELEMENTS = ("C", "N", "O", "S", "P")


def goals(style: str) -> list[tuple]:
    """(label, size, metric path, test, target text): each goal a check on one measured value."""
    rows = [
        ("SSIM", "512", ("ssim",), lambda v: v >= 0.93, "≥ 0.93"),
        ("SSIM, close-ups", "512", ("by_distance", "close", "ssim"), lambda v: v >= 0.88, "≥ 0.88"),
        ("PSNR dB", "512", ("psnr_db",), lambda v: v >= 28, "≥ 28"),
        ("sharpness ratio", "512", ("sharpness_ratio",), lambda v: 0.85 <= v <= 1.15, "0.85–1.15"),
        ("views with a blotch", "512", ("blotch_views",), lambda v: v == 0, "0"),
        ("SSIM", "1024", ("ssim",), lambda v: v >= 0.94, "≥ 0.94"),
        ("SSIM", "256", ("ssim",), lambda v: v >= 0.90, "≥ 0.90"),
    ]
    for el in ELEMENTS:
        rows.append((f"colour error {el}", "512", ("element_colour_error", el, "mean"), lambda v: v <= 10, "≤ 10"))
    if style == METALS_GOAL_STYLE:
        rows.append(("colour error metals", "512", ("element_colour_error", "metal", "mean"), lambda v: v <= 20,
                     "≤ 20"))
    return rows


def by_style(manifest: Path) -> dict[str, dict[str, dict]]:
    """style -> size -> quality summary, over every entry of the manifest."""
    try:
        m = json.loads(manifest.read_text())
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"error: {manifest}: {e}")
    out: dict[str, dict[str, dict]] = {}
    for entry in m.get("models", []):
        sizes = entry.get("quality", {}).get("by_size", {})
        out.setdefault(entry["style"], {}).update(sizes)
    return out


def value(q: dict | None, path: tuple[str, ...]):
    for key in path:
        if not isinstance(q, dict) or key not in q:
            return None
        q = q[key]
    return q


def cell(v, test) -> str:
    if v is None:
        return "–"
    text = f"{v:.3f}" if isinstance(v, float) and v < 2 else f"{v}"
    return f"**{text}** ✓" if test(v) else text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", type=Path, required=True, help="manifest of the models compared against")
    ap.add_argument("--after", type=Path, default=Path("models/manifest.json"))
    args = ap.parse_args(argv)
    before, after = by_style(args.before), by_style(args.after)
    for style in sorted(set(before) | set(after)):
        b, a = before.get(style, {}), after.get(style, {})
        n = lambda q, size: value(q.get(size), ("n_views",))  # noqa: E731
        print(f"\n{style} (test views at 512²: before {n(b, '512')}, after {n(a, '512')})\n")
        print("| goal | size | target | before | after |")
        print("|---|---:|---:|---:|---:|")
        met, rows = 0, goals(style)
        for label, size, path, test, target in rows:
            vb, va = value(b.get(size), path), value(a.get(size), path)
            met += va is not None and test(va)
            print(f"| {label} | {size}² | {target} | {cell(vb, test)} | {cell(va, test)} |")
        print(f"\n{met} of {len(rows)} goals met after (✓ marks a met goal).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
