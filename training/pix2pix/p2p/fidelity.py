"""Fidelity measures beyond SSIM/PSNR, model render against teacher render
(uint8 HxWx3 arrays of one view):

- sharpness ratio: mean |Laplacian| of the luminance inside the molecule
  (sketch non-black), model over teacher: 1 = as much fine detail;
- colour error at atom centres, per element: mean |RGB difference| at the
  centre pixel of every atom whose disc is the front one there (z-buffer of
  the scene JSON's projected discs);
- blotches: the largest connected region brighter than the teacher by more
  than BLOTCH_LEVELS grey levels, as a fraction of the image;
- phantoms: the largest connected region at least PHANTOM_MARGIN_PX from
  every atom where the model is darker than the teacher by more than
  PHANTOM_LEVELS, as a fraction of the image: shadows or smudges drawn in
  the wrong place (round 3's shared chalk_shadow output drew one at a fixed
  place near the top right), which SSIM barely sees;
- shadow ratio: where the teacher draws a shadow on the background (more
  than SHADOW_LEVELS below white, at least SHADOW_MARGIN_PX from every atom,
  in views where that covers at least SHADOW_MIN_FRACTION of the image),
  how dark the model is there against the teacher: chalk_shadow's ground
  shadow, which SSIM barely sees (a model that leaves it out scored higher);
- checkerboard ratio: spectral power at the half and quarter sampling
  frequencies (where up-sampling artefacts sit), model over teacher.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .sketch_codes import METALS

BLOTCH_LEVELS = 60
BLOTCH_FRACTION = 0.005
PHANTOM_LEVELS = 25
PHANTOM_MARGIN_PX = 12
PHANTOM_FRACTION = 0.003  # a view counts as one with a phantom above this
SHADOW_LEVELS = 20
SHADOW_MARGIN_PX = 4
SHADOW_MIN_FRACTION = 0.001
ELEMENT_GROUPS = ("C", "N", "O", "S", "P", "H", "metal")


def luma(img: np.ndarray) -> np.ndarray:
    return img[..., :3].astype(np.float64) @ np.array([0.299, 0.587, 0.114])


def sharpness_ratio(model: np.ndarray, teacher: np.ndarray, sketch: np.ndarray) -> float | None:
    mask = sketch.reshape(*sketch.shape[:2], -1).max(-1) > 0
    if mask.sum() < 16:
        return None
    lt = np.abs(ndimage.laplace(luma(teacher)))[mask].mean()
    if lt == 0:
        return None
    return float(np.abs(ndimage.laplace(luma(model)))[mask].mean() / lt)


def largest_blotch(model: np.ndarray, teacher: np.ndarray) -> float:
    """Fraction of the image in the largest region brighter than the teacher by > BLOTCH_LEVELS."""
    bright = luma(model) - luma(teacher) > BLOTCH_LEVELS
    labels, n = ndimage.label(bright)
    if n == 0:
        return 0.0
    return float(np.bincount(labels.ravel())[1:].max() / bright.size)


def largest_phantom(model: np.ndarray, teacher: np.ndarray, sketch: np.ndarray) -> float:
    """Fraction of the image in the largest region away from the atoms that is darker than the teacher."""
    away = ~ndimage.binary_dilation(sketch.max(-1) > 0, iterations=PHANTOM_MARGIN_PX)
    dark = (luma(teacher) - luma(model) > PHANTOM_LEVELS) & away
    labels, n = ndimage.label(dark)
    if n == 0:
        return 0.0
    return float(np.bincount(labels.ravel())[1:].max() / dark.size)


def shadow_darkness(model: np.ndarray, teacher: np.ndarray, sketch: np.ndarray) -> tuple[float, float] | None:
    """Mean darkness (255 - luma) of model and teacher over the teacher's background shadow; None
    where the view has too little of it."""
    away = ~ndimage.binary_dilation(sketch.max(-1) > 0, iterations=SHADOW_MARGIN_PX)
    t = luma(teacher)
    shadow = away & (t < 255 - SHADOW_LEVELS)
    if shadow.mean() < SHADOW_MIN_FRACTION:
        return None
    return float((255 - luma(model)[shadow]).mean()), float((255 - t[shadow]).mean())


def _band_power(img: np.ndarray) -> float:
    f = np.abs(np.fft.fft2(luma(img) - luma(img).mean())) ** 2
    h, w = f.shape
    rows = [h // 2, h // 4, h - h // 4]
    cols = [w // 2, w // 4, w - w // 4]
    return float(f[rows, :].sum() + f[:, cols].sum())


def checkerboard_ratio(model: np.ndarray, teacher: np.ndarray) -> float | None:
    t = _band_power(teacher)
    return float(_band_power(model) / t) if t > 0 else None


def group_of(element: str) -> str | None:
    e = element.upper()
    if e in ("C", "N", "O", "S", "P"):
        return e
    if e in ("H", "D"):
        return "H"
    return "metal" if e in METALS else None


def atom_centre_errors(scene: dict, model: np.ndarray, teacher: np.ndarray) -> dict[str, list[float]]:
    """Per element group, the |RGB difference| (mean over channels) at visible atom centres."""
    size = model.shape[0]
    scale = size / scene["image_size"]
    f = scene["focal_px"] * scale
    c = size / 2
    a = scene["atoms"]
    x, y, z, r = (np.asarray(a[k], dtype=np.float64) for k in ("x", "y", "z", "radius"))
    u, v, rp = x / z * f + c, y / z * f + c, r / z * f
    owner = np.full((size, size), -1, dtype=np.int64)
    # Far to near, so the nearest disc covering a pixel owns it.
    for i in np.argsort(-z):
        x0, x1 = max(0, int(u[i] - rp[i])), min(size, int(u[i] + rp[i]) + 1)
        y0, y1 = max(0, int(v[i] - rp[i])), min(size, int(v[i] + rp[i]) + 1)
        if x0 >= x1 or y0 >= y1:
            continue
        yy, xx = np.mgrid[y0:y1, x0:x1]
        inside = (xx + 0.5 - u[i]) ** 2 + (yy + 0.5 - v[i]) ** 2 <= rp[i] ** 2
        owner[y0:y1, x0:x1][inside] = i
    diff = np.abs(model.astype(np.int16) - teacher.astype(np.int16)).mean(-1)
    out: dict[str, list[float]] = {}
    for i, el in enumerate(a["element"]):
        g = group_of(el)
        if g is None:
            continue
        px, py = int(u[i]), int(v[i])
        if 0 <= px < size and 0 <= py < size and owner[py, px] == i:
            out.setdefault(g, []).append(float(diff[py, px]))
    return out
