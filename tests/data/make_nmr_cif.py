"""Writes tests/data/2juy_3models.cif.gz: the first three models of the NMR
ensemble 2JUY as mmCIF with atom ids counting on across models, as RCSB
writes ensembles (biotite, pinned in requirements.txt here).

    python tests/data/make_nmr_cif.py
"""

import gzip
from pathlib import Path

import biotite.structure.io.pdb as pdb
import biotite.structure.io.pdbx as pdbx

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "../../../shared/structures/frames/2juy_nmr_24models.pdb"

stack = pdb.PDBFile.read(str(SOURCE)).get_structure(model=None)[:3]
cif = pdbx.CIFFile()
pdbx.set_structure(cif, stack)
out = HERE / "2juy_3models.cif"
cif.write(str(out))
(HERE / "2juy_3models.cif.gz").write_bytes(gzip.compress(out.read_bytes(), mtime=0))
out.unlink()
