"""How fast a fresh discriminator learns to tell the teacher from a fixed fake.

    training/pix2pix/.venv/bin/python training/pix2pix/d_probe.py --checkpoint RUN --fake generator
    ... --fake blur5 --d-highpass 10    # the teacher under a 5x5 box blur, D also fed the Laplacian

A fine-tune with a GAN term starts a fresh D against a trained G: until D tells the two apart, the
GAN term sends G no signal. This trains only D (train.py's D step, G frozen, dropout as in
training) for --steps on the run's training views (its config: styles, size, sketch version;
--views overrides) and prints D's mean losses every --every steps. D_real = D_fake = ln 2 = 0.693:
D cannot tell them apart. Nothing is written. README.md "A discriminator that sees detail".
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import torch
import torch.nn.functional as F

from p2p import checkpoint
from p2p import data as D
from p2p.aligned import AlignedData
from p2p.model import Pix2Pix, d_step

PATH_KEYS = ("data_dir", "cache_dir", "bin", "run_dir", "init_from")


def blur5(real_b: torch.Tensor) -> torch.Tensor:
    """The teacher under a 5x5 box blur (keeps ~38 % of its mean |Laplacian| on the train views)."""
    return F.avg_pool2d(F.pad(real_b, (2, 2, 2, 2), mode="replicate"), 5, 1)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", type=Path, required=True,
                    help="a run directory (its latest checkpoint) or a checkpoint file: G and the data settings")
    ap.add_argument("--fake", choices=("generator", "blur5"), default="generator",
                    help="what D must tell from the teacher: the checkpoint's G, or the teacher box-blurred 5x5")
    ap.add_argument("--d-highpass", type=float, default=0.0, metavar="GAIN", help="as train.py's")
    ap.add_argument("--steps", type=int, default=250)
    ap.add_argument("--every", type=int, default=25, help="print the mean losses of each block of this many steps")
    ap.add_argument("--lr", type=float, default=2e-4, help="D's Adam LR (train.py's default)")
    ap.add_argument("--views", default=None, help="training views (train.py --views); default: the run's")
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0 = torch's default)")
    ap.add_argument("--seed", type=int, default=0, help="D's initialisation")
    a = ap.parse_args(argv)
    if a.steps < 1 or a.every < 1:
        ap.error("--steps and --every must be >= 1")

    src = a.checkpoint
    if src.is_dir():
        found = checkpoint.checkpoints(src)
        if not found:
            print(f"d_probe.py: error: no checkpoint in {src / 'checkpoints'}", file=sys.stderr)
            return 2
        src = found[-1]
    if not src.is_file():
        print(f"d_probe.py: error: {src} does not exist", file=sys.stderr)
        return 2
    ck = checkpoint.read(src)
    if ck is None:
        return 2
    cfg = dict(ck["config"])
    for k in PATH_KEYS:
        if cfg.get(k) is not None:
            cfg[k] = Path(cfg[k])
    cfg.update(lr=a.lr, d_highpass=a.d_highpass, seed=a.seed, lambda_gan=1.0, tune_heads=None)
    if a.views is not None:
        cfg.update(views=a.views, max_views=None)
    args = argparse.Namespace(**cfg)
    if a.threads > 0:
        torch.set_num_threads(a.threads)
    try:
        data = AlignedData(args)
    except D.DataError as e:
        print(f"d_probe.py: error: {e}", file=sys.stderr)
        return 3
    model = Pix2Pix(args, torch.device("cpu"))
    model.load_nets(ck, d=False)  # G from the checkpoint, D fresh from --seed
    model.train()
    print(f"{src}: G at step {ck['step']}; fake {a.fake}, --d-highpass {a.d_highpass}, D lr {a.lr}, "
          f"{data.n} training views, bf16 {args.bf16}")
    t0, block = time.perf_counter(), []
    for i in range(a.steps):
        real_a, real_b = data.batch(i)
        fake = blur5(real_b) if a.fake == "blur5" else None
        block.append(d_step(model.G, model.D, model.opt_D, real_a, real_b, model.amp, fake))
        if (i + 1) % a.every == 0 or i + 1 == a.steps:
            real = sum(r["D_real"] for r in block) / len(block)
            fake_l = sum(r["D_fake"] for r in block) / len(block)
            print(f"steps {i + 2 - len(block):4d}-{i + 1:4d}: D_real {real:.3f}  D_fake {fake_l:.3f}  "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)
            block = []
    return 0


if __name__ == "__main__":
    sys.exit(main())
