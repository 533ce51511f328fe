"""Shared fixtures: the sketch CLI, the teacher renderer, the structures."""

import pytest

import locations


@pytest.fixture(scope="session")
def sketch_bin():
    if not locations.BIN.is_file():
        pytest.fail(f"sketch CLI not found at {locations.BIN}: run `cargo build --release` or set PROT2PROT_BIN")
    return locations.BIN


@pytest.fixture(scope="session")
def render_script():
    return locations.RENDER


@pytest.fixture(scope="session")
def structures():
    return locations.STRUCTURES
