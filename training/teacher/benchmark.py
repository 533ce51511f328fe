#!/usr/bin/env python3
"""Median teacher-render times per style and image size.

    training/.venv/bin/python training/teacher/benchmark.py [--reps 3] [--sizes 256,512,1024]

Scenes come from the sketch CLI (5IY4 at 150 Å: a mid view; 1AHS chain A at
40 Å: a close view that fills the frame, the slowest case). Each render is a
fresh process, so the times include Blender start-up ("wall") as the dataset
builder sees it; "render" is Cycles alone (scene build to denoised image);
"CPU" is the render process's user+system time, which, unlike wall time, hardly
depends on what else runs on the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
STRUCTURES = Path(os.environ.get("PROT2PROT_STRUCTURES", REPO.parent / "shared" / "structures"))
BIN = Path(os.environ.get("PROT2PROT_BIN", REPO / "target" / "release" / "prot2prot"))
VIEWS = {
    "5iy4@150A": ("examples/5iy4.pdb", {"dist": 150, "euler": {"x": 20, "y": 30, "z": 0}}),
    "1ahsA@40A": ("train/1ahsA.pdb.gz", {"dist": 40, "euler": {"x": 10, "y": 200, "z": 5}}),
}
STYLES = ("simple_surf", "chalk", "chalk_shadow")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--sizes", default="256,512,1024")
    ap.add_argument("--json", type=Path, default=None, help="also write the results here")
    ap.add_argument("--keep", type=Path, default=None, help="keep the renders in this folder")
    a = ap.parse_args(argv)
    if not BIN.is_file():
        sys.exit(f"error: sketch CLI not found at {BIN}: run `cargo build --release` or set PROT2PROT_BIN")
    sizes = [int(s) for s in a.sizes.split(",")]
    results = []
    with tempfile.TemporaryDirectory(prefix="p2p_bench_") as tmp:
        out = a.keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        print(f"{'view':<11} {'size':>5} {'style':<13} {'render s':>9} {'wall s':>7} {'CPU s':>7}  (median of {a.reps})")
        for view, (structure, viewport) in VIEWS.items():
            for size in sizes:
                scene = out / f"{view}_{size}.json"
                subprocess.run([str(BIN), "sketch", str(STRUCTURES / structure), "--viewport", json.dumps(viewport),
                                "--size", str(size), "--out", str(out / f"{view}_{size}_sketch.png"),
                                "--scene-out", str(scene)], check=True, capture_output=True)
                for style in STYLES:
                    render_s, wall_s, cpu_s = [], [], []
                    for rep in range(a.reps):
                        t = time.perf_counter()
                        c = resource.getrusage(resource.RUSAGE_CHILDREN)
                        p = subprocess.run([sys.executable, str(HERE / "render.py"), "--scene", str(scene), "--style", style,
                                            "--out", str(out / f"{view}_{size}_{style}.png"), "--quiet", "--stats"],
                                           check=True, capture_output=True, text=True)
                        wall_s.append(time.perf_counter() - t)
                        c2 = resource.getrusage(resource.RUSAGE_CHILDREN)
                        cpu_s.append(c2.ru_utime - c.ru_utime + c2.ru_stime - c.ru_stime)
                        render_s.append(json.loads(p.stdout.strip().splitlines()[-1])["render_s"])
                    row = {"view": view, "size": size, "style": style, "render_s": round(statistics.median(render_s), 2),
                           "wall_s": round(statistics.median(wall_s), 2),
                           "cpu_s": round(statistics.median(cpu_s), 2), "reps": a.reps}
                    results.append(row)
                    print(f"{view:<11} {size:>5} {style:<13} {row['render_s']:9.2f} {row['wall_s']:7.2f} {row['cpu_s']:7.2f}", flush=True)
    if a.json:
        a.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
