"""The dataset pack: sketches left out of the archive come back bit for bit
from scene.json (`prot2prot redraw`), tampering is caught, unpacking resumes."""

import io
import json
import subprocess
import sys
import tarfile

import numpy as np
import pytest
from PIL import Image

import locations

sys.path.insert(0, str(locations.TRAINING / "dataset"))
import pack  # noqa: E402


def make_view(view_dir, sketch_bin, structures, viewport):
    view_dir.mkdir(parents=True)
    subprocess.run([str(sketch_bin), "sketch", str(structures / "examples" / "5iy4.pdb"), "--viewport",
                    json.dumps(viewport), "--size", "128", "--out", str(view_dir / "sketch.png"),
                    "--simple-out", str(view_dir / "simple.png"), "--scene-out", str(view_dir / "scene.json")],
                   check=True, capture_output=True)
    rng = np.random.default_rng(len(str(view_dir)))
    Image.fromarray(rng.integers(0, 256, (128, 128, 3), dtype=np.uint8)).save(view_dir / "chalk.png")
    files = {"sketch": "sketch.png", "simple": "simple.png", "scene": "scene.json", "chalk": "chalk.png"}
    (view_dir / "meta.json").write_text(json.dumps({"view": 0, "files": files, "renders": {"chalk": {}}}))


def test_pack_round_trip(tmp_path, sketch_bin, structures):
    data = tmp_path / "data"
    make_view(data / "train/128/views/000000", sketch_bin, structures, {"fit": True})
    make_view(data / "train/128/views/000001", sketch_bin, structures,
              {"dist": 60, "rotation": [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]})
    (data / "train/128/views/000002").mkdir()  # unfinished: no meta.json, not packed
    archive = tmp_path / "d.tar.gz"
    index = pack.pack(data, ["train"], archive)
    assert [v["dir"] for v in index["views"]] == ["train/128/views/000000", "train/128/views/000001"]
    with tarfile.open(archive) as tar:
        names = tar.getnames()
    assert names[0] == "pack.json" and not any(n.endswith(("sketch.png", "simple.png")) for n in names)

    out = tmp_path / "out"
    assert pack.unpack(archive, out, sketch_bin) == (2, 2)
    for v in ("000000", "000001"):
        for name in ("sketch.png", "simple.png"):
            a, b = (np.asarray(Image.open(d / "train/128/views" / v / name)) for d in (data, out))
            assert np.array_equal(a, b), (v, name)
        assert (out / "train/128/views" / v / "chalk.png").read_bytes() == \
            (data / "train/128/views" / v / "chalk.png").read_bytes()
    assert len((out / "train/128/metadata.jsonl").read_text().splitlines()) == 2
    assert pack.unpack(archive, out, sketch_bin) == (2, 0)  # all there: nothing to do

    # A sketch that does not come back the same (here: its scene moved in the archive) is refused.
    repacked = tmp_path / "r.tar.gz"
    with tarfile.open(archive) as src, tarfile.open(repacked, "w:gz") as dst:
        for m in src.getmembers():
            blob = src.extractfile(m).read()
            if m.name.endswith("000001/scene.json"):
                scene = json.loads(blob)
                scene["atoms"]["x"] = [x + 1.0 for x in scene["atoms"]["x"]]
                blob = json.dumps(scene).encode()
            m.size = len(blob)
            dst.addfile(m, io.BytesIO(blob))
    with pytest.raises(pack.PackError, match="000001: sketch.png"):
        pack.unpack(repacked, tmp_path / "out2", sketch_bin)
