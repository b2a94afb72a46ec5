"""The paper's Figure HFMres (scenarios/paper/ephemeris.yaml: DE405, SRP, time-derived
ranging, 100 runs, 14 days; about 30 s) against the paper's statements (section "Results"):
"the LUMIO estimation errors are lower than 500 m 1 sigma for position and 2 mm/s for
velocity ... for LPF, 1 sigma uncertainties are less than 100 m for position and 1 cm/s
velocity. This would meet the OD requirements of 1 km position and 1 cm/s velocity". And
the filter without SRP (issue 12 item 5): inconsistent without state-noise compensation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from liaison_cli.campaign.monte_carlo import run_campaign
from liaison_cli.scenario import load_scenario, load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper" / "ephemeris.yaml"


@pytest.mark.slow
def test_hfmres_meets_the_papers_bounds_and_is_consistent():
    setup, _ = assemble_campaign(load_scenario(PAPER))
    result = run_campaign(setup)
    s = result.summary
    assert s.diverged_runs == 0
    # truth and filter share the model: NEES after day 6 inside its 95 % bounds (11.46)
    assert s.consistency.nees_inside, (s.consistency.nees_mean, s.consistency.nees_bounds)
    assert s.consistency.nis_inside
    lumio, lpf = s.spacecraft["LUMIO"], s.spacecraft["LPF"]
    # the requirement on LUMIO over the whole arc (287 m, 1.68 mm/s)
    assert lumio.meets_requirement
    assert lumio.position_rms_m < 1000.0 and lumio.velocity_rms_m_s < 0.01
    # the paper's 1-sigma bounds, once converged (after day 6: 45 m, 0.37 mm/s; 13 m,
    # 1.8 mm/s). Over the whole arc our statistic includes the first days' transient
    # (docs/paper-reproduction.md, Figure HFMres item 2).
    assert lumio.position_sigma_rms_after_m < 500.0
    assert lumio.velocity_sigma_rms_after_m_s < 2e-3
    assert lpf.position_sigma_rms_after_m < 100.0
    assert lpf.velocity_sigma_rms_after_m_s < 1e-2
    # per epoch, from day 3 on, LUMIO's RMS 1 sigma stays below the paper's bounds too
    days = result.t_s / 86400.0
    sig = np.sqrt(np.mean(result.sigmas**2, axis=0))  # (epochs, n) RMS over runs per axis
    pos = np.sqrt(np.sum(sig[:, 0:3] ** 2, axis=1))
    vel = np.sqrt(np.sum(sig[:, 3:6] ** 2, axis=1))
    assert pos[days >= 3.0].max() < 500.0 and vel[days >= 3.0].max() < 2e-3


@pytest.mark.slow
def test_filter_without_srp_is_inconsistent_unless_compensated():
    text = PAPER.read_text().replace(
        "  process_noise: {form: paper, sigma_m_s2: 0.0}",
        "  process_noise: {form: paper, sigma_m_s2: 0.0}\n"
        "  dynamics: {solar_radiation_pressure: false}",
    )
    text = text.replace("runs: 100 ", "runs: 30 ")
    setup, _ = assemble_campaign(load_scenario_text(text))
    neglected = run_campaign(setup).summary
    # SRP (~9e-8 m/s^2) neglected with Q = 0: kilometres on LUMIO, NEES far outside (1.9e9)
    assert neglected.consistency.nees_mean > 1e3 * neglected.consistency.nees_bounds[1]
    assert neglected.spacecraft["LUMIO"].position_rms_after_m > 1000.0
    text = text.replace("sigma_m_s2: 0.0}\n  dynamics", "sigma_m_s2: 1.0e-5}\n  dynamics")
    setup, _ = assemble_campaign(load_scenario_text(text))
    compensated = run_campaign(setup).summary
    # generous SNC (1e-5 m/s^2) covers the error: NEES below its upper bound (2.2)
    assert compensated.consistency.nees_mean < compensated.consistency.nees_bounds[1]


@pytest.mark.slow
def test_pn_ranging_is_consistent_across_the_shadow_edges():
    """ephemeris_pn.yaml (3 m ranging, LPF converged to 0.06 mm/s 1-sigma) crosses the Moon's
    shadow 18 times in 14 days. With the truth's steps ending on the shadow's edges
    (dynamics/shadow_regions.py) and four filter steps per 60 s the filter is consistent
    (100 runs: NEES 11.72 after day 6, bounds 11.06-12.98); before, the truth's dense output
    across the edges gave NEES 159 and LPF's velocity error 1.7 times its 1-sigma, and one
    filter step per 60 s gives 41.5 (docs/design/ephemeris.md, "Shadow edges"). 40 runs here:
    NEES 11.95 (bounds 10.53-13.56), LPF 0.0592 mm/s against 0.0592."""
    text = PAPER.with_name("ephemeris_pn.yaml").read_text().replace("runs: 100 ", "runs: 40 ")
    setup, _ = assemble_campaign(load_scenario_text(text))
    s = run_campaign(setup).summary
    assert s.diverged_runs == 0
    assert s.consistency.nees_inside, (s.consistency.nees_mean, s.consistency.nees_bounds)
    assert s.consistency.nis_inside
    lpf = s.spacecraft["LPF"]
    # the converged velocity error is its 1-sigma (0.0591 and 0.0592 mm/s with 100 runs)
    assert lpf.velocity_rms_after_m_s < 1.1 * lpf.velocity_sigma_rms_after_m_s
