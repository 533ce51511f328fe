"""Default locations shared by the entry points, and the file checksum they
all record. Imports nothing heavy, so tools that need no torch (curve.py,
evaluate.py) can use it."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]  # p2p -> pix2pix -> training -> repository
CACHE = Path.home() / ".cache" / "prot2prot"
DEFAULT_DATA_DIR = Path(os.environ.get("PROT2PROT_DATASET", CACHE / "dataset"))
DEFAULT_CACHE_DIR = CACHE / "pix2pix-cache"
DEFAULT_RUNS = CACHE / "runs"
DEFAULT_EVAL_DIR = CACHE / "eval"
DEFAULT_BIN = REPO / "target" / "release" / "prot2prot"


def sha256(path: Path) -> str:
    """Hex sha256 of a file, as the manifest and provenance record it."""
    return hashlib.sha256(path.read_bytes()).hexdigest()
