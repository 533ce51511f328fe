"""Checkpoints of train.py: format 'prot2prot-pix2pix-ckpt-1', one file per
saved step, <run-dir>/checkpoints/ckpt-NNNNNNNN.pt, written atomically.

A checkpoint is a dict: format, step, wall_s, arch, config (train.py's
arguments), schedule (const_steps, decay_steps, steps_per_epoch), data (the
training set's description), init (the warm-start chain or None), G, D,
opt_G, opt_D, sched_G, sched_D (state dicts), rng (torch, cuda), torch
(version), git_commit.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import torch

from . import data as D

FORMAT = "prot2prot-pix2pix-ckpt-1"

log = logging.getLogger(__name__)


class CheckpointError(Exception):
    """No readable checkpoint of this trainer where one was asked for."""


def checkpoints(run_dir: Path) -> list[Path]:
    """The run's checkpoints, oldest first."""
    return sorted((run_dir / "checkpoints").glob("ckpt-*.pt"))


def read(path: Path) -> dict | None:
    """A checkpoint of this trainer, or None (logged) if the file is something else."""
    ck = torch.load(path, map_location="cpu", weights_only=False)
    if ck.get("format") != FORMAT:
        log.error("%s is not a checkpoint of this trainer", path)
        return None
    return ck


def load(path: Path) -> tuple[dict, Path]:
    """(checkpoint, its file) for a checkpoint file or a run directory (its latest); CheckpointError if none."""
    if path.is_dir():
        cks = checkpoints(path) or sorted(path.glob("ckpt-*.pt"))
        if not cks:
            raise CheckpointError(f"no checkpoint (checkpoints/ckpt-*.pt) in {path}")
        path = cks[-1]
    if not path.is_file():
        raise CheckpointError(f"checkpoint not found: {path}")
    ck = torch.load(path, map_location="cpu", weights_only=False)
    if ck.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a training/pix2pix checkpoint")
    return ck, path


def make_state(step: int, wall_s: float, model, config: dict, schedule: dict, data_info: dict,
               init: dict | None) -> dict:
    """The checkpoint of `model` (a p2p.model.Pix2Pix) at `step`, with the torch (and CUDA) RNG states."""
    return {"format": FORMAT, "step": step, "wall_s": wall_s, "arch": model.arch, "config": config,
            "schedule": schedule, "data": data_info, "init": init, **model.state_dicts(),
            "rng": {"torch": torch.get_rng_state(),
                    "cuda": torch.cuda.get_rng_state() if model.device.type == "cuda" else None},
            "torch": torch.__version__, "git_commit": D.git_commit()}


def save(run_dir: Path, state: dict, keep: int) -> Path:
    """Writes ckpt-<step>.pt atomically and deletes all but the last `keep` checkpoints."""
    d = run_dir / "checkpoints"
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"ckpt-{state['step']:08d}.pt"
    tmp = path.with_suffix(".pt.tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)  # atomic: a kill during the save never corrupts the latest checkpoint
    for old in checkpoints(run_dir)[:-keep] if keep > 0 else []:
        old.unlink()
    return path
