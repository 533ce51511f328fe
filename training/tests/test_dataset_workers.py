"""Runs over the same view ids at once share them (make_dataset.claim_view): a view that a
live run holds is left to it, a dead run's claim is taken over.

Run: training/.venv/bin/python -m pytest training/tests/test_dataset_workers.py -v
Needs the release sketch CLI (cargo build --release; or PROT2PROT_BIN=...).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import make_dataset as M  # training/dataset, on the path by training/pytest.ini


@pytest.fixture
def other_worker():
    """A live process that looks like a make_dataset worker (its command line names it)."""
    p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)", "make_dataset.py"])
    yield p.pid
    p.kill()
    p.wait()


def test_claims_exclude_live_workers_and_not_dead_ones(tmp_path, other_worker):
    view = tmp_path / "000000"
    assert M.claim_view(view)
    assert not M.claim_view(view)  # held by this process
    M.release_view(view)
    assert M.claim_view(view)
    M.release_view(view)

    (view / M.CLAIM).write_text(f"{other_worker} {M._boot_id()}")
    assert not M.claim_view(view)
    (view / M.CLAIM).write_text(f"{other_worker} another-boot")  # a claim from before a restart
    assert M.claim_view(view)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (view / M.CLAIM).write_text(f"{dead.stdout.strip()} {M._boot_id()}")
    assert M.claim_view(view)
    assert sorted(p.name for p in view.iterdir()) == [M.CLAIM]  # no temporary file left


def test_a_run_leaves_views_held_elsewhere_and_renders_the_rest(tmp_path, sketch_bin, structures, other_worker):
    views = tmp_path / "train/128/views"
    (views / "000000").mkdir(parents=True)
    (views / "000000" / M.CLAIM).write_text(f"{other_worker} {M._boot_id()}")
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
    assert not list((tmp_path / "train/128/views").glob(f"*/{M.CLAIM}*"))
