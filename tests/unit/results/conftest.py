"""Fixtures of the results-file tests: test_hdf5's hand-made campaign (random arrays of a
campaign's shapes, no physics) written to a file, for the tests of other modules."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def synthetic():
    """The test_hdf5 module (tests are not a package: loaded by path), for its
    ``_synthetic_result`` and ``_write``."""
    path = Path(__file__).with_name("test_hdf5.py")
    spec = importlib.util.spec_from_file_location("results_test_hdf5_helpers", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def campaign_file(tmp_path, synthetic) -> Path:
    """A results file of the synthetic campaign (5 runs, 241 epochs, every epoch stored: the
    errors and sigmas are gzip-chunked, one run per chunk)."""
    return synthetic._write(
        tmp_path / "results.h5", synthetic._synthetic_result(), store_every_s=None
    )
