"""Cr as a model parameter of the filter (issue 12 item 5): the paper's HFMres case
(scenarios/paper/ephemeris.yaml, 14 days, 20 runs) filtered by a model whose Cr is 30 % too
high (``filter.dynamics.reflectivity_scale: 1.3``; LUMIO 1.404 instead of 1.08, LPF 2.34
instead of 1.8), with Cr neglected, estimated and considered (a-priori 1-sigma 0.4, so the
error is 0.8 sigma on LUMIO and 1.35 sigma on LPF).

The criteria are the filter's own: NEES against its chi-square 95 % bounds (the campaign
summary's, analysis/statistics.py) and errors against the filter's sigmas; no expected number
is taken from a previous run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from liaison_cli.campaign.monte_carlo import run_campaign
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper" / "ephemeris.yaml"
WRONG_CR = "reflectivity_scale: 1.3"


def _campaign(dynamics: str):
    text = PAPER.read_text().replace("runs: 100 ", "runs: 20 ")
    text = text.replace(
        "  process_noise: {form: paper, sigma_m_s2: 0.0}",
        "  process_noise: {form: paper, sigma_m_s2: 0.0}\n  dynamics: " + dynamics,
    )
    setup, _ = assemble_campaign(load_scenario_text(text))
    return run_campaign(setup)


@pytest.fixture(scope="module")
def results():
    return {
        "neglected": _campaign("{" + WRONG_CR + "}"),
        "estimated": _campaign(
            "{" + WRONG_CR + ", reflectivity_strategy: estimated, sigma_reflectivity: 0.4}"
        ),
        "considered": _campaign(
            "{" + WRONG_CR + ", reflectivity_strategy: considered, sigma_reflectivity: 0.4}"
        ),
    }


@pytest.mark.slow
def test_a_neglected_cr_error_breaks_the_filter(results):
    """The filter propagates with a Cr 30 % off and knows nothing of it: LUMIO's error after
    day 6 far beyond its sigma (kilometres: the 1 km requirement fails), NEES far outside."""
    s = results["neglected"].summary
    lumio = s.spacecraft["LUMIO"]
    assert lumio.position_rms_after_m > 10 * lumio.position_sigma_rms_after_m
    assert lumio.position_rms_after_m > 1000.0
    assert s.consistency.nees_mean > 100 * s.consistency.nees_bounds[1]


@pytest.mark.slow
def test_an_estimated_cr_is_recovered_and_the_filter_is_consistent(results):
    """Cr in the state (14 states): each spacecraft's Cr error at day 14 within 3 of its
    sigmas in every run, its sigma shrunk to under a tenth of the a priori (observable
    through 14 days of SRP), the NEES after day 6 inside its bounds, LUMIO within 1 km."""
    r = results["estimated"]
    names = list(r.state_names)
    assert r.errors.shape[2] == 14 and r.state_units[names.index("LPF.reflectivity")] == "1"
    for name in ("LUMIO.reflectivity", "LPF.reflectivity"):
        i = names.index(name)
        error, sigma = r.errors[:, -1, i], r.sigmas[:, -1, i]
        assert np.all(np.abs(error) < 3 * sigma), (name, error, sigma)
        assert np.all(sigma < 0.04), (name, sigma)  # a priori 0.4
        assert np.allclose(r.sigmas[:, 0, i], 0.4)
    s = r.summary
    assert s.consistency.nees_dof == 14 and s.consistency.nees_inside, s.consistency
    assert s.spacecraft["LUMIO"].meets_requirement
    assert s.diverged_runs == 0


@pytest.mark.slow
def test_a_considered_cr_is_covered_by_the_covariance(results):
    """Schmidt-Kalman: Cr not estimated but its a-priori variance carried, so the covariance
    covers the Cr error (NEES of the 12 estimated states inside its bounds, LUMIO's error
    within its sigma), at the price of sigmas larger than the estimated case's."""
    considered, estimated = results["considered"].summary, results["estimated"].summary
    assert results["considered"].errors.shape[2] == 12
    assert considered.consistency.nees_dof == 12 and considered.consistency.nees_inside
    for sc in ("LUMIO", "LPF"):
        c = considered.spacecraft[sc]
        assert c.position_rms_after_m < 1.5 * c.position_sigma_rms_after_m
        assert c.position_sigma_rms_after_m > estimated.spacecraft[sc].position_sigma_rms_after_m
