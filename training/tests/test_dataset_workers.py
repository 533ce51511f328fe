"""Runs over the same view ids at once share them (make_dataset.claim_view): a view that
another run holds is left to it, and a killed run's view is free again.

Run: training/.venv/bin/python -m pytest training/tests/test_dataset_workers.py -v
Needs the release sketch CLI (cargo build --release; or PROT2PROT_BIN=...).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import make_dataset as M  # training/dataset, on the path by training/pytest.ini


@pytest.fixture
def other_run(tmp_path):
    """Another process that holds view 000000's claim (as a run rendering it does) until killed."""
    view = tmp_path / "train/128/views/000000"
    view.mkdir(parents=True)
    code = ("import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_CREAT | os.O_RDWR); "
            "fcntl.flock(fd, fcntl.LOCK_EX); print('held', flush=True); time.sleep(120)")
    p = subprocess.Popen([sys.executable, "-c", code, str(view / M.CLAIM)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    yield p
    p.kill()
    p.wait()


def test_a_claim_excludes_others_until_released_or_its_run_dies(tmp_path, other_run):
    view = tmp_path / "train/128/views/000000"
    assert M.claim_view(view) is None  # held by the other run
    other_run.kill()
    other_run.wait()
    assert (view / M.CLAIM).exists()  # a killed run leaves its claim file, unlocked
    fd = M.claim_view(view)
    assert fd is not None and (view / M.CLAIM).read_text() == f"{os.getpid()}\n"
    held = subprocess.run([sys.executable, "-c", "import make_dataset as M, sys; print(M.claim_view(__import__('pathlib').Path(sys.argv[1])))",
                           str(view)], capture_output=True, text=True, cwd=Path(M.__file__).parent)
    assert held.stdout.strip() == "None", held.stderr
    M.release_view(view, fd)
    assert not (view / M.CLAIM).exists()
    again = M.claim_view(view)
    assert again is not None
    M.release_view(view, again)


def test_a_run_leaves_views_held_elsewhere_and_renders_the_rest(tmp_path, sketch_bin, structures, other_run):
    views = tmp_path / "train/128/views"
    rc = M.main(["--split", "train", "--views", "2", "--size", "128", "--samples", "1", "--nice", "0",
                 "--styles", "simple_surf", "--data-dir", str(tmp_path), "--bin", str(sketch_bin),
                 "--structures", str(structures)])
    assert rc == 0
    assert not (views / "000000" / "meta.json").exists() and (views / "000000" / M.CLAIM).exists()
    assert json.loads((views / "000001" / "meta.json").read_text())["view"] == 1
    assert not (views / "000001" / M.CLAIM).exists()


def test_runs_at_once_render_each_view_once(tmp_path, sketch_bin, structures):
    # Processes of their own, so that both log to the dataset's log (pytest keeps its own logging).
    cmd = [sys.executable, M.__file__, "--split", "train", "--views", "4", "--size", "128", "--samples", "1",
           "--nice", "0", "--threads", "1", "--styles", "simple_surf", "--data-dir", str(tmp_path),
           "--bin", str(sketch_bin), "--structures", str(structures)]
    runs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    for run in runs:
        _, err = run.communicate()
        assert run.returncode == 0, err
    log = (tmp_path / "train/128/make_dataset.log").read_text()
    rendered = sorted(int(ln.split("view ")[1].split()[0]) for ln in log.splitlines() if " done in " in ln)
    assert rendered == [0, 1, 2, 3]
    assert log.count("start: views 0..3") == 2
    assert len((tmp_path / "train/128/metadata.jsonl").read_text().splitlines()) == 4
    assert not list((tmp_path / "train/128/views").glob(f"*/{M.CLAIM}"))
