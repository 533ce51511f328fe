"""The trainer's style selection (training/pix2pix/p2p/data.py, numpy only): one style,
several, or all of them for a shared-trunk generator, and which views such a run reads."""

from __future__ import annotations

import json
import sys

import pytest

import locations

sys.path.insert(0, str(locations.TRAINING / "pix2pix"))
from p2p import data as D  # noqa: E402


def test_parse_styles_canonical_order():
    assert D.parse_styles("chalk") == ("chalk",)
    assert D.parse_styles("all") == D.STYLES
    assert D.parse_styles("chalk_shadow, simple_surf") == ("simple_surf", "chalk_shadow")
    assert D.styles_tag(D.STYLES) == "all"
    assert D.styles_tag(("simple_surf", "chalk")) == "simple_surf+chalk"


@pytest.mark.parametrize("text", ["", ",", "chalky", "chalk,glass"])
def test_parse_styles_refuses_unknown(text):
    with pytest.raises(D.DataError, match="expected simple_surf, chalk, chalk_shadow"):
        D.parse_styles(text)


def _view(root, k, styles):
    d = root / "train" / "512" / "views" / f"{k:06d}"
    d.mkdir(parents=True)
    files = {"sketch": "sketch.png", **{s: f"{s}.png" for s in styles}}
    for name in files.values():
        (d / name).write_bytes(b"png")
    (d / "meta.json").write_text(json.dumps({"files": files, "sketch_version": "p2p-precise-1",
                                             "viewport": {"dist": 50}}))


def test_multi_style_runs_read_views_with_every_style(tmp_path):
    _view(tmp_path, 0, D.STYLES)
    _view(tmp_path, 1, ("simple_surf", "chalk"))  # no chalk_shadow render
    assert [v.id for v in D.list_views(tmp_path, "train", 512, "chalk_shadow")] == ["000000"]
    assert [v.id for v in D.list_views(tmp_path, "train", 512, ("simple_surf", "chalk"))] == ["000000", "000001"]
    assert [v.id for v in D.list_views(tmp_path, "train", 512, D.STYLES)] == ["000000"]
    (tmp_path / "train" / "512" / "views" / "000000" / "chalk.png").unlink()
    with pytest.raises(D.DataError, match="simple_surf/chalk/chalk_shadow"):
        D.list_views(tmp_path, "train", 512, D.STYLES)
