"""Teacher-renderer properties: exact white background, determinism, clear errors.

Run: training/.venv/bin/python -m pytest training/tests/test_render.py -v
Needs the release sketch CLI (cargo build --release; or PROT2PROT_BIN=...).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image


SIZE = 128
VIEWPORT = {"dist": 90, "euler": {"x": 30, "y": -20, "z": 10}}


@pytest.fixture(scope="module")
def scene(tmp_path_factory, sketch_bin, structures):
    d = tmp_path_factory.mktemp("scene")
    subprocess.run([str(sketch_bin), "sketch", str(structures / "train/1ahsA.pdb.gz"), "--viewport", json.dumps(VIEWPORT),
                    "--size", str(SIZE), "--out", str(d / "sketch.png"), "--scene-out", str(d / "scene.json")],
                   check=True, capture_output=True)
    return d / "scene.json"


def _render(render: Path, scene: Path, style: str, out: Path, *extra: str) -> np.ndarray:
    subprocess.run([sys.executable, str(render), "--scene", str(scene), "--style", style, "--out", str(out), "--quiet", *extra],
                   check=True, capture_output=True)
    return np.asarray(Image.open(out))


@pytest.mark.parametrize("style", ["simple_surf", "chalk", "chalk_shadow"])
def test_background_white_and_deterministic(scene, tmp_path, style, render_script):
    a = _render(render_script, scene, style, tmp_path / "a.png")
    b = _render(render_script, scene, style, tmp_path / "b.png")
    assert a.shape == (SIZE, SIZE, 3) and a.dtype == np.uint8
    assert np.array_equal(a, b), "same scene, style and seed must give identical images"
    alpha = _render(render_script, scene, "mask", tmp_path / "mask.png")
    # Background away from atoms: a 4 px margin for the pixel filter (1.5 px),
    # the DoF blur and the denoiser's reach.
    from PIL import ImageFilter

    near = np.asarray(Image.fromarray(alpha).filter(ImageFilter.MaxFilter(9))) > 0
    bg = ~near
    if style == "chalk_shadow":
        floor = bg.copy()
        floor[: SIZE // 2] = False
        bg[SIZE // 2:] = False  # the floor (lower half) holds the shadow
        # The unshadowed floor is white too: most of the lower background.
        white = (a[floor] == 255).all(axis=-1).mean()
        assert white > 0.5, f"floor mostly not white ({white:.2f} of the lower background is 255)"
    assert bg.sum() > 1000
    assert (a[bg] == 255).all(), f"{style}: background not pure white (min {a[bg].min()})"
    assert a[~near].mean() > a[alpha == 255].mean(), "molecule should be darker than the background"


def test_bad_scene_is_rejected(tmp_path, render_script):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "prot2prot-scene", "version": 99}))
    p = subprocess.run([sys.executable, str(render_script), "--scene", str(bad), "--style", "chalk", "--out", str(tmp_path / "x.png")],
                       capture_output=True, text=True)
    assert p.returncode != 0 and "unsupported scene version" in p.stderr


def test_several_styles_in_one_process_match_single_renders(scene, tmp_path, render_script):
    # The dataset renders all styles in one Blender process; the images must be
    # the ones a separate process per style gives.
    p = subprocess.run([sys.executable, str(render_script), "--scene", str(scene), "--style", "chalk,simple_surf",
                        "--out", str(tmp_path / "multi-{style}.png"), "--quiet", "--stats"],
                       check=True, capture_output=True, text=True)
    stats = [json.loads(line) for line in p.stdout.splitlines() if line.startswith("{")]
    assert [s["style"] for s in stats] == ["chalk", "simple_surf"]
    for style in ("chalk", "simple_surf"):
        single = _render(render_script, scene, style, tmp_path / f"single-{style}.png")
        assert np.array_equal(np.asarray(Image.open(tmp_path / f"multi-{style}.png")), single), style


def test_several_styles_need_a_style_placeholder(scene, tmp_path, render_script):
    p = subprocess.run([sys.executable, str(render_script), "--scene", str(scene), "--style", "chalk,mask",
                        "--out", str(tmp_path / "x.png")], capture_output=True, text=True)
    assert p.returncode == 2 and "{style}" in p.stderr
