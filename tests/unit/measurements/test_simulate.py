"""Simulated measurements: per-run seeds, bias, noise statistics, gaps."""

from __future__ import annotations

import numpy as np
import pytest

from liaison_cli.dynamics.propagate import propagate
from liaison_cli.measurements.crosslink import predict_range
from liaison_cli.measurements.simulate import (
    Observable,
    ObservableSpec,
    run_seeds,
    simulate_measurements,
    true_observables,
)


def test_run_noise_is_independent_of_how_many_runs_are_drawn():
    truth = np.zeros((50, 2))
    all_runs = simulate_measurements(truth, 1.0, 0.0, np.ones((50, 2), bool), run_seeds(7, 10))
    three = simulate_measurements(truth, 1.0, 0.0, np.ones((50, 2), bool), run_seeds(7, 10)[4:7])
    np.testing.assert_array_equal(all_runs[4:7], three)
    assert not np.allclose(all_runs[0], all_runs[1])


def test_noise_has_the_requested_sigma_and_the_bias_is_added():
    n = 20_000
    truth = np.full((n, 1), 1e7)
    y = simulate_measurements(
        truth, 2.98, np.array([[10.0], [-5.0]]), np.ones((n, 1), bool), run_seeds(1, 2)
    )
    residual = y - truth
    # sample mean within 5 sigma / sqrt(n), sample std within 5 sqrt(1 / (2 n))
    np.testing.assert_allclose(residual.mean(axis=(1, 2)), [10.0, -5.0], atol=5 * 2.98 / np.sqrt(n))
    np.testing.assert_allclose(residual.std(axis=(1, 2)), 2.98, rtol=5 * np.sqrt(0.5 / n))


def test_unavailable_epochs_are_nan():
    truth = np.ones((4, 1))
    avail = np.array([[True], [False], [True], [False]])
    y = simulate_measurements(truth, 1.0, 0.0, avail, run_seeds(0, 3))
    assert np.isnan(y[:, [1, 3]]).all() and np.isfinite(y[:, [0, 2]]).all()


def test_negative_sigma_is_refused():
    with pytest.raises(ValueError, match="sigma"):
        simulate_measurements(np.ones((2, 1)), -1.0, 0.0, np.ones((2, 1), bool), run_seeds(0, 1))


def test_true_observables_of_the_paper_orbits(earth_moon, paper_states):
    units = earth_moon.units
    t = np.arange(0.0, 3 * 3600.0 + 1, 60.0)
    states = propagate(earth_moon, units.state_to_si(paper_states), t).states
    specs = [
        ObservableSpec(initiator=0, transponder=1, observable=Observable.RANGE),
        ObservableSpec(initiator=0, transponder=1, observable=Observable.RANGE_RATE),
        ObservableSpec(initiator=0, transponder=1, observable=Observable.RANGE, light_time=True),
    ]
    obs = true_observables(specs, states, frame_rate_rad_s=1.0 / units.time_s)
    np.testing.assert_array_equal(obs[:, 0], predict_range(states[0], states[1]).value)
    # light time changes the two-way range by ~ rho v / c: metres, not kilometres
    assert 0.0 < np.abs(obs[:, 2] - obs[:, 0]).max() < 1e3
