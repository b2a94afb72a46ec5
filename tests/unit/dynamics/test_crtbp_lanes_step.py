"""The CRTBP's column-by-column DOP853 step (dynamics/crtbp_lanes.py, crtbp_lanes_step.py): the
generated file is what its generator writes, and the step gives the lanes integrator's
stage-by-stage results bit for bit (reference: ``lanes._integrate_stages``, the path every
other model takes, which test_batch_filter_speed_equivalence.py checks against the scalar
propagator)."""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
import pytest

from liaison_cli.dynamics import crtbp_lanes
from liaison_cli.dynamics import lanes as lk
from liaison_cli.dynamics import propagate as prop
from liaison_cli.dynamics.crtbp import CRTBP_MODEL_ID


def test_generated_step_is_what_the_generator_writes():
    path = Path(crtbp_lanes.__file__).with_name("crtbp_lanes_step.py")
    assert path.read_text() == crtbp_lanes.step_source(), (
        "dynamics/crtbp_lanes_step.py is stale: run python -m liaison_cli.dynamics.crtbp_lanes"
    )


@numba.njit(cache=True)
def _both_paths(lane_params, y0, h, n_steps):
    """``y0`` (42 * LANES) advanced by integrate_fixed_lanes (the CRTBP: column by column) and
    by _integrate_stages (stage by stage); returns both."""
    L = lk.LANES
    fast = y0.copy()
    slow = y0.copy()
    K = np.empty((13, 42 * L))
    S = np.zeros(lk.LANE_SCRATCH_SIZE)
    lk.integrate_fixed_lanes(
        CRTBP_MODEL_ID, lane_params, fast, 0.0, h * n_steps, n_steps, True, False, K, S
    )
    S2 = np.zeros(lk.LANE_SCRATCH_SIZE)
    lk._integrate_stages(CRTBP_MODEL_ID, lane_params, slow, 0.0, h, n_steps, True, False, K, S2)
    return fast, slow


@pytest.fixture(scope="module")
def orbit_states(earth_moon, paper_states):
    """Both paper orbits every 20 minutes over 14 hours (LPF's periselene included)."""
    t = np.arange(0.0, 14 * 3600.0 + 1.0, 1200.0) / earth_moon.units.time_s
    return prop.propagate_nd(earth_moon, paper_states, t).states.reshape(-1, 6)


def _lanes(states: np.ndarray, stm: np.ndarray) -> np.ndarray:
    """(LANES, 6) states and (LANES, 36) STMs, component-major."""
    return np.concatenate([states, stm], axis=1).T.reshape(-1).copy()


@pytest.mark.parametrize("n_steps", [1, 4])
@pytest.mark.parametrize("step_s", [60.0, 3600.0])
def test_column_step_equals_stage_by_stage(earth_moon, orbit_states, n_steps, step_s):
    """States all along both orbits, identity and random STMs, lanes with different mass
    ratios: every component equal bit for bit (NaN where NaN)."""
    L = lk.LANES
    rng = np.random.default_rng(11)
    h = step_s / earth_moon.units.time_s
    for b in range(0, len(orbit_states) - L + 1, L):
        states = orbit_states[b : b + L]
        mus = earth_moon.mass_ratio * (1.0 + 0.01 * rng.standard_normal(L))
        for stm in (np.tile(np.eye(6).ravel(), (L, 1)), rng.standard_normal((L, 36))):
            fast, slow = _both_paths(mus[:, None].copy(), _lanes(states, stm), h, n_steps)
            np.testing.assert_array_equal(fast, slow)


def test_column_step_propagates_a_lane_at_a_primary_like_stage_by_stage(earth_moon, orbit_states):
    """A lane at the Moon's centre (a zero distance: inf and NaN under numpy's error model)
    gives the same non-finite numbers in both paths and leaves the other lanes alone."""
    L = lk.LANES
    states = orbit_states[:L].copy()
    mus = np.full((L, 1), earth_moon.mass_ratio)
    mus[3] = 0.25  # the second primary at x = 0.75, exactly
    states[3, :3] = [0.75, 0.0, 0.0]
    y0 = _lanes(states, np.tile(np.eye(6).ravel(), (L, 1)))
    fast, slow = _both_paths(mus, y0, 1e-3, 1)
    np.testing.assert_array_equal(fast, slow)
    lanes = fast.reshape(42, L)
    assert not np.all(np.isfinite(lanes[:, 3]))
    assert np.all(np.isfinite(np.delete(lanes, 3, axis=1)))
