"""Where the tests find the sketch CLI, the teacher renderer and the shared
structures (environment variables override). Tests get these as fixtures
(conftest.py); test_silhouette.py also runs as a script."""

import os
from pathlib import Path

TRAINING = Path(__file__).resolve().parent.parent
REPO = TRAINING.parent
STRUCTURES = Path(os.environ.get("PROT2PROT_STRUCTURES", REPO.parent / "shared" / "structures"))
BIN = Path(os.environ.get("PROT2PROT_BIN", REPO / "target" / "release" / "prot2prot"))
RENDER = TRAINING / "teacher" / "render.py"
