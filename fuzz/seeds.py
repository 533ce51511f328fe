"""Writes the seed inputs of the fuzz targets into fuzz/corpus/<target>/
(then `cargo fuzz cmin` keeps the ones that add coverage; fuzz/README.md).

Seeds come from real files, cut to a few kB so that they fit the targets'
-max_len: tests/data/ and ../shared/structures (heads of PDB and mmCIF
files, small gzip and BinaryCIF files), every case of the bad-input corpus
(tests/bad_inputs/test_bad_inputs.py) short enough, and the JSON and query
examples of README.md. Deterministic; existing files are left alone.

    .venv/bin/python fuzz/seeds.py [--bcif-python ~/.cache/prot2prot/bcif-venv/bin/python]

With --bcif-python (a venv with tests/data/requirements.txt), small
BinaryCIF files are made from mmCIF heads with tests/data/make_bcif.py.
"""

import argparse
import gzip
import hashlib
import json
import subprocess
import sys
import tempfile
import urllib.parse
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "structures"
CORPUS = ROOT / "fuzz" / "corpus"
MAX_SEED = 8192  # bytes: the structure targets' -max_len


def write(target, data):
    if isinstance(data, str):
        data = data.encode()
    if not data or len(data) > MAX_SEED:
        return
    d = CORPUS / target
    d.mkdir(parents=True, exist_ok=True)
    path = d / ("seed-" + hashlib.sha1(data).hexdigest()[:16])
    if not path.exists():
        path.write_bytes(data)


def text_of(path):
    raw = path.read_bytes()
    if raw[:2] == b"\x1f\x8b":
        raw = gzip.decompress(raw)
    return raw.decode("latin-1")


def head(text, max_bytes=4000):
    """The first lines of `text`, whole lines, within max_bytes."""
    out, n = [], 0
    for line in text.splitlines(keepends=True):
        if n + len(line) > max_bytes:
            break
        out.append(line)
        n += len(line)
    return "".join(out)


def pdb_models_head(text, atoms_per_model=6, models=3):
    """A multi-model PDB cut to a few atoms in each of its first models."""
    out, model, kept = [], 0, 0
    for line in text.splitlines(keepends=True):
        if line.startswith("MODEL"):
            model += 1
            kept = 0
            if model > models:
                break
            out.append(line)
        elif line.startswith(("ATOM", "HETATM")):
            if kept < atoms_per_model:
                out.append(line)
            kept += 1
        elif line.startswith("ENDMDL"):
            out.append(line)
    return "".join(out) + "END\n"


def cif_atoms_head(text, rows=12):
    """An mmCIF cut to its atom_site loop header and first rows."""
    lines = text.splitlines(keepends=True)
    start = next((i for i, l in enumerate(lines) if l.startswith("_atom_site.")), None)
    if start is None:
        return head(text)
    end = start
    while end < len(lines) and lines[end].startswith("_atom_site."):
        end += 1
    return "data_seed\nloop_\n" + "".join(lines[start:end + rows]) + "#\n"


def cif_models_head(text, per_model=4):
    """An mmCIF ensemble cut to a few atom_site rows of each model."""
    lines = text.splitlines(keepends=True)
    start = next(i for i, l in enumerate(lines) if l.startswith("_atom_site."))
    end = start
    while lines[end].startswith("_atom_site."):
        end += 1
    tags = [l.strip() for l in lines[start:end]]
    col = tags.index("_atom_site.pdbx_PDB_model_num")
    rows, count = [], {}
    for l in lines[end:]:
        if l.startswith(("#", "loop_", "_")):
            break
        m = l.split()[col]
        count[m] = count.get(m, 0) + 1
        if count[m] <= per_model:
            rows.append(l)
    return "data_seed\nloop_\n" + "".join(lines[start:end]) + "".join(rows) + "#\n"


def structure_seeds():
    """(name, bytes) of real structure inputs, each small."""
    seeds = []
    for p in sorted((SHARED / "edge").iterdir()):
        raw = p.read_bytes()
        if len(raw) <= MAX_SEED:
            seeds.append(raw)
        text = text_of(p)
        if text.lstrip().startswith(("data_", "loop_", "#")):
            seeds.append(cif_atoms_head(text).encode())
        else:
            seeds.append(head(text).encode())
    for p in [SHARED / "examples/5iy4.pdb", *sorted((SHARED / "train").iterdir())[:12]]:
        text = text_of(p)
        if p.name.endswith((".cif", ".cif.gz")):
            seeds.append(cif_atoms_head(text).encode())
        else:
            seeds.append(head(text, 3000).encode())
    nmr = text_of(SHARED / "frames/2juy_nmr_24models.pdb")
    seeds.append(pdb_models_head(nmr).encode())
    seeds.append(cif_models_head(text_of(ROOT / "tests/data/2juy_3models.cif.gz")).encode())
    for p in sorted((SHARED / "frames").glob("*.pdb.gz")):
        seeds.append(pdb_models_head(text_of(p), 4, 2).encode())
    return seeds


def bad_input_cases():
    """The bad-input corpus' cases (tests/bad_inputs), without the few
    that are megabytes by design (gzip bomb, 10^7 atoms)."""
    sys.path.insert(0, str(ROOT / "tests" / "bad_inputs"))
    import test_bad_inputs as bad  # noqa: E402 (builds its cases on import)
    return bad


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bcif-python", help="python of a venv with tests/data/requirements.txt")
    args = ap.parse_args()

    seeds = structure_seeds()
    bad = bad_input_cases()
    for c in bad.CASES:
        if c.file is not None:
            seeds.append(c.file[1])
        elif c.json_body is not None and "structure" in c.json_body:
            seeds.append(c.json_body["structure"].encode())
    # gzip of small seeds (plain gzip and the two-member form some tools write).
    small = [s for s in seeds if len(s) < 3000]
    for s in small[:20]:
        seeds.append(gzip.compress(s, mtime=0))
    seeds.append(gzip.compress(small[0], mtime=0) + gzip.compress(small[1], mtime=0))
    if args.bcif_python:
        with tempfile.TemporaryDirectory() as tmp:
            for i, text in enumerate([
                cif_atoms_head(text_of(SHARED / "edge/1BD2_short.cif.gz"), 6),
                cif_models_head(text_of(ROOT / "tests/data/2juy_3models.cif.gz"), 2),
                bad.CIF_HEAD + bad.CIF_ROW + "\n",
            ]):
                src, dst = Path(tmp) / f"{i}.cif", Path(tmp) / f"{i}.bcif"
                src.write_text(text)
                subprocess.run([args.bcif_python, str(ROOT / "tests/data/make_bcif.py"), str(src), str(dst)],
                               check=True, stdout=subprocess.DEVNULL)
                seeds.append(dst.read_bytes())
                seeds.append(gzip.compress(dst.read_bytes(), mtime=0))

    for s in seeds:
        write("structure", s)
        t = s
        if t[:2] == b"\x1f\x8b":
            try:
                t = gzip.decompress(t)
            except (OSError, EOFError):
                continue  # a truncated gzip: only the detection target
        if b"\0" in t[:64] and not t.lstrip().startswith((b"HEADER", b"ATOM", b"data_")):
            continue  # binary: only the detection target
        # Focused targets: a filter byte, then the text.
        is_cif = t.lstrip().startswith((b"data_", b"loop_", b"#", b"_atom_site"))
        for selector in (0x06, 0x0F):
            write("mmcif" if is_cif else "pdb", bytes([selector]) + t)

    # Options: carrier byte (0 JSON body, 1 multipart options, 2 query,
    # 3 animation body), then the carrier's bytes.
    bodies = []
    for c in bad.CASES:
        if c.json_body is not None:
            body = dict(c.json_body)
            if "structure" in body:
                body["structure"] = bad.GOOD
            bodies.append(json.dumps(body))
        if c.options is not None:
            write("options", b"\x01" + c.options.encode())
        if c.query is not None:
            write("options", b"\x02" + urllib.parse.urlencode(c.query).encode())
        if c.raw is not None and c.ctype == "application/json" and len(c.raw) < 4096:
            write("options", b"\x00" + c.raw)
    readme = [
        {"style": "chalk", "size": 512, "viewport": {"fit": True}, "color": "#33aa55"},
        {"pdb_id": "1BD2", "style": "chalk_shadow", "size": 512,
         "viewport": "{\"dist\": 200, \"rotation\": [[1,0,0],[0,1,0],[0,0,1]]}"},
        {"style": "chalk_shadow", "viewport": {"fit": True}, "background": "transparent", "format": "webp"},
        {"output": "sketch", "size": 512, "viewport": {"fit": True}},
        {"chains": ["A"]},
        {"pdb_id": "5IY4", "viewport": {"fit": True, "euler": {"x": 20, "y": -30, "z": 5}, "pan": {"x": 3, "y": -2}},
         "colors": [{"chains": ["A"], "color": "#ff0000"}, {"residues": "B:10-45", "color": "#0072B2"}],
         "color_by": "chain", "color_strength": 0.5, "color_blend": 0.3, "waters": True, "hydrogens": False,
         "hetero": False, "frame": 0, "quality": 80, "format": "jpeg"},
        {"structure": bad.GOOD, "animation": {"kind": "turntable", "frames": 24, "axis": "y"}, "format": "gif",
         "fps": 12},
        {"pdb_id": "2JUY", "animation": {"kind": "zoom", "frames": 8, "from": 300, "to": 50}, "format": "apng"},
        {"pdb_id": "AF-P69905-F1", "animation": {"kind": "rock", "magnitude": 20}, "format": "zip"},
        {"pdb_id": "pdb_00005iy4", "animation": {"kind": "still"}, "format": "mp4"},
    ]
    bodies += [json.dumps(b) for b in readme]
    for b in bodies:
        write("options", b"\x00" + b.encode())
        opts = {k: v for k, v in json.loads(b).items() if k not in ("pdb_id", "structure")}
        write("options", b"\x01" + json.dumps(opts).encode())
        write("options", b"\x03" + b.encode())
    for q in [
        "pdb_id=5IY4&style=simple_surf&size=512&viewport=%7B%22fit%22%3Atrue%7D",
        "pdb_id=5IY4&style=chalk&quality=80&color_by=chain",
        "pdb_id=5IY4&chains=A,B&waters=true&hetero=false&frame=0&output=sketch&size=64",
        "pdb_id=AF-P69905-F1&colors=%5B%7B%22chains%22%3A%5B%22A%22%5D%2C%22color%22%3A%22%23ff0000%22%7D%5D",
    ]:
        write("options", b"\x02" + q.encode())

    # The sketch target reads structured choices from its bytes: any bytes
    # are a scene. Fixed pseudo-random seeds of a few sizes.
    for i, n in enumerate([8, 32, 64, 128, 256, 512, 1024, 2048]):
        data = b"".join(hashlib.sha256(f"{i}:{k}".encode()).digest() for k in range(n // 32 + 1))[:n]
        write("sketch", data)
    for target in sorted(p.name for p in CORPUS.iterdir()):
        files = list((CORPUS / target).iterdir())
        print(target, len(files), "files", sum(f.stat().st_size for f in files), "bytes")


if __name__ == "__main__":
    main()
