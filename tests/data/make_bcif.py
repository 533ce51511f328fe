"""Writes the BinaryCIF test files in tests/data/ from mmCIF, with biotite's
encoders, so the Rust reader is tested on files that a real writer made.

biotite's `compress` picks, per column, the smallest of ByteArray, FixedPoint,
Delta, RunLength, IntegerPacking (1 or 2 bytes, signed or unsigned) and
StringArray chains, which exercises most BinaryCIF encodings; the unit tests
in src/structure/bcif.rs cover the rest (IntervalQuantization, 4-byte types).

Every category of the input is kept. Column types come from the content:
a column whose present values are all integers (written without leading
zeros or signs that an integer would lose) is written as integers, one whose
values are all numbers as floats, the rest as strings; '.' and '?' become
the BinaryCIF mask.

Only to regenerate the files (the tests read the committed ones), in a venv
outside git:
    python3 -m venv ~/.cache/prot2prot/bcif-venv
    ~/.cache/prot2prot/bcif-venv/bin/pip install -r tests/data/requirements.txt
    P=~/.cache/prot2prot/bcif-venv/bin/python S=../shared/structures
    $P tests/data/make_bcif.py $S/train/1bd2.cif.gz tests/data/1bd2.bcif
    $P tests/data/make_bcif.py $S/train/3kpr.cif.gz tests/data/3kpr.bcif.gz
    $P tests/data/make_bcif.py $S/train/5pti.cif.gz tests/data/5pti.bcif
    $P tests/data/make_bcif.py $S/edge/multimodel_warning.cif.gz \
        tests/data/multimodel_warning.bcif.gz
The output is the same bytes on every run.

Usage: python tests/data/make_bcif.py IN.cif[.gz] OUT.bcif[.gz] [--tile N]
    --tile N  repeat the atom_site rows N times, shifted in x (a large file
              for timing the reader; not committed); with OUT.cif[.gz] the
              tiled mmCIF text is written instead, to time the mmCIF path
"""

import argparse
import gzip
import io
import re

import numpy as np
from biotite.structure.io import pdbx

INT = re.compile(r"-?(0|[1-9][0-9]*)\Z")


def column_array(values):
    """The typed array for a CIF column's present values."""
    if all(INT.match(v) for v in values):
        ints = np.array([int(v) for v in values], dtype=np.int64)
        if np.abs(ints).max(initial=0) < 2**31:
            return ints.astype(np.int32)
    try:
        return np.array([float(v) for v in values], dtype=np.float64)
    except ValueError:
        return np.array(values, dtype=str)


def to_bcif_column(column):
    mask = column.mask.array if column.mask is not None else None
    text = column.as_array(str)
    present = text if mask is None else text[mask == pdbx.MaskValue.PRESENT]
    typed = column_array(list(present))
    if mask is None:
        return pdbx.BinaryCIFColumn(typed)
    data = np.zeros(len(text), dtype=typed.dtype)
    data[mask == pdbx.MaskValue.PRESENT] = typed
    return pdbx.BinaryCIFColumn(data, mask)


def tile(category, copies):
    """atom_site repeated `copies` times, each copy 200 Å further in x,
    with its own atom ids and chain names."""
    out = pdbx.CIFCategory()
    n = category.row_count
    for name, column in category.items():
        text = column.as_array(str)
        rows = np.tile(text, copies)
        if name == "Cartn_x":
            shift = np.repeat(np.arange(copies) * 200.0, n)
            rows = np.array([f"{float(v) + s:.3f}" for v, s in zip(rows, shift)])
        elif name == "id":
            rows = np.arange(1, n * copies + 1).astype(str)
        elif name in ("label_asym_id", "auth_asym_id"):
            suffix = np.repeat(np.arange(copies), n).astype(str)
            rows = np.char.add(rows, suffix)
        out[name] = pdbx.CIFColumn(rows)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--tile", type=int, default=1)
    a = ap.parse_args()
    opener = gzip.open if a.input.endswith(".gz") else open
    with opener(a.input, "rt") as f:
        cif = pdbx.CIFFile.read(f)
    if ".cif" in a.output:
        for block in cif.values():
            block["atom_site"] = tile(block["atom_site"], a.tile)
        text = io.StringIO()
        cif.write(text)
        return write(a.output, text.getvalue().encode())
    bcif = pdbx.BinaryCIFFile()
    for block_name, block in cif.items():
        out = pdbx.BinaryCIFBlock()
        for name, category in block.items():
            if name == "atom_site" and a.tile > 1:
                category = tile(category, a.tile)
            out[name] = pdbx.BinaryCIFCategory(
                {c: to_bcif_column(col) for c, col in category.items()}
            )
        bcif[block_name] = out
    bcif = pdbx.compress(bcif)
    buf = io.BytesIO()
    bcif.write(buf)
    write(a.output, buf.getvalue())


def write(path, data):
    if path.endswith(".gz"):
        data = gzip.compress(data, mtime=0)
    with open(path, "wb") as f:
        f.write(data)


if __name__ == "__main__":
    main()
