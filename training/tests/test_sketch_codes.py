"""The trainer's rare-element codes (pix2pix/p2p/sketch_codes.py) against
sketches the Rust CLI draws: one atom of each element class, far apart, so
each disc's centre shows its element's code."""

from __future__ import annotations

import json
import subprocess

import numpy as np
from PIL import Image

from p2p.sketch_codes import METALS, RARE_CODES, rare_code_match, rare_element_mask  # training/pix2pix, on the path by pytest.ini

COMMON = ["C", "N", "O", "H"]
RARE = ["S", "SE", "P", "ZN", "FE", "MG", "CU", "CL", "F", "BR", "NA", "K", "I"]
SIZE = 256


def _sketch(tmp_path, sketch_bin, elements):
    pdb = tmp_path / "elements.pdb"
    lines = [
        "HETATM%5d %-4s LIG A%4d    %8.3f%8.3f%8.3f  1.00  0.00          %2s"
        % (i + 1, e, i + 1, (i % 5) * 7.0, (i // 5) * 7.0, 0.0, e)
        for i, e in enumerate(elements)
    ]
    pdb.write_text("\n".join(lines) + "\nEND\n")
    png, scene = tmp_path / "sketch.png", tmp_path / "scene.json"
    subprocess.run([str(sketch_bin), "sketch", str(pdb), "--viewport", '{"fit":true}', "--size", str(SIZE),
                    "--out", str(png), "--scene-out", str(scene)], check=True, capture_output=True)
    return np.asarray(Image.open(png).convert("RGB")), json.loads(scene.read_text())


def _centre_codes(rgb, scene):
    """(element, red/green code at the atom's centre pixel, (row, column)) for each atom of the sketch."""
    a, f, c = scene["atoms"], scene["focal_px"], SIZE / 2
    for x, y, z, el in zip(a["x"], a["y"], a["z"], a["element"]):
        v, u = int(y / z * f + c), int(x / z * f + c)
        yield el, tuple(int(k) for k in rgb[v, u, :2]), (v, u)


def test_rare_codes_and_mask_match_the_rust_sketch(tmp_path, sketch_bin):
    rgb, scene = _sketch(tmp_path, sketch_bin, COMMON + RARE)
    mask = rare_element_mask(rgb)
    seen = set()
    for el, code, at in _centre_codes(rgb, scene):
        rare = el in RARE
        assert (code in RARE_CODES) == rare, f"{el}: sketch code {code}, RARE_CODES {RARE_CODES}"
        assert bool(mask[at]) == rare, f"{el}: mask {mask[at]} at its centre"
        if rare:
            seen.add(code)
    assert seen == set(RARE_CODES), f"codes never drawn: {set(RARE_CODES) - seen}"


def test_mask_leaves_out_anti_aliased_edges(tmp_path, sketch_bin):
    # Carbon and nitrogen over the black background blend into P's and S's codes at their rims.
    rgb, _ = _sketch(tmp_path, sketch_bin, ["C", "N"] * 4)
    assert rare_code_match(rgb).sum() > 20, "expected blended rims with rare codes before the erosion"
    assert not rare_element_mask(rgb).any()
    # Batches ([N, H, W, 3]) give one mask per image.
    assert rare_element_mask(np.stack([rgb, rgb])).shape == (2, SIZE, SIZE)


def test_colour_error_metals_are_the_ones_the_sketch_codes(tmp_path, sketch_bin):
    # METALS (evaluate.py's "metal" colour error) must hold exactly the metals not drawn with
    # carbon's code: checked both ways over the metals found in structures.
    candidates = sorted(METALS | {"LI", "CA", "CD", "HG", "SR", "BA", "MO", "W", "PT", "RB", "CS", "V", "CR", "AL"})
    rgb, scene = _sketch(tmp_path, sketch_bin, ["C"] + candidates)
    codes = {el: code for el, code, _ in _centre_codes(rgb, scene)}
    assert set(codes) == {"C", *candidates}
    for el in candidates:
        coded = codes[el] != codes["C"]
        assert coded == (el in METALS), (
            f"{el}: sketch code {codes[el]} (carbon's {codes['C']}), "
            f"{'in' if el in METALS else 'not in'} sketch_codes.METALS")
