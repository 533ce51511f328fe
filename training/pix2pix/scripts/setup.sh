#!/usr/bin/env bash
# Creates training/pix2pix/.venv and installs the pinned pix2pix requirements.
# Safe to re-run. PYTHON=/path/to/python3 picks the interpreter (3.10-3.13).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/.." && pwd)"  # training/pix2pix
py="${PYTHON:-python3}"
command -v "$py" >/dev/null 2>&1 || { echo "error: $py not found (set PYTHON=...)" >&2; exit 1; }
"$py" -m venv "$top/.venv"
# A fresh venv's setuptools is old; upgrade before installing anything else.
"$top/.venv/bin/python" -m pip install --upgrade pip setuptools
"$top/.venv/bin/python" -m pip install -r "$top/requirements.txt"
"$top/.venv/bin/python" -c 'import torch, onnxruntime, skimage; print("torch", torch.__version__, "onnxruntime", onnxruntime.__version__, "scikit-image", skimage.__version__, "ok")'
