"""The pix2pix model as train.py optimises it (after the original's
models/pix2pix_model.py): generator and PatchGAN, their Adam optimisers and
LR schedules, one training step, validation.

Construction seeds torch (--seed) and draws the weights in a fixed order
(build G, build D, init G, init D); dropout is the only other user of the
global RNG, so a run with the same seed gives the same weights.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from pytorch_msssim import ssim as torch_ssim
from skimage.metrics import structural_similarity

from . import data as D
from .networks import DEFAULT_INNER_MULT, PatchDiscriminator, build_generator, head_of, init_weights
from .sketch_codes import rare_element_mask


def d_step(G, Dn, opt_D, real_a: torch.Tensor, real_b: torch.Tensor, amp: dict,
           fake_b: torch.Tensor | None = None) -> dict[str, float]:
    """One D update: real pairs -> 1, generated pairs -> 0 (halved, as in pix2pix); fake_b None runs G
    (no gradient). D's parameters are left without gradients, for G's update."""
    bce = F.binary_cross_entropy_with_logits
    if fake_b is None:
        with torch.no_grad(), torch.autocast(**amp):
            fake_b = G(real_a)
    for p in Dn.parameters():
        p.requires_grad_(True)
    opt_D.zero_grad(set_to_none=True)
    with torch.autocast(**amp):
        pred_fake = Dn(torch.cat([real_a, fake_b], 1)).float()
        pred_real = Dn(torch.cat([real_a, real_b], 1)).float()
    loss_d_fake = bce(pred_fake, torch.zeros_like(pred_fake))
    loss_d_real = bce(pred_real, torch.ones_like(pred_real))
    (0.5 * (loss_d_fake + loss_d_real)).backward()
    opt_D.step()
    for p in Dn.parameters():
        p.requires_grad_(False)
    return {"D_real": loss_d_real.item(), "D_fake": loss_d_fake.item()}


def train_step(G, Dn, opt_G, opt_D, real_a: torch.Tensor, real_b: torch.Tensor, amp: dict,
               lambda_l1: float, lambda_gan: float = 1.0, lambda_ssim: float = 0.0,
               lambda_grad: float = 0.0, lambda_rare: float = 0.0) -> dict[str, float]:
    """One pix2pix update: D on (real, generated) pairs, then G (GAN + L1 [+ SSIM] [+ gradient difference]);
    lambda_rare weights the L1 of rare elements' pixels up (p2p/sketch_codes.py).

    lambda_gan 0 trains G on L1 alone and never runs D: measured here (bf16,
    2 cores) 0.224 vs 0.268 s a step at 256², 0.62 vs 0.96 s at 512².
    """
    bce = F.binary_cross_entropy_with_logits
    with torch.autocast(**amp):
        fake_b = G(real_a)
    out: dict[str, float] = {}
    if lambda_gan > 0:
        out.update(d_step(G, Dn, opt_D, real_a, real_b, amp, fake_b.detach()))
    # Generator: fool D (if any), stay close to the teacher in L1.
    opt_G.zero_grad(set_to_none=True)
    if lambda_rare > 0:
        w = 1 + lambda_rare * rare_weight(real_a)
        loss_g_l1 = ((fake_b.float() - real_b).abs() * w).mean() * lambda_l1
    else:
        loss_g_l1 = F.l1_loss(fake_b.float(), real_b) * lambda_l1
    loss_g = loss_g_l1
    if lambda_ssim > 0:
        # SSIM rewards local contrast and structure, which L1 alone averages away (blur).
        sim = torch_ssim((fake_b.float() + 1) / 2, (real_b + 1) / 2, data_range=1.0, win_size=7)
        loss_g_ssim = (1 - sim) * lambda_ssim
        loss_g = loss_g + loss_g_ssim
        out["G_SSIM"] = loss_g_ssim.item()
    if lambda_grad > 0:
        loss_g_grad = gradient_difference(fake_b.float(), real_b) * lambda_grad
        loss_g = loss_g + loss_g_grad
        out["G_grad"] = loss_g_grad.item()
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


def rare_weight(sketch: torch.Tensor) -> torch.Tensor:
    """[N,1,H,W] 1.0 on the pixels of rare elements of a sketch batch (training units), else 0."""
    u8 = ((sketch.detach().float().cpu() + 1) * 127.5 + 0.5).clamp(0, 255).to(torch.uint8)
    mask = rare_element_mask(u8.permute(0, 2, 3, 1).numpy())
    return torch.from_numpy(mask[:, None].astype(np.float32)).to(sketch.device)


def gradient_difference(fake: torch.Tensor, real: torch.Tensor) -> torch.Tensor:
    """L1 between neighbouring-pixel differences (Mathieu et al. 2016): pixel L1 lets a blurred
    edge cost little where the edge's position is uncertain; this term charges the lost contrast."""
    dx = F.l1_loss(fake[..., :, 1:] - fake[..., :, :-1], real[..., :, 1:] - real[..., :, :-1])
    dy = F.l1_loss(fake[..., 1:, :] - fake[..., :-1, :], real[..., 1:, :] - real[..., :-1, :])
    return dx + dy


class Pix2Pix:
    """G and D with train.py's options (--ngf, --ndf, --num-downs, --upsample, --no-dropout,
    --lr, --beta1, --lambda-l1, --lambda-gan, --bf16, --seed), freshly initialised."""

    def __init__(self, args, device: torch.device):
        self.device = device
        torch.manual_seed(args.seed)
        self.arch = {"num_downs": args.num_downs, "ngf": args.ngf, "dropout": not args.no_dropout,
                     "upsample": args.upsample}
        self.styles = tuple(getattr(args, "styles", (args.style,)))
        if len(self.styles) > 1:
            self.arch["styles"] = list(self.styles)
        if args.inner_mult != DEFAULT_INNER_MULT:
            self.arch["inner_mult"] = args.inner_mult
        self.G = build_generator(self.arch).to(device)
        # D judges the sketch with every style's render at once.
        self.d_highpass = getattr(args, "d_highpass", 0.0)  # absent in checkpoints made before it existed
        self.D = PatchDiscriminator(in_ch=3 + 3 * len(self.styles), ndf=args.ndf, highpass=self.d_highpass).to(device)
        init_weights(self.G)
        init_weights(self.D)
        self.opt_G = torch.optim.Adam(self.G.parameters(), lr=args.lr, betas=(args.beta1, 0.999))
        self.opt_D = torch.optim.Adam(self.D.parameters(), lr=args.lr, betas=(args.beta1, 0.999))
        self.sched_G = self.sched_D = None  # set_schedule
        self.amp = dict(device_type=device.type, dtype=torch.bfloat16, enabled=args.bf16)
        self.lambda_l1, self.lambda_gan = args.lambda_l1, args.lambda_gan
        # absent in checkpoints made before they existed
        self.lambda_ssim = getattr(args, "lambda_ssim", 0.0)
        self.lambda_grad = getattr(args, "lambda_grad", 0.0)
        self.lambda_rare = getattr(args, "lambda_rare", 0.0)
        tuned = getattr(args, "tune_heads", None)
        self.tune_heads = tuple(tuned.split(",")) if tuned else None
        if self.tune_heads:
            self._freeze_all_but_heads(self.tune_heads)

    def _freeze_all_but_heads(self, styles: tuple[str, ...]) -> None:
        """Only the given styles' output channels of G's last convolution train: every other G
        parameter is frozen, and a gradient hook zeroes the other styles' rows (Adam then leaves them
        exactly as they were: zero gradients keep its moments at zero)."""
        head, axis = head_of(self.G)
        rows = torch.zeros(3 * len(self.styles), dtype=torch.bool)
        for st in styles:
            k = self.styles.index(st)
            rows[3 * k:3 * k + 3] = True
        for name, p in self.G.named_parameters():
            p.requires_grad_(name in (f"{head}.weight", f"{head}.bias"))
            if p.requires_grad:
                shape = [1] * p.dim()
                shape[axis if p.dim() > 1 else 0] = -1
                keep = rows.view(shape).to(p.dtype)
                p.register_hook(lambda g, keep=keep: g * keep.to(g.device))

    @property
    def n_params(self) -> int:
        """Parameters of the generator (the exported model)."""
        return sum(p.numel() for p in self.G.parameters())

    @property
    def n_trained(self) -> int:
        """Generator parameters this run changes (--tune-heads: the tuned styles' head rows only)."""
        if not self.tune_heads:
            return self.n_params
        head, _ = head_of(self.G)
        m = self.G.get_submodule(head)
        return (m.weight.numel() + m.bias.numel()) * len(self.tune_heads) // len(self.styles)

    @property
    def lr(self) -> float:
        return self.opt_G.param_groups[0]["lr"]

    def load_nets(self, ck: dict, d: bool = True) -> None:
        """G and D (d False: G only) from a checkpoint (a warm start, or the first half of a resume)."""
        self.G.load_state_dict(ck["G"])
        if d:
            self.D.load_state_dict(ck["D"])

    def warm_up_d(self, batches) -> list[dict[str, float]]:
        """D-only updates against the current G (frozen, dropout as in training) at the start LR: a
        fresh D facing a trained G otherwise gives it no signal for hundreds of steps. Each step's losses."""
        self.train()
        return [d_step(self.G, self.D, self.opt_D, a.to(self.device), b.to(self.device), self.amp) for a, b in batches]

    def load_optimisers(self, ck: dict) -> None:
        self.opt_G.load_state_dict(ck["opt_G"])
        self.opt_D.load_state_dict(ck["opt_D"])

    def set_schedule(self, const_steps: int, decay_steps: int, ck: dict | None = None) -> None:
        """Constant LR for const_steps, then linear decay to zero over decay_steps (per step);
        with a checkpoint, the schedulers continue where it stopped. Call after load_optimisers."""

        def lr_factor(step: int) -> float:  # a plain function: LambdaLR keeps it out of its state dict
            return 1.0 - max(0, step - const_steps) / max(1, decay_steps)

        self.sched_G = torch.optim.lr_scheduler.LambdaLR(self.opt_G, lr_factor)
        self.sched_D = torch.optim.lr_scheduler.LambdaLR(self.opt_D, lr_factor)
        if ck is not None:
            self.sched_G.load_state_dict(ck["sched_G"])
            self.sched_D.load_state_dict(ck["sched_D"])

    def train(self) -> None:
        # Tuning heads: the frozen trunk computes what the exported (eval-mode) generator computes.
        self.G.train(not self.tune_heads)
        self.D.train()

    def optimize(self, real_a: torch.Tensor, real_b: torch.Tensor) -> dict[str, float]:
        """One training step on a (sketch, teacher) batch, then one step of both LR schedules: the losses."""
        losses = train_step(self.G, self.D, self.opt_G, self.opt_D, real_a.to(self.device), real_b.to(self.device),
                            self.amp, self.lambda_l1, self.lambda_gan, self.lambda_ssim,
                            self.lambda_grad, self.lambda_rare)
        self.sched_G.step()
        if self.lambda_gan > 0:  # without a GAN term D never steps (and torch warns about its schedule)
            self.sched_D.step()
        return losses

    def state_dicts(self) -> dict:
        return {"G": self.G.state_dict(), "D": self.D.state_dict(),
                "opt_G": self.opt_G.state_dict(), "opt_D": self.opt_D.state_dict(),
                "sched_G": self.sched_G.state_dict(), "sched_D": self.sched_D.state_dict()}

    def validate(self, data) -> tuple[float, dict[str, float], tuple[torch.Tensor, torch.Tensor, torch.Tensor]]:
        """Mean L1 (training units, over all styles) and SSIM per style (8-bit images, as evaluate.py
        measures it) of G in eval mode over data's validation views (a p2p.aligned.AlignedData), and the
        first view's (sketch, teacher, generated) for a preview (3 channels per style)."""
        self.G.eval()
        total, ssim, first = 0.0, dict.fromkeys(self.styles, 0.0), None
        with torch.no_grad(), torch.autocast(**self.amp):
            for i in range(len(data.val_views)):
                a, b = data.val_pair(i)
                fake = self.G(a.to(self.device)).float().cpu()
                total += F.l1_loss(fake, b).item()
                for k, style in enumerate(self.styles):
                    out = D.to_image_np(fake[:, 3 * k:3 * k + 3].numpy())
                    ssim[style] += structural_similarity(np.asarray(data.val_targets[k][i]), out,
                                                         channel_axis=-1, data_range=255)
                if i == 0:
                    first = (a[0], b[0], fake[0])
        self.G.train(not self.tune_heads)
        n = len(data.val_views)
        return total / n, {s: v / n for s, v in ssim.items()}, first
