"""The dataset plan: the views the shipped models were trained and measured
on stay exactly as they were, and the views drawn over the grown corpus are
weighted as documented (close-ups, nucleic acids, any model of an ensemble).

Run: training/.venv/bin/python -m pytest training/tests/test_dataset_plan.py -v
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

import make_dataset as M  # training/dataset, on the path by training/pytest.ini

HERE = Path(__file__).resolve().parent

# sha256 of the plans of views 0..599 (train) and 0..99 (test), computed with
# make_dataset.py as of commit 9fd0eea (the shipped models' dataset).
V1_PLANS = {
    "train": "d168baf41cc86f1ead63c3e4874d081e19e3432d12877167c5bd2ca6cadeef1d",
    "test": "57fe1d5f504c518c7ee9379b85e35ca1bd55d831b6cba8831ecfb3c03fd4943b",
}


def structures(split: str) -> list[str]:
    return M.list_structures(M.DEFAULT_STRUCTURES, M.read_holdout(HERE.parent / "dataset" / "holdout.txt"), split)


@pytest.mark.parametrize("split", ["train", "test"])
def test_the_shipped_views_plan_as_before(split):
    st = structures(split)
    plans = [M.plan_view(M.view_rng(0, split, k), st) for k in range(M.V2_FIRST[split])]
    assert hashlib.sha256(json.dumps(plans, sort_keys=True).encode()).hexdigest() == V1_PLANS[split]


def test_corpus_views_are_weighted_toward_close_ups_and_nucleic_acids():
    pool = M.v2_pool(structures("train"), M.read_corpus(M.CORPUS_MANIFEST, "train"))
    assert sum(p["nucleic"] for p in pool) >= 25 and len(pool) >= 150
    nucleic = {p["path"] for p in pool if p["nucleic"]}
    plans = [M.plan_view_v2(M.view_rng(0, "train", k), pool) for k in range(600, 2000)]
    close = sum(p["viewport"]["dist"] < M.CLOSE_DIST for p in plans) / len(plans)
    nuc = sum(p["structure"] in nucleic for p in plans) / len(plans)
    assert 0.45 <= close <= 0.55, close
    assert 0.2 <= nuc <= 0.3, nuc
    assert all(M.DIST_RANGE[0] <= p["viewport"]["dist"] <= M.DIST_RANGE[1] for p in plans)
    assert any(p["frame"] > 0 for p in plans), "ensembles contribute other models than the first"
    # The test split's corpus structures never appear in training.
    test = {c["path"] for c in M.read_corpus(M.CORPUS_MANIFEST, "test")}
    assert test and not test & {p["structure"] for p in plans}
