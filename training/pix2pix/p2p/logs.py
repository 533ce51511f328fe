"""train.py's logs: train.log (human; also on stderr, above the progress bar),
log.jsonl (machine: one JSON record a line, with the time) and the progress bar
with the per-interval means of the losses and step times."""

from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path

from tqdm import tqdm

LOGGER = "p2p"  # the package's modules log to children of this logger


def setup_logging(run_dir: Path) -> logging.Logger:
    """Sends the package's log records to <run_dir>/train.log and to stderr."""

    class TqdmHandler(logging.Handler):
        def emit(self, record):
            tqdm.write(self.format(record), file=sys.stderr)

    fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s", "%Y-%m-%d %H:%M:%S")
    fh = logging.FileHandler(run_dir / "train.log")
    fh.setFormatter(fmt)
    th = TqdmHandler()
    th.setFormatter(fmt)
    log = logging.getLogger(LOGGER)
    log.handlers[:] = [fh, th]
    log.setLevel(logging.INFO)
    log.propagate = False
    return log


class JsonLog:
    def __init__(self, path: Path):
        self.f = open(path, "a", buffering=1)

    def write(self, **rec) -> None:
        rec["time"] = round(time.time(), 3)
        self.f.write(json.dumps(rec) + "\n")


class StepLog:
    """Per-step bookkeeping: the progress bar, and every `every` steps (and at end_step) the means
    of the losses, the LR and the wall and CPU seconds per step, to log.jsonl and train.log."""

    def __init__(self, log: logging.Logger, jlog: JsonLog, start_step: int, end_step: int,
                 steps_per_epoch: int, every: int):
        self.log, self.jlog = log, jlog
        self.end_step, self.spe, self.every = end_step, steps_per_epoch, every
        self.bar = tqdm(total=end_step, initial=start_step, unit="step", dynamic_ncols=True, file=sys.stderr)
        self._reset()

    def _reset(self) -> None:
        self.acc: dict[str, float] = {}
        self.t_int, self.c_int, self.n_int = 0.0, 0.0, 0

    def add(self, step: int, losses: dict[str, float], wall_s: float, cpu_s: float, lr: float) -> None:
        self.t_int += wall_s
        self.c_int += cpu_s  # CPU seconds: steadier than wall time on a shared machine
        self.n_int += 1
        for k, v in losses.items():
            self.acc[k] = self.acc.get(k, 0.0) + v
        self.bar.update(1)
        if step % self.every == 0 or step == self.end_step:
            n, spe = self.n_int, self.spe
            means = {k: round(v / n, 5) for k, v in self.acc.items()}
            self.bar.set_postfix(L1=f"{means['G_L1']:.3f}", s_step=f"{self.t_int / n:.2f}")
            self.jlog.write(type="train", step=step, epoch=round(step / spe, 4), lr=lr,
                            s_per_step=round(self.t_int / n, 4), cpu_s_per_step=round(self.c_int / n, 4), **means)
            self.log.info("step %d epoch %.2f lr %.3g  %s  %.3f s/step", step, step / spe, lr,
                          " ".join(f"{k} {v:.4f}" for k, v in means.items()), self.t_int / n)
            self._reset()

    def close(self) -> None:
        self.bar.close()
