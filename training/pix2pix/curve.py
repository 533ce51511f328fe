#!/usr/bin/env python3
"""Quality against training time, from the validation records of one or more
training runs (log.jsonl, written by train.py): a Markdown table per style.

    training/pix2pix/.venv/bin/python training/pix2pix/curve.py chalk
    ... curve.py simple_surf chalk chalk_shadow --runs ~/.cache/prot2prot/runs

For each style the run <style>-<size> (default 512) is read together with the
runs it was warm-started from (init_from.json, written by train.py --init-from),
oldest first: e.g. the 256² and 512² stages of train_style.sh, then a
continuation run (INIT_RUNS). Steps and training time are cumulative over the
chain. Validation SSIM is measured at each run's own size on the held-out split.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from p2p.paths import DEFAULT_RUNS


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


def lineage(run: Path) -> list[Path]:
    """The run and the runs it was warm-started from, oldest first."""
    chain, seen = [], set()
    while run.is_dir() and run.resolve() not in seen:
        seen.add(run.resolve())
        chain.append(run)
        init = run / "init_from.json"
        if not init.is_file():
            break
        source = json.loads(init.read_text())
        if "checkpoint" not in source:
            break  # started from shipped models (--init-from-onnx): no earlier run to follow
        ck = Path(source["checkpoint"])
        run = ck.parent.parent if ck.parent.name == "checkpoints" else ck  # .../<run>/checkpoints/ckpt-N.pt
    return chain[::-1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("styles", nargs="+")
    ap.add_argument("--runs", type=Path, default=DEFAULT_RUNS)
    ap.add_argument("--size", type=int, default=512, help="the final run is <runs>/<style>-<size>")
    a = ap.parse_args(argv)
    found = False
    for style in a.styles:
        rows, offset_s, offset_steps = [], 0.0, 0
        for run in lineage(a.runs / f"{style}-{a.size}"):
            recs = sorted(records(run), key=lambda r: r["step"])
            for r in recs:
                rows.append((f"{run.parent.name}/{run.name}", offset_steps + r["step"],
                             (offset_s + r["wall_s"]) / 60, r["val_ssim"], r["val_l1"]))
            if recs:
                offset_s += recs[-1]["wall_s"]
                offset_steps += recs[-1]["step"]
        if not rows:
            print(f"{style}: no validation records under {a.runs}", file=sys.stderr)
            continue
        found = True
        print(f"\n{style}\n\n| run | step (cumulative) | training time (min) | val SSIM | val L1 |")
        print("| --- | --- | --- | --- | --- |")
        for name, step, minutes, ssim, l1 in rows:
            print(f"| {name} | {step} | {minutes:.1f} | {ssim:.4f} | {l1:.4f} |")
    return 0 if found else 1


if __name__ == "__main__":
    sys.exit(main())
