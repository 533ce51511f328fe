"""Training and evaluation on another sketch version (p2p/data.py load_arrays `version`):
the sketches are redrawn from each view's scene.json by the CLI, cached apart, and an
unknown version is a clear error."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import locations
from p2p import data as D  # training/pix2pix, on the path by pytest.ini

sys.path.insert(0, str(locations.TRAINING / "teacher"))
from styles import STYLES  # noqa: E402 (the teacher's styles)

SIZE = 256


def _view(root, k, sketch_bin, structures, viewport):
    d = root / "train" / str(SIZE) / "views" / f"{k:06d}"
    d.mkdir(parents=True)
    subprocess.run([str(sketch_bin), "sketch", str(structures / "examples" / "5iy4.pdb"), "--viewport",
                    json.dumps(viewport), "--size", str(SIZE), "--out", str(d / "sketch.png"),
                    "--scene-out", str(d / "scene.json")], check=True, capture_output=True)
    Image.new("RGB", (SIZE, SIZE), (255, 255, 255)).save(d / "chalk.png")
    files = {"sketch": "sketch.png", "scene": "scene.json", "chalk": "chalk.png"}
    (d / "meta.json").write_text(json.dumps({"files": files, "sketch_version": "p2p-precise-1"}))


def test_another_sketch_version_is_redrawn_from_the_scene(tmp_path, sketch_bin, structures):
    data, cache = tmp_path / "data", tmp_path / "cache"
    _view(data, 0, sketch_bin, structures, {"fit": True})
    _view(data, 1, sketch_bin, structures, {"dist": 60, "rotation": [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]})
    views = D.list_views(data, "train", SIZE, "chalk")
    load = dict(cache_dir=cache, binary=sketch_bin)
    own, _ = D.load_arrays(views, "train", SIZE, SIZE, "chalk", **load)
    same, _ = D.load_arrays(views, "train", SIZE, SIZE, "chalk", version="p2p-precise-1", **load)
    near, _ = D.load_arrays(views, "train", SIZE, SIZE, "chalk", version="p2p-near-1", **load)
    surface, _ = D.load_arrays(views, "train", SIZE, SIZE, "chalk", version="p2p-surface-1", **load)
    for i, v in enumerate(views):
        assert np.array_equal(own[i], np.asarray(Image.open(v.dir / "sketch.png").convert("RGB")))
        assert np.array_equal(D.redraw_sketch(v, SIZE, sketch_bin, "p2p-near-1"), near[i])
        # The same discs with depth from the nearest surface instead of the camera: every blue
        # (and outline grey) is at most the camera depth's.
        assert (near[i] <= own[i]).all() and not np.array_equal(near[i], own[i])
        # The visible sphere surfaces: other colours where atoms overlap, the same footprint
        # (up to the faintest anti-aliased rim pixels, where overlapping edges add up in near).
        assert np.array_equal(D.redraw_sketch(v, SIZE, sketch_bin, "p2p-surface-1"), surface[i])
        assert not np.array_equal(surface[i], near[i])
        assert ((surface[i].max(-1) > 0) != (near[i].max(-1) > 0)).mean() < 1e-3
    assert np.array_equal(own, same)
    assert len(list((cache / f"train-{SIZE}").glob("sketch-*.npy"))) == 3  # own version once, the others apart

    with pytest.raises(D.DataError, match="known: p2p-precise-1"):
        D.load_arrays(views, "train", SIZE, SIZE, "chalk", version="p2p-bogus-1", cache_dir=tmp_path / "c2",
                      binary=sketch_bin)


def test_near_depth_span_has_the_teacher_fogs_floor():
    # p2p-near-1's blue is meant to be the teacher's fog coordinate: the same floor on the span.
    rust = (locations.REPO / "src" / "sketch" / "encoding.rs").read_text()
    floor = float(re.search(r"pub const NEAR_MIN_SPAN: f32 = ([0-9.]+);", rust).group(1))
    assert {s.fog_min_span for s in STYLES.values() if s.fog_strength > 0} == {floor}
