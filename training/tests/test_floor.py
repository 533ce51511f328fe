"""chalk_shadow's floor as the service computes it (src/floor.rs, `prot2prot floor`) against the
teacher's: the teacher renders chalk_shadow as chalk on a shadow-catching floor, so chalk plus the
computed floor must come out as the teacher's chalk_shadow. Both read the studio rig from
src/studio.json; a change to one side alone fails here.

Run: training/.venv/bin/python -m pytest training/tests/test_floor.py -v (needs the release CLI).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import locations

sys.path.insert(0, str(locations.TRAINING / "teacher"))
from styles import STUDIO_RIG, STYLES  # noqa: E402

SIZE = 128


@pytest.fixture(scope="module")
def scene(tmp_path_factory, sketch_bin, structures):
    d = tmp_path_factory.mktemp("floor")
    subprocess.run([str(sketch_bin), "sketch", str(structures / "train/1ahsA.pdb.gz"), "--viewport",
                    json.dumps({"dist": 90, "euler": {"x": 30, "y": -20, "z": 10}}), "--size", str(SIZE),
                    "--out", str(d / "sketch.png"), "--scene-out", str(d / "scene.json")],
                   check=True, capture_output=True)
    return d


def _render(render_script: Path, scene: Path, style: str, out: Path) -> np.ndarray:
    subprocess.run([sys.executable, str(render_script), "--scene", str(scene), "--style", style, "--out", str(out),
                    "--quiet"], check=True, capture_output=True)
    return np.asarray(Image.open(out).convert("RGB")).astype(np.int16)


def test_the_teacher_reads_the_shared_rig():
    rig = json.loads(STUDIO_RIG.read_text())
    shadow = STYLES["chalk_shadow"]
    assert shadow.floor and STUDIO_RIG == locations.REPO / "src" / "studio.json"
    assert shadow.lights == tuple((tuple(lt["from"]), lt["angle_deg"], lt["strength"]) for lt in rig["lights"])
    assert (shadow.floor_gap, shadow.floor_albedo[0], shadow.floor_emission, shadow.white_level,
            shadow.world_strength) == (rig["floor_gap"], rig["floor_albedo"], rig["floor_emission"],
                                       rig["white_level"], rig["chalk_world_strength"])


def test_chalk_plus_the_computed_floor_is_the_teachers_chalk_shadow(scene, tmp_path, sketch_bin, render_script):
    chalk = _render(render_script, scene / "scene.json", "chalk", tmp_path / "chalk.png")
    teacher = _render(render_script, scene / "scene.json", "chalk_shadow", tmp_path / "shadow.png")
    subprocess.run([str(sketch_bin), "floor", str(scene / "scene.json"), "--render", str(tmp_path / "chalk.png"),
                    "--out", str(tmp_path / "ours.png")], check=True, capture_output=True)
    ours = np.asarray(Image.open(tmp_path / "ours.png").convert("RGB")).astype(np.int16)
    background = np.asarray(Image.open(scene / "sketch.png").convert("RGB")).sum(-1) == 0
    shadow = background & (teacher.min(-1) < 250)
    assert shadow.sum() > 200, "the view has too little floor shadow to test"
    plain = np.abs(chalk - teacher)[background].mean()
    err = np.abs(ours - teacher)[background].mean()
    # Measured: 0.2-0.6 grey levels over the background of 512² views, against 1-2 for chalk alone.
    assert err < 0.5 * plain, f"background error {err:.2f} levels with the floor, {plain:.2f} without"
    assert np.abs(ours - teacher)[shadow].mean() < 6, "the shadow's darkness is off"


def test_no_floor_when_the_camera_is_below_it(scene, tmp_path, sketch_bin, render_script):
    # The same atoms moved above the camera's eye line: the floor under them would be above the
    # camera and hide them, so neither the teacher nor the service draws it.
    raw = json.loads((scene / "scene.json").read_text())
    atoms = raw["atoms"]
    top = max(y + r for y, r in zip(atoms["y"], atoms["radius"]))
    atoms["y"] = [y - top - 10.0 for y in atoms["y"]]
    high = tmp_path / "high.json"
    high.write_text(json.dumps(raw))
    chalk = _render(render_script, high, "chalk", tmp_path / "chalk.png")
    shadow = _render(render_script, high, "chalk_shadow", tmp_path / "shadow.png")
    assert np.array_equal(chalk, shadow), "the teacher drew a floor above the camera"
    subprocess.run([str(sketch_bin), "floor", str(high), "--render", str(tmp_path / "chalk.png"),
                    "--out", str(tmp_path / "ours.png")], check=True, capture_output=True)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "ours.png").convert("RGB")).astype(np.int16), chalk)
