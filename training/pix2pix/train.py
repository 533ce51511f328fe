#!/usr/bin/env python3
"""Train one Prot2Prot (pix2pix) generator: one style at one size.

    training/pix2pix/.venv/bin/python training/pix2pix/train.py --style chalk --size 512
    ... --resume                       # continue after an interruption
    ... --max-steps 30 --bf16          # short run (schedule unchanged)
    ... --size 512 --init-from ~/.cache/prot2prot/runs/chalk-256   # warm start (curriculum)

Recipe (pix2pix defaults as the paper used them, see README.md): U-Net
generator (unet_128) with instance norm, 70x70 PatchGAN, vanilla GAN loss +
100 x L1, Adam(2e-4, beta1 0.5), constant LR for --epochs then linear decay to
zero over --epochs-decay, jitter (resize by ~112 %, random crop back), no flips.

Run directory (default ~/.cache/prot2prot/runs/<style>-<size>/):
    config.json           arguments of the first start
    train.log, log.jsonl  human log and machine log (losses, LR, step times, validation L1)
    checkpoints/ckpt-NNNNNNNN.pt   every --ckpt-every steps, at the end, and on SIGINT/SIGTERM
    previews/step-NNNNNNNN.png     sketch | teacher | generator on a held-out view

The parts live in the p2p package next to this file: options (command line),
aligned (data order and jitter), model (nets, optimisers, one step,
validation), checkpoint (format, save), logs, run (start, resume, warm start,
validation, checkpoints, end).
"""

from __future__ import annotations

import os
import sys
import time

# Deterministic cuBLAS needs this before CUDA initialises.
os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")

from p2p.model import Pix2Pix  # noqa: E402 (after the environment variable)
from p2p.options import parse_args  # noqa: E402
from p2p.run import Abort, StopSignal, TrainRun  # noqa: E402


def main(argv=None) -> int:
    args = parse_args(argv, description=__doc__.splitlines()[0])
    try:
        run = TrainRun(args)               # run directory, logs, device, deterministic algorithms
        data = run.load_data()             # training and validation pairs at --size
        model = Pix2Pix(args, run.device)  # G and D drawn from --seed, Adam
        run.start(model, data)             # resume or warm start, LR schedule, config.json, start records
        stop = StopSignal()                # SIGINT/SIGTERM: stop after the current step
        step = run.start_step
        last_ckpt = time.monotonic()
        while step < run.end_step and stop.signum is None:
            t0, c0 = time.perf_counter(), time.process_time()
            losses = model.optimize(*data.batch(step))  # one D and one G update, then the LR schedules
            step += 1
            run.log_step(step, losses, t0, c0)          # means every --log-every steps; stops on NaN/inf
            if step % args.val_every == 0:
                run.validate(step)
            # Every --ckpt-every steps, and after --ckpt-minutes of wall time (a killed run loses
            # little however slow its steps); checkpoints do not change the run (data, RNG per step).
            due = step % args.ckpt_every == 0 or (
                args.ckpt_minutes > 0 and time.monotonic() - last_ckpt >= 60 * args.ckpt_minutes)
            if due and step != run.end_step:
                run.checkpoint(step)
                last_ckpt = time.monotonic()
        if stop.signum is not None:
            return run.interrupted(step, stop.signum)   # checkpoint saved; 128 + signal
        run.finish(step)                                # last validation, final checkpoint
        return 0
    except Abort as e:
        return e.code


if __name__ == "__main__":
    sys.exit(main())
