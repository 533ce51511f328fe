"""pix2pix networks (after junyanz/pytorch-CycleGAN-and-pix2pix, models/networks.py).

Generator: U-Net with `num_downs` stride-2 downsamplings (unet_128: 7), instance
norm without affine parameters (the Prot2Prot paper's choice), dropout 0.5 in
the three innermost ngf*8 decoder blocks, tanh output. `inner_mult` widens the
levels at 1/16 of the image size and below (ngf*8 in pix2pix): they hold most
of the weights but, on few pixels, little of the time. The architecture is
fully convolutional, so one set of weights accepts any H, W divisible by
2**num_downs (128 for unet_128).

Upsampling is configurable: `nearest` / `bilinear` (resize-convolution: resize
x2, then a 3x3 convolution; avoids the checkerboard artefacts of strided
transposed convolutions, Odena et al. 2016), `convtranspose` (the original) or
`lowres` (the 3x3 convolution at the lower resolution, then bilinear x2: a
quarter of resize-convolution's multiply-adds, which are most of a render's;
the outermost level keeps nearest resize-convolution, so the output is drawn
at full resolution, and so does the innermost, whose input is 1x1 at 128²).

A multi-style generator (arch["styles"]) is the same U-Net with 3 output
channels per style: every layer but the last convolution is shared, so the
styles cost one network's time and bytes.

Discriminator: the 70x70 PatchGAN (n_layers=3) on the concatenated
(sketch, image) pair, with the same norm.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

UPSAMPLE_MODES = ("nearest", "bilinear", "convtranspose", "lowres")
# Channels of the inner levels, in units of ngf: pix2pix's.
DEFAULT_INNER_MULT = 8


def _norm(c: int) -> nn.Module:
    # affine=False, no running stats: the original's instance-norm setting.
    return nn.InstanceNorm2d(c, affine=False, track_running_stats=False)


def _upconv(cin: int, cout: int, mode: str) -> list[nn.Module]:
    if mode == "convtranspose":
        return [nn.ConvTranspose2d(cin, cout, kernel_size=4, stride=2, padding=1)]
    if mode == "lowres":
        return [nn.Conv2d(cin, cout, kernel_size=3, padding=1, padding_mode="reflect"),
                nn.Upsample(scale_factor=2, mode="bilinear", align_corners=False)]
    if mode == "nearest":
        up = nn.Upsample(scale_factor=2, mode="nearest")
    elif mode == "bilinear":
        up = nn.Upsample(scale_factor=2, mode="bilinear", align_corners=False)
    else:
        raise ValueError(f"unknown upsample mode {mode!r} (choose from {', '.join(UPSAMPLE_MODES)})")
    # Reflect padding keeps the image border statistics like the interior
    # (the white background meets the frame edge in most views).
    return [up, nn.Conv2d(cin, cout, kernel_size=3, padding=1, padding_mode="reflect")]


class UnetBlock(nn.Module):
    """One U-Net level: down -> submodule -> up, with the skip concatenation."""

    def __init__(self, outer: int, inner: int, cin: int | None = None, sub: nn.Module | None = None,
                 outermost: bool = False, innermost: bool = False, dropout: bool = False,
                 upsample: str = "nearest"):
        super().__init__()
        self.outermost = outermost
        cin = outer if cin is None else cin
        downconv = nn.Conv2d(cin, inner, kernel_size=4, stride=2, padding=1)  # with bias, as the original does under instance norm
        # lowres keeps resize-convolution at both ends: full resolution is drawn by it, and the innermost
        # input is 1x1 at 128² (too small for reflect padding) and costs little anyway.
        edge = "nearest" if upsample == "lowres" else upsample
        if outermost:
            down = [downconv]
            up = [nn.ReLU(True), *_upconv(inner * 2, outer, edge), nn.Tanh()]
            layers = down + [sub] + up
        elif innermost:
            down = [nn.LeakyReLU(0.2, True), downconv]
            up = [nn.ReLU(True), *_upconv(inner, outer, edge), _norm(outer)]
            layers = down + up
        else:
            down = [nn.LeakyReLU(0.2, True), downconv, _norm(inner)]
            up = [nn.ReLU(True), *_upconv(inner * 2, outer, upsample), _norm(outer)]
            layers = down + [sub] + up + ([nn.Dropout(0.5)] if dropout else [])
        self.model = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.outermost:
            return self.model(x)
        return torch.cat([x, self.model(x)], 1)


class UnetGenerator(nn.Module):
    def __init__(self, in_ch: int = 3, out_ch: int = 3, num_downs: int = 7, ngf: int = 32,
                 dropout: bool = True, upsample: str = "nearest", inner_mult: int = 8):
        super().__init__()
        if num_downs < 5:
            raise ValueError("num_downs must be at least 5")
        self.multiple = 2 ** num_downs
        inner = ngf * inner_mult
        b = UnetBlock(inner, inner, innermost=True, upsample=upsample)
        for _ in range(num_downs - 5):
            b = UnetBlock(inner, inner, sub=b, dropout=dropout, upsample=upsample)
        b = UnetBlock(ngf * 4, inner, sub=b, upsample=upsample)
        b = UnetBlock(ngf * 2, ngf * 4, sub=b, upsample=upsample)
        b = UnetBlock(ngf, ngf * 2, sub=b, upsample=upsample)
        self.model = UnetBlock(out_ch, ngf, cin=in_ch, sub=b, outermost=True, upsample=upsample)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(x)


class PatchDiscriminator(nn.Module):
    """70x70 PatchGAN: each output logit sees a 70x70 receptive field.

    highpass > 0 also feeds it highpass x the Laplacian of every channel after the sketch's 3 (the
    renders). The teachers' fine detail is a few levels on smooth shading: from pixels alone this D
    does not learn in 250 steps to tell a 5x5 box blur of the teacher from the teacher, nor a
    trained generator's output, while with the Laplacian it tells the blur apart within 75
    (README.md "A discriminator that sees detail").
    """

    def __init__(self, in_ch: int = 6, ndf: int = 64, n_layers: int = 3, highpass: float = 0.0):
        super().__init__()
        self.highpass = highpass
        if highpass > 0:
            lap = torch.tensor([[0.0, 1.0, 0.0], [1.0, -4.0, 1.0], [0.0, 1.0, 0.0]])
            self.register_buffer("laplacian", lap.view(1, 1, 3, 3).repeat(in_ch - 3, 1, 1, 1), persistent=False)
            in_ch += in_ch - 3
        layers: list[nn.Module] = [nn.Conv2d(in_ch, ndf, 4, 2, 1), nn.LeakyReLU(0.2, True)]
        mult = 1
        for n in range(1, n_layers):
            prev, mult = mult, min(2 ** n, 8)
            layers += [nn.Conv2d(ndf * prev, ndf * mult, 4, 2, 1), _norm(ndf * mult), nn.LeakyReLU(0.2, True)]
        prev, mult = mult, min(2 ** n_layers, 8)
        layers += [nn.Conv2d(ndf * prev, ndf * mult, 4, 1, 1), _norm(ndf * mult), nn.LeakyReLU(0.2, True)]
        layers += [nn.Conv2d(ndf * mult, 1, 4, 1, 1)]
        self.model = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.highpass > 0:
            renders = F.pad(x[:, 3:].float(), (1, 1, 1, 1), mode="replicate")
            detail = F.conv2d(renders, self.laplacian, groups=renders.shape[1]) * self.highpass
            x = torch.cat([x, detail.to(x.dtype)], 1)
        return self.model(x)


def init_weights(net: nn.Module, gain: float = 0.02) -> None:
    """The original's 'normal' init: N(0, 0.02) conv weights, zero biases."""
    for m in net.modules():
        if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
            nn.init.normal_(m.weight, 0.0, gain)
            if m.bias is not None:
                nn.init.zeros_(m.bias)


def head_of(G: nn.Module) -> tuple[str, int]:
    """The generator's last convolution (its per-style head: 3 output channels a style) and the
    output-channel axis of its weight."""
    last = None
    for name, m in G.named_modules():
        if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
            last = (name, 1 if isinstance(m, nn.ConvTranspose2d) else 0)
    if last is None:
        raise ValueError("the generator has no convolution")
    return last


def build_generator(arch: dict) -> UnetGenerator:
    # An RGB output per style; arch["styles"] exists only for multi-style generators, so single-style
    # checkpoints (all the earlier ones) keep their arch dict and warm-start each other as before;
    # likewise arch["inner_mult"] only where it is not pix2pix's 8.
    return UnetGenerator(out_ch=3 * len(arch.get("styles", (None,))), num_downs=arch["num_downs"], ngf=arch["ngf"],
                         dropout=arch["dropout"], upsample=arch["upsample"],
                         inner_mult=arch.get("inner_mult", DEFAULT_INNER_MULT))
