"""The trainer's view selection (train.py --views) and the view-id record that
checkpoints and the manifest keep: a run on a split with a gap (a view that
finished after later ones, as view 619 did) is named exactly and can be repeated."""

from pathlib import Path

import pytest

from p2p import data as D  # training/pix2pix, on the path by training/pytest.ini


def views(*ids):
    return [D.View(f"{i:06d}", Path(f"/v/{i:06d}"), {}) for i in ids]


def test_ranges_round_trip_through_the_record():
    ids = [f"{i:06d}" for i in [*range(0, 619), *range(620, 1090)]]
    record = D.id_ranges(ids)
    assert record == "000000-000618,000620-001089"
    assert [f"{i:06d}" for i in D.parse_ids(record)] == ids


def test_single_ids_and_unpadded_ranges():
    assert D.id_ranges(["000003", "000005", "000006"]) == "000003,000005-000006"
    assert D.parse_ids("3, 5-6") == [3, 5, 6]


def test_select_keeps_id_order_and_drops_the_rest():
    got = D.select_views(views(0, 1, 2, 3, 5, 8), "5,0-2")
    assert [v.id for v in got] == ["000000", "000001", "000002", "000005"]


def test_a_listed_view_that_is_not_finished_is_an_error_naming_it():
    with pytest.raises(D.DataError, match=r"1 listed views are not finished.*\[4\]"):
        D.select_views(views(0, 1, 2, 3, 5), "0-5")


@pytest.mark.parametrize("spec", ["a-3", "7-2", "1,,2", ""])
def test_malformed_specs_are_errors_naming_the_part(spec):
    with pytest.raises(D.DataError, match="--views"):
        D.parse_ids(spec)
