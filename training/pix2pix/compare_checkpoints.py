#!/usr/bin/env python3
"""Checks that two training runs reached identical states (used by smoke_test.sh
to show that an interrupted-and-resumed run equals an uninterrupted one).

usage: compare_checkpoints.py RUN_DIR_A RUN_DIR_B    (latest checkpoint of each)
"""

import sys
from pathlib import Path

import torch

from p2p.checkpoint import checkpoints


def latest(run: Path) -> Path:
    cks = checkpoints(run)
    if not cks:
        sys.exit(f"error: no checkpoint in {run}")
    return cks[-1]


def main() -> int:
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip().splitlines()[-1])
    pa, pb = latest(Path(sys.argv[1])), latest(Path(sys.argv[2]))
    a, b = (torch.load(p, map_location="cpu", weights_only=False) for p in (pa, pb))
    if a["step"] != b["step"]:
        print(f"DIFFERENT steps: {a['step']} vs {b['step']}")
        return 1
    worst = 0.0
    for net in ("G", "D"):
        for k, t in a[net].items():
            worst = max(worst, float((t.float() - b[net][k].float()).abs().max()))
    print(f"step {a['step']}: max |weight difference| over G and D = {worst:.3g}"
          f" ({'identical' if worst == 0 else 'DIFFERENT'})")
    return 0 if worst == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
