"""A view built with some styles gets the others on a later run, as the
images a run of all styles makes (make_dataset.backfill_styles).

Run: training/.venv/bin/python -m pytest training/tests/test_dataset_backfill.py -v
Needs the release sketch CLI (cargo build --release; or PROT2PROT_BIN=...).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

import make_dataset as M  # training/dataset, on the path by training/pytest.ini


def _build(data_dir: Path, styles: str, sketch_bin: Path, structures: Path) -> int:
    return M.main(["--split", "train", "--views", "1", "--size", "128", "--samples", "1", "--nice", "0",
                   "--styles", styles, "--data-dir", str(data_dir), "--bin", str(sketch_bin),
                   "--structures", str(structures)])


def _pixels(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path))


def test_missing_styles_are_rendered_later_as_a_full_run_renders_them(tmp_path, sketch_bin, structures):
    later, full = tmp_path / "later", tmp_path / "full"
    assert _build(later, "simple_surf", sketch_bin, structures) == 0
    view = later / "train/128/views/000000"
    first = json.loads((view / "meta.json").read_text())
    assert list(first["renders"]) == ["simple_surf"] and not (view / "chalk.png").exists()
    surf_before = (view / "simple_surf.png").read_bytes()

    assert _build(later, "simple_surf,chalk", sketch_bin, structures) == 0
    assert _build(full, "chalk,simple_surf", sketch_bin, structures) == 0
    meta = json.loads((view / "meta.json").read_text())
    whole = json.loads((full / "train/128/views/000000/meta.json").read_text())

    assert (view / "simple_surf.png").read_bytes() == surf_before  # not rendered again
    np.testing.assert_array_equal(_pixels(view / "chalk.png"), _pixels(full / "train/128/views/000000/chalk.png"))
    assert list(meta["renders"]) == ["simple_surf", "chalk"]  # canonical order, whatever order was asked
    assert meta["files"] == whole["files"]
    assert {k: v for k, v in meta.items() if k not in ("renders", "timings")} == \
        {k: v for k, v in whole.items() if k not in ("renders", "timings")}
    assert meta["timings"]["render_all_s"] > first["timings"]["render_all_s"]
    assert "chalk_s" in meta["timings"] and meta["timings"]["simple_surf_s"] == first["timings"]["simple_surf_s"]
    rows = (later / "train/128/metadata.jsonl").read_text().splitlines()
    assert [json.loads(r)["renders"].keys() for r in rows] == [meta["renders"].keys()]

    # Nothing missing: a third run changes nothing.
    assert _build(later, "chalk", sketch_bin, structures) == 0
    assert json.loads((view / "meta.json").read_text()) == meta
