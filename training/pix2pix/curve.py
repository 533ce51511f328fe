#!/usr/bin/env python3
"""Quality against training time, from the validation records of one or more
training runs (log.jsonl, written by train.py): a Markdown table per style.

    training/pix2pix/.venv/bin/python training/pix2pix/curve.py chalk
    ... curve.py simple_surf chalk chalk_shadow --runs ~/.cache/prot2prot/runs

For each style the runs <style>-256 and <style>-512 (the curriculum of
train_style.sh) are read in that order; training time is cumulative over both.
Validation SSIM is measured at the run's own size on the held-out split.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

DEFAULT_RUNS = Path.home() / ".cache" / "prot2prot" / "runs"


def records(run: Path) -> list[dict]:
    log = run / "log.jsonl"
    if not log.is_file():
        return []
    out = []
    for line in log.read_text().splitlines():
        try:
            r = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut by a kill
        if r.get("type") == "val" and "val_ssim" in r:
            out.append(r)
    # A resumed run may log the same step twice: keep the latest.
    return list({r["step"]: r for r in out}.values())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("styles", nargs="+")
    ap.add_argument("--runs", type=Path, default=DEFAULT_RUNS)
    ap.add_argument("--sizes", default="256,512", help="curriculum stages in order")
    a = ap.parse_args(argv)
    found = False
    for style in a.styles:
        rows, offset_s, offset_steps = [], 0.0, 0
        for size in a.sizes.split(","):
            recs = sorted(records(a.runs / f"{style}-{size}"), key=lambda r: r["step"])
            for r in recs:
                rows.append((size, offset_steps + r["step"], (offset_s + r["wall_s"]) / 60, r["val_ssim"], r["val_l1"]))
            if recs:
                offset_s += recs[-1]["wall_s"]
                offset_steps += recs[-1]["step"]
        if not rows:
            print(f"{style}: no validation records under {a.runs}", file=sys.stderr)
            continue
        found = True
        print(f"\n{style}\n\n| stage | step (cumulative) | training time (min) | val SSIM | val L1 |")
        print("| --- | --- | --- | --- | --- |")
        for size, step, minutes, ssim, l1 in rows:
            print(f"| {size}² | {step} | {minutes:.1f} | {ssim:.4f} | {l1:.4f} |")
    return 0 if found else 1


if __name__ == "__main__":
    sys.exit(main())
