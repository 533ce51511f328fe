"""What the sketch's red/green codes say about the element drawn (numpy only,
so training/tests can check it against sketches the Rust CLI draws).

The codes are src/sketch/encoding.rs `element_code`'s; training/tests/
test_sketch_codes.py fails when the two disagree.
"""

from __future__ import annotations

import numpy as np

# Red/green codes of the rare element classes: S/Se, P, metals, heavy halides/alkali, light halides.
RARE_CODES = ((128, 0), (128, 128), (64, 64), (64, 0), (0, 64))
CODE_TOL = 12  # levels: codes are 64 apart; jitter's resampling blends edge pixels only
# Metals not drawn with carbon's code (src/structure/elements.rs: the Metal class, and the alkali
# Na, K, which share their code with I and Br). Ca, Cd, Hg, Li, ... are drawn with carbon's code:
# no generator can tell them from carbon, so evaluate.py's "metal" colour error leaves them out.
METALS = frozenset({"FE", "MG", "ZN", "NI", "MN", "AU", "CU", "CO", "AG", "NA", "K"})


def rare_code_match(rgb: np.ndarray) -> np.ndarray:
    """bool [..., H, W]: the pixels of a sketch (uint8 [..., H, W, 3]) whose red/green is a rare code."""
    r, g = rgb[..., 0].astype(np.int16), rgb[..., 1].astype(np.int16)
    match = np.zeros(r.shape, bool)
    for cr, cg in RARE_CODES:
        match |= (np.abs(r - cr) <= CODE_TOL) & (np.abs(g - cg) <= CODE_TOL)
    return match


def rare_element_mask(rgb: np.ndarray) -> np.ndarray:
    """bool [..., H, W]: where a sketch (uint8 [..., H, W, 3]) shows a rare element.

    rare_code_match eroded by one pixel: an anti-aliased edge blends codes
    (carbon over the black background gives P's code, nitrogen over black
    sulfur's), and the erosion drops those 1-2 px bands while a disc keeps
    its inner part."""
    match = rare_code_match(rgb)
    # 3x3 erosion; outside the image counts as a match, so the border is not eroded by it.
    pad = [(0, 0)] * (match.ndim - 2) + [(1, 1), (1, 1)]
    p = np.pad(match, pad, constant_values=True)
    h, w = match.shape[-2:]
    out = np.ones_like(match)
    for dy in range(3):
        for dx in range(3):
            out &= p[..., dy:dy + h, dx:dx + w]
    return out
