"""train.py's command line: the options, their checks, and the settings a
resumed run must keep."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import cpuinfo
from . import data as D
from .networks import DEFAULT_INNER_MULT, UPSAMPLE_MODES
from .paths import DEFAULT_RUNS

# Arguments that define the model or its optimisation; a resumed run must keep them.
FIXED_ON_RESUME = ("style", "size", "source_size", "sketch_resize", "ngf", "inner_mult", "ndf", "num_downs", "upsample",
                   "no_dropout", "batch_size", "lr", "beta1", "lambda_l1", "lambda_gan", "lambda_ssim", "lambda_grad", "lambda_rare", "d_highpass", "tune_heads", "epochs", "epochs_decay",
                   "steps", "jitter", "seed")
# Their values in checkpoints written before the option existed.
BEFORE_OPTION = {"inner_mult": DEFAULT_INNER_MULT, "lambda_ssim": 0.0, "lambda_grad": 0.0, "lambda_rare": 0.0, "d_highpass": 0.0, "tune_heads": None}


def parse_args(argv=None, description: str | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    g = ap.add_argument_group("data")
    g.add_argument("--style", required=True,
                   help=f"one of {', '.join(D.STYLES)}; several, comma-separated, or 'all': one generator with a "
                        "shared trunk and an RGB output per style (the styles are learnt together)")
    g.add_argument("--size", type=int, default=512, help="training size (multiple of 128, <= --source-size)")
    g.add_argument("--data-dir", type=Path, default=D.DEFAULT_DATA_DIR)
    g.add_argument("--source-size", type=int, default=512, help="size of the dataset's views")
    g.add_argument("--split", default="train")
    g.add_argument("--max-views", type=int, default=None,
                   help="train on the first N views only (view ids are prefix-stable: reproduces a run made "
                        "while the split was growing)")
    g.add_argument("--views", type=str, default=None, metavar="IDS",
                   help="train on exactly these view ids, comma-separated ids or ranges (e.g. "
                        "'0-618,620-1089'; a run records its own in the checkpoints' data.view_ids): reproduces "
                        "a run whose split had a gap (a view finished later than the ones after it)")
    g.add_argument("--val-split", default="test", help="held-out split for validation L1 (skipped if absent)")
    g.add_argument("--cache-dir", type=Path, default=D.DEFAULT_CACHE_DIR)
    g.add_argument("--sketch-resize", choices=("native", "downscale"), default="native",
                   help="below the source size: re-draw sketches with the CLI (native) or downscale them")
    g.add_argument("--bin", type=Path, default=D.DEFAULT_BIN, help="prot2prot CLI (for native sketches)")
    g.add_argument("--sketch-version", default=None, metavar="VERSION",
                   help="train on sketches of this version (e.g. p2p-near-1: `prot2prot redraw --help`), drawn "
                        "natively from each view's scene.json; default: the dataset's own")
    g = ap.add_argument_group("model")
    g.add_argument("--ngf", type=int, default=32)
    g.add_argument("--inner-mult", type=int, default=DEFAULT_INNER_MULT,
                   help="channels of the levels at 1/16 of the size and below, in units of ngf (pix2pix: 8)")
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
    g.add_argument("--lambda-ssim", type=float, default=0.0,
                   help="weight of 1 - SSIM (Gaussian 7x7 window, images in [0, 1]) added to the generator loss")
    g.add_argument("--lambda-grad", type=float, default=0.0,
                   help="weight of the gradient-difference loss: L1 between the horizontal and vertical pixel "
                        "differences of the generated and teacher images (edges and fine detail)")
    g.add_argument("--lambda-rare", type=float, default=0.0,
                   help="extra L1 weight on the pixels of rare elements (S/Se, P, metals, halogens, alkali: "
                        "their sketch codes); 0 = plain L1. A pixel's L1 counts 1 + this")
    g.add_argument("--d-highpass", type=float, default=0.0, metavar="GAIN",
                   help="also feed the discriminator GAIN x the Laplacian of each render (its fine detail); "
                        "0 = pixels only, as in pix2pix. 10 puts the teachers' detail near the pixels' scale")
    g.add_argument("--d-warmup", type=int, default=0, metavar="STEPS",
                   help="at a new run's start, STEPS discriminator-only updates against the initial generator "
                        "(a fresh D facing a trained G, e.g. with --init-from-onnx); needs --lambda-gan > 0")
    g.add_argument("--tune-heads", default=None, metavar="STYLES",
                   help="train only these styles' rows of the generator's last convolution (their heads), the "
                        "rest frozen and in eval mode (no dropout: the features the export computes); needs "
                        "--init-from or --init-from-onnx. A shipped multi-style generator then keeps its "
                        "weights file and gains or replaces a style's head (an 84 kB graph)")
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
    g.add_argument("--init-from-onnx", default=None, metavar="MANIFEST:ID[,ID...]",
                   help="start G from shipped models instead (p2p/onnx_import.py), an entry per style in the "
                        "run's order, e.g. models/manifest.json:simple_surf-512,chalk-512,chalk-512; D starts fresh")
    g.add_argument("--device", choices=("cpu", "cuda"), default="cpu")
    g.add_argument("--bf16", action="store_true",
                   help="bfloat16 autocast (CUDA, or a CPU with AMX or AVX512-BF16; elsewhere float32, with a "
                        "warning: emulated bf16 was ~50x slower)")
    g.add_argument("--threads", type=int, default=0, help="torch CPU threads (0 = torch default)")
    g.add_argument("--ckpt-every", type=int, default=500)
    g.add_argument("--ckpt-minutes", type=float, default=10.0,
                   help="also checkpoint after this many minutes of wall time since the last one (0 = off)")
    g.add_argument("--keep", type=int, default=3, help="checkpoints to keep (older ones are deleted)")
    g.add_argument("--log-every", type=int, default=10)
    g.add_argument("--val-every", type=int, default=1000)
    g.add_argument("--val-max", type=int, default=32, help="held-out views used for validation L1")
    a = ap.parse_args(argv)
    try:
        a.styles = D.parse_styles(a.style)
    except D.DataError as e:
        ap.error(f"--style: {e}")
    a.style = ",".join(a.styles)  # canonical: checkpoints compare it on --resume
    if a.size % 2 ** a.num_downs:
        ap.error(f"--size {a.size} must be divisible by {2 ** a.num_downs} (2**--num-downs)")
    if a.run_dir is None:
        a.run_dir = DEFAULT_RUNS / f"{D.styles_tag(a.styles)}-{a.size}"
    if a.jitter < 1.0:
        ap.error("--jitter must be >= 1")
    if a.steps is not None and a.steps < 1:
        ap.error("--steps must be >= 1")
    if a.d_highpass < 0:
        ap.error("--d-highpass must be >= 0")
    if a.d_warmup < 0:
        ap.error("--d-warmup must be >= 0")
    if a.d_warmup and a.lambda_gan <= 0:
        ap.error("--d-warmup trains the discriminator, which --lambda-gan 0 never uses")
    if a.init_from is not None and a.resume:
        ap.error("--init-from starts a new run; it cannot be combined with --resume")
    if a.tune_heads is not None:
        try:
            tuned = D.parse_styles(a.tune_heads)
        except D.DataError as e:
            ap.error(f"--tune-heads: {e}")
        if not set(tuned) <= set(a.styles):
            ap.error(f"--tune-heads {a.tune_heads}: not styles of this run ({a.style})")
        a.tune_heads = ",".join(tuned)
        if a.init_from is None and a.init_from_onnx is None and not a.resume:
            ap.error("--tune-heads trains heads on a trained trunk: give --init-from or --init-from-onnx")
    if a.init_from_onnx is not None and (a.resume or a.init_from is not None):
        ap.error("--init-from-onnx starts a new run; it cannot be combined with --resume or --init-from")
    if a.bf16 and a.device == "cpu" and not cpuinfo.has_native_bf16():
        # Measured on a 2-core AMD EPYC (AVX2 only), 256², L1 only: 17 s a step in bf16, 0.35 s in float32.
        # The run's logs and checkpoints record what ran (bf16 false).
        print("train.py: warning: --bf16 ignored: this CPU has neither AMX nor AVX512-BF16, and emulated bf16 "
              "autocast is ~50x slower than float32; training in float32", file=sys.stderr)
        a.bf16 = False
    return a


def config_dict(args: argparse.Namespace) -> dict:
    """The arguments as JSON values (config.json, and every checkpoint's "config")."""
    return {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}
