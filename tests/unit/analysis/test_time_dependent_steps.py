"""Step transitions of a time-dependent model (the ephemeris): from 6-hour segments of one
propagation, ``Phi(t_k, t_{k-1}) = Phi(t_k, s) Phi(t_{k-1}, s)^-1`` (analysis/arc.py), against
the direct method, one propagation per interval from its own start time and state."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from liaison_cli.analysis.arc import _time_dependent_steps, step_transitions_along
from liaison_cli.dynamics.fleet import propagate_fleet
from liaison_cli.scenario import load_scenario
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[3] / "scenarios" / "paper" / "ephemeris.yaml"


def test_segmented_step_transitions_match_one_propagation_per_interval():
    setup, _ = assemble_campaign(load_scenario(PAPER))
    dynamics = setup.truth_dynamics
    t = np.arange(0.0, 4 * 3600.0 + 1.0, 60.0)  # 4 h, 240 intervals
    x = propagate_fleet(dynamics, setup.initial_states_si, t).states
    steps = step_transitions_along(dynamics, x, t)  # one 6-h segment
    two = _time_dependent_steps(dynamics, x, t, 1e-13, segment_s=7200.0)[0]  # two segments
    direct = _time_dependent_steps(dynamics, x, t, 1e-13, segment_s=1.0)[0]  # one per interval
    # canonical units, so that position and velocity entries weigh alike
    L, T = dynamics.units.length_m, dynamics.units.time_s
    S = np.diag([1 / L] * 3 + [T / L] * 3)
    scale = np.abs(S @ direct @ np.linalg.inv(S)).max(axis=(-1, -2))
    for candidate in (steps, two):
        err = np.abs(S @ (candidate - direct) @ np.linalg.inv(S)).max(axis=(-1, -2)) / scale
        print(f"largest relative difference: LUMIO {err[0].max():.1e}, LPF {err[1].max():.1e}")
        assert err.max() < 1e-8  # measured ~3e-12 (LUMIO), ~4e-11 (LPF); 1.4e-9 over 2 days
    # and the first step maps a small perturbation as a linear map should (1 m, 1 mm/s)
    one = propagate_fleet(dynamics, x[:, 0] + np.array([1.0, 0, 0, 0, 1e-3, 0]), t[:2]).states
    dx = one[:, -1] - x[:, 1]
    predicted = steps[:, 0] @ np.array([1.0, 0, 0, 0, 1e-3, 0])
    # atol: the float64 spacing of positions 4e8 m from the Earth is 6e-8 m
    assert np.allclose(dx, predicted, rtol=1e-6, atol=2e-7)
