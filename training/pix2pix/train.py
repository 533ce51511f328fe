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
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import signal
import sys
import time
from pathlib import Path

# Deterministic cuBLAS needs this before CUDA initialises.
os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")

import numpy as np
import torch
import torch.nn.functional as F
from PIL import Image
from skimage.metrics import structural_similarity
from tqdm import tqdm

import data as D
from networks import UPSAMPLE_MODES, PatchDiscriminator, build_generator, init_weights

log = logging.getLogger("train")
DEFAULT_RUNS = Path.home() / ".cache" / "prot2prot" / "runs"
CKPT_FORMAT = "prot2prot-pix2pix-ckpt-1"

# Arguments that define the model or its optimisation; a resumed run must keep them.
FIXED_ON_RESUME = ("style", "size", "source_size", "sketch_resize", "ngf", "ndf", "num_downs", "upsample",
                   "no_dropout", "batch_size", "lr", "beta1", "lambda_l1", "lambda_gan", "epochs", "epochs_decay",
                   "steps", "jitter", "seed")


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    g = ap.add_argument_group("data")
    g.add_argument("--style", required=True, choices=D.STYLES)
    g.add_argument("--size", type=int, default=512, help="training size (multiple of 128, <= --source-size)")
    g.add_argument("--data-dir", type=Path, default=D.DEFAULT_DATA_DIR)
    g.add_argument("--source-size", type=int, default=512, help="size of the dataset's views")
    g.add_argument("--split", default="train")
    g.add_argument("--max-views", type=int, default=None,
                   help="train on the first N views only (view ids are prefix-stable: reproduces a run made "
                        "while the split was growing)")
    g.add_argument("--val-split", default="test", help="held-out split for validation L1 (skipped if absent)")
    g.add_argument("--cache-dir", type=Path, default=D.DEFAULT_CACHE_DIR)
    g.add_argument("--sketch-resize", choices=("native", "downscale"), default="native",
                   help="below the source size: re-draw sketches with the CLI (native) or downscale them")
    g.add_argument("--bin", type=Path, default=D.DEFAULT_BIN, help="prot2prot CLI (for native sketches)")
    g = ap.add_argument_group("model")
    g.add_argument("--ngf", type=int, default=32)
    g.add_argument("--ndf", type=int, default=64)
    g.add_argument("--num-downs", type=int, default=7, help="7 = unet_128")
    g.add_argument("--upsample", choices=UPSAMPLE_MODES, default="nearest")
    g.add_argument("--no-dropout", action="store_true")
    g = ap.add_argument_group("optimisation")
    g.add_argument("--batch-size", type=int, default=1)
    g.add_argument("--lr", type=float, default=2e-4)
    g.add_argument("--beta1", type=float, default=0.5)
    g.add_argument("--lambda-l1", type=float, default=100.0)
    g.add_argument("--lambda-gan", type=float, default=1.0,
                   help="weight of the adversarial loss; 0 = L1 only, no discriminator (much cheaper steps)")
    g.add_argument("--epochs", type=int, default=1000, help="epochs at constant LR")
    g.add_argument("--epochs-decay", type=int, default=1000, help="epochs of linear LR decay to zero")
    g.add_argument("--steps", type=int, default=None,
                   help="planned steps in total, instead of --epochs/--epochs-decay (the last half decays the LR)")
    g.add_argument("--max-steps", type=int, default=None, help="stop after this many steps in total (schedule unchanged)")
    g.add_argument("--jitter", type=float, default=286 / 256, help="resize factor before the random crop (1 = off)")
    g.add_argument("--seed", type=int, default=0)
    g = ap.add_argument_group("run")
    g.add_argument("--run-dir", type=Path, default=None, help=f"default {DEFAULT_RUNS}/<style>-<size>")
    g.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in --run-dir")
    g.add_argument("--init-from", type=Path, default=None,
                   help="start G and D from this checkpoint (file, or run directory: its latest) with a fresh "
                        "optimiser and schedule, e.g. a run at a smaller size (the nets are fully convolutional)")
    g.add_argument("--device", choices=("cpu", "cuda"), default="cpu")
    g.add_argument("--bf16", action="store_true", help="bfloat16 autocast (CPU or CUDA)")
    g.add_argument("--threads", type=int, default=0, help="torch CPU threads (0 = torch default)")
    g.add_argument("--ckpt-every", type=int, default=500)
    g.add_argument("--keep", type=int, default=3, help="checkpoints to keep (older ones are deleted)")
    g.add_argument("--log-every", type=int, default=10)
    g.add_argument("--val-every", type=int, default=1000)
    g.add_argument("--val-max", type=int, default=32, help="held-out views used for validation L1")
    a = ap.parse_args(argv)
    if a.size % 2 ** a.num_downs:
        ap.error(f"--size {a.size} must be divisible by {2 ** a.num_downs} (2**--num-downs)")
    if a.run_dir is None:
        a.run_dir = DEFAULT_RUNS / f"{a.style}-{a.size}"
    if a.jitter < 1.0:
        ap.error("--jitter must be >= 1")
    if a.steps is not None and a.steps < 1:
        ap.error("--steps must be >= 1")
    if a.init_from is not None and a.resume:
        ap.error("--init-from starts a new run; it cannot be combined with --resume")
    return a


# ------------------------------------------------------------------ helpers


def setup_logging(run_dir: Path) -> None:
    class TqdmHandler(logging.Handler):
        def emit(self, record):
            tqdm.write(self.format(record), file=sys.stderr)

    fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s", "%Y-%m-%d %H:%M:%S")
    fh = logging.FileHandler(run_dir / "train.log")
    fh.setFormatter(fmt)
    th = TqdmHandler()
    th.setFormatter(fmt)
    log.handlers[:] = [fh, th]
    log.setLevel(logging.INFO)
    log.propagate = False


class JsonLog:
    def __init__(self, path: Path):
        self.f = open(path, "a", buffering=1)

    def write(self, **rec) -> None:
        rec["time"] = round(time.time(), 3)
        self.f.write(json.dumps(rec) + "\n")


def step_rng(seed: int, step: int) -> torch.Generator:
    # Jitter for step s depends only on (seed, s): a resumed run sees the same crops.
    return torch.Generator().manual_seed((seed * 1_000_003 + step) % (2 ** 63))


def epoch_order(seed: int, epoch: int, n: int) -> torch.Tensor:
    return torch.randperm(n, generator=torch.Generator().manual_seed((seed * 7_919 + epoch + 1) % (2 ** 63)))


def batch_tensors(sketches: np.ndarray, targets: np.ndarray, idx: list[int], size: int, jitter: float,
                  rng: torch.Generator | None) -> tuple[torch.Tensor, torch.Tensor]:
    """NCHW float in [-1, 1]; with jitter, both images get the same resize and crop."""
    a = torch.from_numpy(D.to_tensor_np(np.stack([sketches[i] for i in idx])))
    b = torch.from_numpy(D.to_tensor_np(np.stack([targets[i] for i in idx])))
    load = int(round(size * jitter))
    if rng is None or load == size:
        return a, b
    ab = torch.cat([a, b], 1)
    # Bicubic like the original's PIL resize; clamp the overshoot back into range.
    ab = F.interpolate(ab, size=(load, load), mode="bicubic", align_corners=False).clamp_(-1, 1)
    out = torch.empty(len(idx), 6, size, size)
    for k in range(len(idx)):
        y, x = (int(v) for v in torch.randint(0, load - size + 1, (2,), generator=rng))
        out[k] = ab[k, :, y:y + size, x:x + size]
    return out[:, :3].contiguous(), out[:, 3:].contiguous()


def checkpoints(run_dir: Path) -> list[Path]:
    return sorted((run_dir / "checkpoints").glob("ckpt-*.pt"))


def read_checkpoint(path: Path) -> dict | None:
    """A checkpoint of this trainer, or None (logged) if the file is something else."""
    ck = torch.load(path, map_location="cpu", weights_only=False)
    if ck.get("format") != CKPT_FORMAT:
        log.error("%s is not a checkpoint of this trainer", path)
        return None
    return ck


def save_checkpoint(run_dir: Path, state: dict, keep: int) -> Path:
    d = run_dir / "checkpoints"
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"ckpt-{state['step']:08d}.pt"
    tmp = path.with_suffix(".pt.tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)  # atomic: a kill during the save never corrupts the latest checkpoint
    for old in checkpoints(run_dir)[:-keep] if keep > 0 else []:
        old.unlink()
    return path


def preview(path: Path, sketch: torch.Tensor, target: torch.Tensor, fake: torch.Tensor) -> None:
    imgs = [D.to_image_np(t[None].float().numpy()) for t in (sketch, target, fake)]
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(imgs, axis=1)).save(path)


def train_step(G, Dn, opt_G, opt_D, real_a: torch.Tensor, real_b: torch.Tensor, amp: dict,
               lambda_l1: float, lambda_gan: float = 1.0) -> dict[str, float]:
    """One pix2pix update: D on (real, generated) pairs, then G (GAN + L1).

    lambda_gan 0 trains G on L1 alone and never runs D: measured here (bf16,
    2 cores) 0.224 vs 0.268 s a step at 256², 0.62 vs 0.96 s at 512².
    """
    bce = F.binary_cross_entropy_with_logits
    with torch.autocast(**amp):
        fake_b = G(real_a)
    out: dict[str, float] = {}
    if lambda_gan > 0:
        # Discriminator: real pairs -> 1, generated pairs -> 0 (halved, as in pix2pix).
        for p in Dn.parameters():
            p.requires_grad_(True)
        opt_D.zero_grad(set_to_none=True)
        with torch.autocast(**amp):
            pred_fake = Dn(torch.cat([real_a, fake_b.detach()], 1)).float()
            pred_real = Dn(torch.cat([real_a, real_b], 1)).float()
        loss_d_fake = bce(pred_fake, torch.zeros_like(pred_fake))
        loss_d_real = bce(pred_real, torch.ones_like(pred_real))
        loss_d = 0.5 * (loss_d_fake + loss_d_real)
        loss_d.backward()
        opt_D.step()
        out.update(D_real=loss_d_real.item(), D_fake=loss_d_fake.item())
        for p in Dn.parameters():
            p.requires_grad_(False)
    # Generator: fool D (if any), stay close to the teacher in L1.
    opt_G.zero_grad(set_to_none=True)
    loss_g_l1 = F.l1_loss(fake_b.float(), real_b) * lambda_l1
    loss_g = loss_g_l1
    if lambda_gan > 0:
        with torch.autocast(**amp):
            pred_fake = Dn(torch.cat([real_a, fake_b], 1)).float()
        loss_g_gan = bce(pred_fake, torch.ones_like(pred_fake))
        loss_g = loss_g + lambda_gan * loss_g_gan
        out["G_GAN"] = loss_g_gan.item()
    loss_g.backward()
    opt_G.step()
    out["G_L1"] = loss_g_l1.item()
    return out


# ------------------------------------------------------------------ main


def main(argv=None) -> int:
    args = parse_args(argv)
    run_dir: Path = args.run_dir
    existing = checkpoints(run_dir) if run_dir.is_dir() else []
    if existing and not args.resume:
        print(f"error: {run_dir} already has checkpoints; pass --resume to continue, or another --run-dir",
              file=sys.stderr)
        return 2
    if args.resume and not existing:
        print(f"error: --resume: no checkpoint in {run_dir / 'checkpoints'}", file=sys.stderr)
        return 2
    run_dir.mkdir(parents=True, exist_ok=True)
    setup_logging(run_dir)
    jlog = JsonLog(run_dir / "log.jsonl")

    if args.device == "cuda" and not torch.cuda.is_available():
        log.error("--device cuda: CUDA is not available")
        return 2
    device = torch.device(args.device)
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True, warn_only=True)
    torch.backends.cudnn.benchmark = False

    # ---- data
    try:
        views = D.list_views(args.data_dir, args.split, args.source_size, args.style)
        if args.max_views is not None:
            if args.max_views < 1:
                raise D.DataError(f"--max-views must be at least 1, got {args.max_views}")
            views = views[: args.max_views]
        sk, tg = D.load_arrays(views, args.split, args.source_size, args.size, args.style,
                               cache_dir=args.cache_dir, sketch_resize=args.sketch_resize, binary=args.bin,
                               progress=tqdm)
        try:
            vviews = D.list_views(args.data_dir, args.val_split, args.source_size, args.style)[: args.val_max]
            vsk, vtg = D.load_arrays(vviews, args.val_split, args.source_size, args.size, args.style,
                                     cache_dir=args.cache_dir, sketch_resize=args.sketch_resize,
                                     binary=args.bin, progress=tqdm)
        except D.DataError as e:
            log.warning("no validation (%s)", e)
            vviews, vsk, vtg = [], None, None
    except D.DataError as e:
        log.error("%s", e)
        return 3
    n = len(views)
    if vviews and {v.meta["structure"] for v in vviews} & {v.meta["structure"] for v in views}:
        log.warning("validation structures overlap the training structures: validation L1 is optimistic")
    spe = max(1, n // args.batch_size)  # steps per epoch

    # ---- models
    torch.manual_seed(args.seed)
    arch = {"num_downs": args.num_downs, "ngf": args.ngf, "dropout": not args.no_dropout, "upsample": args.upsample}
    G = build_generator(arch).to(device)
    Dn = PatchDiscriminator(in_ch=6, ndf=args.ndf).to(device)
    init_weights(G)
    init_weights(Dn)
    opt_G = torch.optim.Adam(G.parameters(), lr=args.lr, betas=(args.beta1, 0.999))
    opt_D = torch.optim.Adam(Dn.parameters(), lr=args.lr, betas=(args.beta1, 0.999))
    if args.steps is not None:
        const_steps = args.steps // 2
        decay_steps = args.steps - const_steps
    else:
        const_steps, decay_steps = args.epochs * spe, args.epochs_decay * spe

    start_step, wall_s = 0, 0.0
    init_info = None  # the warm-start checkpoint, kept in every checkpoint for provenance
    if args.resume:
        ck_path = existing[-1]
        ck = read_checkpoint(ck_path)
        if ck is None:
            return 2
        changed = {k: (ck["config"].get(k), getattr(args, k)) for k in FIXED_ON_RESUME if ck["config"].get(k) != getattr(args, k)}
        if changed:
            log.error("--resume: these settings differ from the checkpoint (checkpoint, now): %s", changed)
            return 2
        if ck["data"]["n_train"] != n:
            log.warning("training set changed since the checkpoint: %d -> %d views (the LR schedule stays as planned)",
                        ck["data"]["n_train"], n)
        # The schedule stays as first planned, so the LR curve is continuous.
        const_steps, decay_steps = ck["schedule"]["const_steps"], ck["schedule"]["decay_steps"]
        G.load_state_dict(ck["G"])
        Dn.load_state_dict(ck["D"])
        opt_G.load_state_dict(ck["opt_G"])
        opt_D.load_state_dict(ck["opt_D"])
        torch.set_rng_state(ck["rng"]["torch"])
        if device.type == "cuda" and ck["rng"].get("cuda") is not None:
            torch.cuda.set_rng_state(ck["rng"]["cuda"])
        start_step, wall_s = ck["step"], ck["wall_s"]
        init_info = ck.get("init")
        log.info("resumed from %s at step %d", ck_path, start_step)
    else:
        if args.init_from is not None:
            src = args.init_from
            if src.is_dir():
                found = checkpoints(src)
                if not found:
                    log.error("--init-from: no checkpoint in %s", src / "checkpoints")
                    return 2
                src = found[-1]
            if not src.is_file():
                log.error("--init-from: %s does not exist", src)
                return 2
            ck = read_checkpoint(src)
            if ck is None:
                return 2
            if ck["arch"] != arch:
                log.error("--init-from: architecture differs (checkpoint %s, now %s)", ck["arch"], arch)
                return 2
            G.load_state_dict(ck["G"])
            Dn.load_state_dict(ck["D"])
            init_info = {"checkpoint": str(src), "step": ck["step"], "size": ck["config"]["size"],
                         "wall_s": ck["wall_s"], "n_train": ck["data"]["n_train"],
                         "initialised_from": ck.get("init")}  # the whole warm-start chain
            (run_dir / "init_from.json").write_text(json.dumps(init_info, indent=2) + "\n")
            log.info("initialised G and D from %s (step %d at size %s)", src, ck["step"], ck["config"]["size"])
            del ck
        (run_dir / "config.json").write_text(json.dumps({k: str(v) if isinstance(v, Path) else v
                                                         for k, v in vars(args).items()}, indent=2) + "\n")

    total_steps = const_steps + decay_steps

    def lr_factor(step: int) -> float:
        return 1.0 - max(0, step - const_steps) / max(1, decay_steps)

    sched_G = torch.optim.lr_scheduler.LambdaLR(opt_G, lr_factor)
    sched_D = torch.optim.lr_scheduler.LambdaLR(opt_D, lr_factor)
    if args.resume:
        sched_G.load_state_dict(ck["sched_G"])
        sched_D.load_state_dict(ck["sched_D"])
        del ck
    end_step = min(total_steps, args.max_steps) if args.max_steps is not None else total_steps

    amp = dict(device_type=device.type, dtype=torch.bfloat16, enabled=args.bf16)
    data_info = {"n_train": n, "n_val": len(vviews), "split": args.split, "val_split": args.val_split,
                 "source_size": args.source_size, "size": args.size, "sketch_version": D.sketch_version(views),
                 "sketch_resize": args.sketch_resize if args.size != args.source_size else "none",
                 "data_dir": str(args.data_dir), "view_ids": f"{views[0].id}-{views[-1].id}"}
    n_params = sum(p.numel() for p in G.parameters())
    log.info("style %s, size %d, %d training views (%d steps/epoch), %d validation views; G %.2fM params, "
             "device %s, bf16 %s, threads %d; steps %d -> %d of %d",
             args.style, args.size, n, spe, len(vviews), n_params / 1e6, device, args.bf16,
             torch.get_num_threads(), start_step, end_step, total_steps)
    jlog.write(type="start", step=start_step, end_step=end_step, total_steps=total_steps, data=data_info,
               device=str(device), bf16=args.bf16, threads=torch.get_num_threads(), g_params=n_params)

    def state(step: int) -> dict:
        return {"format": CKPT_FORMAT, "step": step, "wall_s": wall_s, "arch": arch,
                "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
                "schedule": {"const_steps": const_steps, "decay_steps": decay_steps, "steps_per_epoch": spe},
                "data": data_info, "init": init_info, "G": G.state_dict(), "D": Dn.state_dict(),
                "opt_G": opt_G.state_dict(), "opt_D": opt_D.state_dict(),
                "sched_G": sched_G.state_dict(), "sched_D": sched_D.state_dict(),
                "rng": {"torch": torch.get_rng_state(),
                        "cuda": torch.cuda.get_rng_state() if device.type == "cuda" else None},
                "torch": torch.__version__, "git_commit": D.git_commit()}

    def validate(step: int) -> None:
        # L1 in the training units and SSIM on 8-bit images as evaluate.py measures it, with the
        # training time so far: the log is the quality-against-training-time curve.
        if not vviews:
            return
        G.eval()
        total, ssim = 0.0, 0.0
        with torch.no_grad(), torch.autocast(**amp):
            for i in range(len(vviews)):
                a, b = batch_tensors(vsk, vtg, [i], args.size, 1.0, None)
                fake = G(a.to(device)).float().cpu()
                total += F.l1_loss(fake, b).item()
                ssim += structural_similarity(np.asarray(vtg[i]), D.to_image_np(fake.numpy()), channel_axis=-1,
                                              data_range=255)
                if i == 0:
                    preview(run_dir / "previews" / f"step-{step:08d}.png", a[0], b[0], fake[0])
        G.train()
        val_l1, val_ssim = total / len(vviews), ssim / len(vviews)
        log.info("step %d: validation L1 %.4f, SSIM %.4f (%d held-out views, %.0f s of training)",
                 step, val_l1, val_ssim, len(vviews), wall_s)
        jlog.write(type="val", step=step, val_l1=round(val_l1, 6), val_ssim=round(val_ssim, 5), n=len(vviews),
                   wall_s=round(wall_s, 1))

    stop = {"sig": None}

    def on_signal(signum, frame):
        if stop["sig"] is not None:  # second signal: give up at once
            raise KeyboardInterrupt
        stop["sig"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    G.train()
    Dn.train()
    acc: dict[str, float] = {}
    t_int, c_int, n_int = 0.0, 0.0, 0
    step = start_step
    bar = tqdm(total=end_step, initial=start_step, unit="step", dynamic_ncols=True, file=sys.stderr)
    while step < end_step and stop["sig"] is None:
        t0, c0 = time.perf_counter(), time.process_time()
        epoch, pos = divmod(step, spe)
        order = epoch_order(args.seed, epoch, n)
        idx = [int(i) for i in order[pos * args.batch_size:(pos + 1) * args.batch_size]]
        real_a, real_b = batch_tensors(sk, tg, idx, args.size, args.jitter, step_rng(args.seed, step))
        real_a, real_b = real_a.to(device), real_b.to(device)

        losses = train_step(G, Dn, opt_G, opt_D, real_a, real_b, amp, args.lambda_l1, args.lambda_gan)
        sched_G.step()
        sched_D.step()
        step += 1

        if not all(math.isfinite(v) for v in losses.values()):
            log.error("step %d: non-finite loss %s; stopping without saving (resume from the last checkpoint)",
                      step, losses)
            return 1
        dt = time.perf_counter() - t0
        wall_s += dt
        t_int += dt
        c_int += time.process_time() - c0  # CPU seconds: steadier than wall time on a shared machine
        n_int += 1
        for k, v in losses.items():
            acc[k] = acc.get(k, 0.0) + v
        bar.update(1)
        if step % args.log_every == 0 or step == end_step:
            means = {k: round(v / n_int, 5) for k, v in acc.items()}
            lr = opt_G.param_groups[0]["lr"]
            bar.set_postfix(L1=f"{means['G_L1']:.3f}", s_step=f"{t_int / n_int:.2f}")
            jlog.write(type="train", step=step, epoch=round(step / spe, 4), lr=lr, s_per_step=round(t_int / n_int, 4),
                       cpu_s_per_step=round(c_int / n_int, 4),
                       **means)
            log.info("step %d epoch %.2f lr %.3g  %s  %.3f s/step", step, step / spe, lr,
                     " ".join(f"{k} {v:.4f}" for k, v in means.items()), t_int / n_int)
            acc, t_int, c_int, n_int = {}, 0.0, 0.0, 0
        if step % args.val_every == 0:
            validate(step)
        if step % args.ckpt_every == 0 and step != end_step:
            log.info("checkpoint %s", save_checkpoint(run_dir, state(step), args.keep))
    bar.close()

    if stop["sig"] is not None:
        path = save_checkpoint(run_dir, state(step), args.keep)
        name = signal.Signals(stop["sig"]).name
        log.info("%s at step %d: saved %s; continue with --resume", name, step, path)
        jlog.write(type="interrupted", step=step, signal=name, checkpoint=str(path))
        return 128 + stop["sig"]
    if step != start_step and step % args.val_every:
        validate(step)
    path = save_checkpoint(run_dir, state(step), args.keep)
    log.info("done at step %d (%.1f s of training): %s", step, wall_s, path)
    jlog.write(type="done", step=step, wall_s=round(wall_s, 2), checkpoint=str(path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
