#!/usr/bin/env bash
# Creates training/.venv (Python 3.11, required by the bpy wheel) and installs
# the pinned teacher-renderer / dataset requirements. Safe to re-run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="${PYTHON:-python3.11}"
command -v "$py" >/dev/null 2>&1 || py=python3
ver="$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
if [ "$ver" != "3.11" ]; then
  echo "error: bpy wheels need Python 3.11, but $py is $ver (set PYTHON=/path/to/python3.11)" >&2
  exit 1
fi
"$py" -m venv "$here/.venv"
"$here/.venv/bin/python" -m pip install --upgrade pip setuptools
"$here/.venv/bin/python" -m pip install -r "$here/requirements.txt"
"$here/.venv/bin/python" -c 'import bpy; print("bpy", bpy.app.version_string, "ok")'
