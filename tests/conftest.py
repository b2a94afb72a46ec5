"""Shared fixtures: the paper's Earth-Moon system and its two spacecraft states."""

from __future__ import annotations

import numpy as np
import pytest
from paper_values import LPF_STATE_ROT_ND, LUMIO_STATE_ROT_ND

from liaison_cli.dynamics.crtbp import CrtbpSystem


@pytest.fixture(scope="session")
def earth_moon() -> CrtbpSystem:
    return CrtbpSystem.earth_moon()


@pytest.fixture(scope="session")
def paper_states() -> np.ndarray:
    """``(2, 6)``: LUMIO, LPF (paper Table ICTable)."""
    return np.stack([LUMIO_STATE_ROT_ND, LPF_STATE_ROT_ND])


# The longest test files, started first: with the suite on two workers (pytest-xdist, one file
# to a worker), a file of several minutes collected last would run alone at the end. Measured on
# a cold numba cache (Dec 25, two workers): the newcomer's path 217 s (a fresh venv and its
# first compile), the fuzz file 170 s (its first `liaison run` compiles in a subprocess).
_FIRST = ("tests/install/test_newcomer_path.py", "tests/fuzz/test_fuzz_scenarios.py")


def pytest_collection_modifyitems(config, items):
    def rank(item):
        path = item.nodeid.split("::", 1)[0]
        return _FIRST.index(path) if path in _FIRST else len(_FIRST)

    items.sort(key=rank)  # stable: the rest keep their order
