"""One training run of train.py: its directory and logs, the device, the
start (resume or warm start, LR schedule, config.json), per-step logging,
validation with previews, checkpoints, and the end (done or interrupted).

Run directory (--run-dir):
    config.json           arguments of the first start
    train.log, log.jsonl  human log and machine log (losses, LR, step times, validation)
    init_from.json        the warm start (--init-from), if any
    checkpoints/ckpt-NNNNNNNN.pt   every --ckpt-every steps or --ckpt-minutes, at the end, and on SIGINT/SIGTERM
    previews/step-NNNNNNNN.png     sketch | teacher | generator on a held-out view
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time
from pathlib import Path

import numpy as np
import torch
from PIL import Image

from . import checkpoint, onnx_import
from . import data as D
from .aligned import AlignedData
from .logs import JsonLog, StepLog, setup_logging
from .model import Pix2Pix
from .options import BEFORE_OPTION, FIXED_ON_RESUME, config_dict


class Abort(Exception):
    """Ends train.py with exit status `code`; the reason has been logged (or printed) already."""

    def __init__(self, code: int):
        super().__init__(code)
        self.code = code


class StopSignal:
    """SIGINT/SIGTERM ask the training loop to stop after the current step (train.py then saves a
    checkpoint and exits with 128 + the signal); a second signal interrupts at once."""

    def __init__(self):
        self.signum: int | None = None
        signal.signal(signal.SIGINT, self._on_signal)
        signal.signal(signal.SIGTERM, self._on_signal)

    def _on_signal(self, signum, frame):
        if self.signum is not None:  # second signal: give up at once
            raise KeyboardInterrupt
        self.signum = signum


def preview(path: Path, sketch: torch.Tensor, target: torch.Tensor, fake: torch.Tensor) -> None:
    """sketch | teacher | generator, one row per style."""
    def img(t: torch.Tensor) -> np.ndarray:
        return D.to_image_np(t[None].float().numpy())

    rows = [np.concatenate([img(sketch), img(target[k:k + 3]), img(fake[k:k + 3])], axis=1)
            for k in range(0, target.shape[0], 3)]
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(rows, axis=0)).save(path)


class TrainRun:
    """Opening a run checks --run-dir against --resume, starts the logs and sets up the device
    (threads, deterministic algorithms); Abort on a problem."""

    def __init__(self, args):
        self.args = args
        self.dir: Path = args.run_dir
        self.existing = checkpoint.checkpoints(self.dir) if self.dir.is_dir() else []
        if self.existing and not args.resume:
            print(f"error: {self.dir} already has checkpoints; pass --resume to continue, or another --run-dir",
                  file=sys.stderr)
            raise Abort(2)
        if args.resume and not self.existing:
            print(f"error: --resume: no checkpoint in {self.dir / 'checkpoints'}", file=sys.stderr)
            raise Abort(2)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.log = setup_logging(self.dir)
        self.jlog = JsonLog(self.dir / "log.jsonl")
        if args.device == "cuda" and not torch.cuda.is_available():
            self.log.error("--device cuda: CUDA is not available")
            raise Abort(2)
        self.device = torch.device(args.device)
        if args.threads:
            torch.set_num_threads(args.threads)
        torch.use_deterministic_algorithms(True, warn_only=True)
        torch.backends.cudnn.benchmark = False
        self.start_step, self.wall_s = 0, 0.0
        self.init = None  # the warm-start checkpoint, kept in every checkpoint for provenance

    def load_data(self) -> AlignedData:
        try:
            return AlignedData(self.args)
        except D.DataError as e:
            self.log.error("%s", e)
            raise Abort(3)

    # ---------------------------------------------------------------- start

    def start(self, model: Pix2Pix, data: AlignedData) -> None:
        """Resumes from the latest checkpoint (--resume) or starts fresh, from --init-from if given
        (writing config.json), sets the LR schedule and writes the start records."""
        args, self.model, self.data = self.args, model, data
        spe = data.steps_per_epoch
        if args.steps is not None:
            const_steps = args.steps // 2
            decay_steps = args.steps - const_steps
        else:
            const_steps, decay_steps = args.epochs * spe, args.epochs_decay * spe
        ck = None
        if args.resume:
            ck = self._resume(self.existing[-1])
            # The schedule stays as first planned, so the LR curve is continuous.
            const_steps, decay_steps = ck["schedule"]["const_steps"], ck["schedule"]["decay_steps"]
        else:
            if args.init_from is not None:
                self._warm_start(args.init_from)
            elif getattr(args, "init_from_onnx", None) is not None:
                self._warm_start_onnx(args.init_from_onnx)
            (self.dir / "config.json").write_text(json.dumps(config_dict(args), indent=2) + "\n")
        model.set_schedule(const_steps, decay_steps, ck)
        del ck
        self.schedule = {"const_steps": const_steps, "decay_steps": decay_steps, "steps_per_epoch": spe}
        total_steps = const_steps + decay_steps
        self.end_step = min(total_steps, args.max_steps) if args.max_steps is not None else total_steps

        trained = "" if model.n_trained == model.n_params else f" ({model.n_trained:,} trained: --tune-heads)"
        self.log.info("style %s, size %d, %d training views (%d steps/epoch), %d validation views; G %.2fM params%s, "
                      "device %s, bf16 %s, threads %d; steps %d -> %d of %d",
                      args.style, args.size, data.n, spe, len(data.val_views), model.n_params / 1e6, trained,
                      self.device, args.bf16, torch.get_num_threads(), self.start_step, self.end_step, total_steps)
        self.jlog.write(type="start", step=self.start_step, end_step=self.end_step, total_steps=total_steps,
                        data=data.info, device=str(self.device), bf16=args.bf16, threads=torch.get_num_threads(),
                        g_params=model.n_params, g_params_trained=model.n_trained)
        if not args.resume and args.d_warmup:
            self._warm_up_d(model, data, args.d_warmup)
        model.train()
        self.steps = StepLog(self.log, self.jlog, self.start_step, self.end_step, spe, args.log_every)

    def _warm_up_d(self, model, data, steps: int) -> None:
        """--d-warmup: D-only steps on the first training batches; logs D's losses at the start and end."""
        t0 = time.perf_counter()
        losses = model.warm_up_d(data.batch(i) for i in range(steps))
        tenth = max(1, steps // 10)

        def mean(rows: list[dict[str, float]], k: str) -> float:
            return sum(r[k] for r in rows) / len(rows)

        first, last = losses[:tenth], losses[-tenth:]
        rec = {f"{k}_{when}": round(mean(rows, k), 5) for when, rows in (("first", first), ("last", last))
               for k in ("D_real", "D_fake")}
        secs = time.perf_counter() - t0
        self.log.info("D warm-up: %d D-only steps in %.0f s; D_real/D_fake %.4f/%.4f over the first %d, "
                      "%.4f/%.4f over the last %d (ln 2 = 0.6931: D cannot tell them apart)", steps, secs,
                      rec["D_real_first"], rec["D_fake_first"], tenth, rec["D_real_last"], rec["D_fake_last"], tenth)
        self.jlog.write(type="d_warmup", steps=steps, s=round(secs, 1), **rec)

    def _resume(self, ck_path: Path) -> dict:
        """Loads weights, optimiser states, the RNG, step and training time; the checkpoint (for the
        schedule and the schedulers)."""
        args, model = self.args, self.model
        ck = checkpoint.read(ck_path)
        if ck is None:
            raise Abort(2)
        was = {k: ck["config"].get(k, BEFORE_OPTION.get(k)) for k in FIXED_ON_RESUME}
        changed = {k: (was[k], getattr(args, k)) for k in FIXED_ON_RESUME if was[k] != getattr(args, k)}
        # The sketches fed, not the option: --sketch-version of the dataset's own changes nothing.
        versions = (ck["data"].get("sketch_version"), self.data.info["sketch_version"])
        if versions[0] != versions[1]:
            changed["sketch_version"] = versions
        if changed:
            self.log.error("--resume: these settings differ from the checkpoint (checkpoint, now): %s", changed)
            raise Abort(2)
        if ck["data"]["n_train"] != self.data.n:
            self.log.warning("training set changed since the checkpoint: %d -> %d views (the LR schedule stays as "
                             "planned)", ck["data"]["n_train"], self.data.n)
        model.load_nets(ck)
        model.load_optimisers(ck)
        torch.set_rng_state(ck["rng"]["torch"])
        if self.device.type == "cuda" and ck["rng"].get("cuda") is not None:
            torch.cuda.set_rng_state(ck["rng"]["cuda"])
        self.start_step, self.wall_s = ck["step"], ck["wall_s"]
        self.init = ck.get("init")
        self.log.info("resumed from %s at step %d", ck_path, self.start_step)
        return ck

    def _warm_start(self, src: Path) -> None:
        """G and D from another run's checkpoint (file, or run directory: its latest); init_from.json."""
        if src.is_dir():
            found = checkpoint.checkpoints(src)
            if not found:
                self.log.error("--init-from: no checkpoint in %s", src / "checkpoints")
                raise Abort(2)
            src = found[-1]
        if not src.is_file():
            self.log.error("--init-from: %s does not exist", src)
            raise Abort(2)
        ck = checkpoint.read(src)
        if ck is None:
            raise Abort(2)
        if ck["arch"] != self.model.arch:
            self.log.error("--init-from: architecture differs (checkpoint %s, now %s)", ck["arch"], self.model.arch)
            raise Abort(2)
        # A D that sees other inputs (--d-highpass) cannot take the old D's weights: it starts fresh.
        was_hp = ck["config"].get("d_highpass", BEFORE_OPTION["d_highpass"])
        same_d = was_hp == self.model.d_highpass
        self.model.load_nets(ck, d=same_d)
        self.init = {"checkpoint": str(src), "step": ck["step"], "size": ck["config"]["size"],
                     "wall_s": ck["wall_s"], "n_train": ck["data"]["n_train"],
                     "sketch_version": ck["data"].get("sketch_version"),
                     "initialised_from": ck.get("init")}  # the whole warm-start chain
        self._check_warm_version("--init-from")
        (self.dir / "init_from.json").write_text(json.dumps(self.init, indent=2) + "\n")
        self.log.info("initialised G%s from %s (step %d at size %s)%s", " and D" if same_d else "", src, ck["step"],
                      ck["config"]["size"], "" if same_d else f"; D fresh (--d-highpass {was_hp} there)")

    def _warm_start_onnx(self, spec: str) -> None:
        """G from shipped ONNX models (D stays freshly initialised); init_from.json."""
        try:
            self.init = onnx_import.load(spec, self.model.G)
        except onnx_import.OnnxImportError as e:
            self.log.error("--init-from-onnx: %s", e)
            raise Abort(2)
        self._check_warm_version("--init-from-onnx")
        (self.dir / "init_from.json").write_text(json.dumps(self.init, indent=2) + "\n")
        self.log.info("initialised G from %s (their golden outputs reproduced); D fresh", spec)

    def _check_warm_version(self, option: str) -> None:
        """Weights trained on another sketch version start a run only as a plain warm start: tuned
        heads would share a trunk with entries fed another encoding."""
        was, now = self.init.get("sketch_version"), self.data.info["sketch_version"]
        if was is None or was == now:
            return
        if getattr(self.args, "tune_heads", None):
            self.log.error("%s: the trunk was trained on sketch version %s, this run feeds %s; --tune-heads "
                           "needs the trunk's own version", option, was, now)
            raise Abort(2)
        self.log.warning("%s: the weights were trained on sketch version %s, this run feeds %s (a warm start "
                         "across encodings)", option, was, now)

    # ---------------------------------------------------------------- steps

    def log_step(self, step: int, losses: dict[str, float], t0: float, c0: float) -> None:
        """Books step `step` (just done; begun at perf_counter t0, process_time c0); Abort(1) on a
        non-finite loss."""
        if not all(math.isfinite(v) for v in losses.values()):
            self.log.error("step %d: non-finite loss %s; stopping without saving (resume from the last checkpoint)",
                           step, losses)
            raise Abort(1)
        dt = time.perf_counter() - t0
        self.wall_s += dt
        self.steps.add(step, losses, dt, time.process_time() - c0, self.model.lr)

    def validate(self, step: int) -> None:
        """L1 and SSIM on the held-out views, with the training time so far (the log is the
        quality-against-training-time curve), and a preview; nothing without validation views."""
        if not self.data.val_views:
            return
        val_l1, by_style, first = self.model.validate(self.data)
        preview(self.dir / "previews" / f"step-{step:08d}.png", *first)
        n = len(self.data.val_views)
        val_ssim = sum(by_style.values()) / len(by_style)
        per = "" if len(by_style) == 1 else " (" + ", ".join(f"{s} {v:.4f}" for s, v in by_style.items()) + ")"
        self.log.info("step %d: validation L1 %.4f, SSIM %.4f%s (%d held-out views, %.0f s of training)",
                      step, val_l1, val_ssim, per, n, self.wall_s)
        self.jlog.write(type="val", step=step, val_l1=round(val_l1, 6), val_ssim=round(val_ssim, 5),
                        **({} if len(by_style) == 1 else {"val_ssim_by_style": {s: round(v, 5) for s, v in
                                                                                 by_style.items()}}),
                        n=n, wall_s=round(self.wall_s, 1))

    def save(self, step: int) -> Path:
        state = checkpoint.make_state(step, self.wall_s, self.model, config_dict(self.args), self.schedule,
                                      self.data.info, self.init)
        return checkpoint.save(self.dir, state, self.args.keep)

    def checkpoint(self, step: int) -> None:
        self.log.info("checkpoint %s", self.save(step))

    # ---------------------------------------------------------------- end

    def interrupted(self, step: int, signum: int) -> int:
        """Saves a checkpoint after a SIGINT/SIGTERM; the exit status 128 + signum."""
        self.steps.close()
        path = self.save(step)
        name = signal.Signals(signum).name
        self.log.info("%s at step %d: saved %s; continue with --resume", name, step, path)
        self.jlog.write(type="interrupted", step=step, signal=name, checkpoint=str(path))
        return 128 + signum

    def finish(self, step: int) -> None:
        """Validates at the last step (unless just done) and saves the final checkpoint."""
        self.steps.close()
        if step != self.start_step and step % self.args.val_every:
            self.validate(step)
        path = self.save(step)
        self.log.info("done at step %d (%.1f s of training): %s", step, self.wall_s, path)
        self.jlog.write(type="done", step=step, wall_s=round(self.wall_s, 2), checkpoint=str(path))
