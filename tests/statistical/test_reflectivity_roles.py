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

from liaison_cli.campaign.inputs import prepare_campaign
from liaison_cli.campaign.monte_carlo import CrlbPrior, campaign_crlb, run_campaign
from liaison_cli.report import figures
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper" / "ephemeris.yaml"
WRONG_CR = "reflectivity_scale: 1.3"


ESTIMATED = "{" + WRONG_CR + ", reflectivity_strategy: estimated, sigma_reflectivity: 0.4}"


def _text(dynamics: str) -> str:
    text = PAPER.read_text().replace("runs: 100 ", "runs: 20 ")
    return text.replace(
        "  process_noise: {form: paper, sigma_m_s2: 0.0}",
        "  process_noise: {form: paper, sigma_m_s2: 0.0}\n  dynamics: " + dynamics,
    )


def _campaign(dynamics: str):
    setup, _ = assemble_campaign(load_scenario_text(_text(dynamics)))
    return run_campaign(setup)


@pytest.fixture(scope="module")
def results():
    return {
        "neglected": _campaign("{" + WRONG_CR + "}"),
        "estimated": _campaign(ESTIMATED),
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


@pytest.mark.slow
def test_the_report_draws_an_estimated_cr_as_a_dimensionless_parameter(results):
    """The parameter figure (paper Figure "biasest"'s layout) of the estimated case: one column
    per Cr, titled as parameters, their true values, no unit brackets for a unit of 1."""
    fig = figures.plot_bias_estimation(results["estimated"])
    assert "parameter estimation error" in fig._suptitle.get_text()
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles == [
        "LUMIO.reflectivity: true value 1.08 (mean over runs)",
        "LPF.reflectivity: true value 1.8 (mean over runs)",
    ]
    assert all("[1]" not in ax.get_ylabel() for ax in fig.axes)


@pytest.mark.slow
def test_the_bound_carries_the_cr_column(results):
    """The posterior Cramér-Rao bound of the estimated case couples each Cr to its spacecraft
    through the STM's Cr column (analysis/crlb.py ``parameter_spacecraft``). Started from the
    filter's own prior it is the covariance of a filter linearised along the truth, so at day
    14 each Cr's bound equals the EKF's mean sigma to 2 % (measured 0.1 % and 0.4 %; without
    the column it would stay at the a-priori 0.4). The campaign's bound (the Monte Carlo's
    tighter state prior) is below the filter's sigma and above half of it."""
    setup, _ = assemble_campaign(load_scenario_text(_text(ESTIMATED)))
    bound = campaign_crlb(setup, prepare_campaign(setup, n_runs=1, seed=1), prior=CrlbPrior.FILTER)
    r = results["estimated"]
    names = list(r.state_names)
    for name in ("LUMIO.reflectivity", "LPF.reflectivity"):
        i = names.index(name)
        sigma = np.mean(r.sigmas[:, -1, i])
        own = bound.sigmas[-1, bound.state_names.index(name)]
        campaign = r.crlb_sigmas[-1, i]
        print(f"{name}: bound {own:.4g} (filter prior), {campaign:.4g}; sigma {sigma:.4g}")
        assert own == pytest.approx(sigma, rel=0.02)
        assert 0.5 * sigma < campaign <= 1.02 * sigma


def test_liaison_estimate_starts_an_estimated_cr_at_the_models_value(monkeypatch):
    """``liaison estimate`` (campaign/estimate.py) builds its own a-priori estimate: an
    estimated Cr starts at the filter model's Cr (1.3 x the truth's), as a campaign's does,
    and its error is taken against the scenario's true Cr (the filter call intercepted)."""
    from liaison_cli.campaign import estimate
    from liaison_cli.estimation import batch_filter

    setup, _ = assemble_campaign(load_scenario_text(_text(ESTIMATED)))
    seen = {}

    def intercept(model, problem, outputs, **kwargs):
        seen.update(x0=problem.x0.copy(), true=problem.true_parameters.copy())
        seen.update(index=problem.dynamic_estimated_index.copy())
        raise _Stop

    monkeypatch.setattr(batch_filter, "run_filter", intercept)
    data = estimate.TrackingData(
        t_s=np.array([60.0]), observable=np.array([0]), value=np.array([1e8]), sigma=np.array([1.0])
    )
    with pytest.raises(_Stop):
        estimate.estimate(setup, data)
    campaign = prepare_campaign(setup, n_runs=1, seed=1)
    np.testing.assert_array_equal(seen["x0"][0, 12:], campaign.x0[0, 12:])
    np.testing.assert_allclose(seen["x0"][0, 12:], [1.3 * 1.08, 1.3 * 1.8], rtol=1e-15)
    np.testing.assert_array_equal(seen["true"], [[1.08, 1.8]])
    assert seen["index"].tolist() == [12, 13]


class _Stop(Exception):
    pass


def test_liaison_observability_bounds_the_cr_with_its_column():
    """``liaison observability``'s Cramér-Rao bound (campaign/observability.py) couples each Cr
    through its column like the campaign's (2 days, the same prior): equal to 1e-6 (the study
    linearises along a truth propagated with its cumulative STMs, the campaign along one
    without, which differ at ~1e-7 of the bound; without the column it stays at 0.4)."""
    from liaison_cli.campaign.observability import study_observability

    text = _text(ESTIMATED).replace("duration_s: 1209600.0", "duration_s: 172800.0")
    text = text.replace("after_day: 6 ", "after_day: 1 ")
    setup, _ = assemble_campaign(load_scenario_text(text))
    study = study_observability(setup)
    bound = campaign_crlb(setup, prepare_campaign(setup, n_runs=1, seed=1), prior=CrlbPrior.FILTER)
    for name in ("LUMIO.reflectivity", "LPF.reflectivity"):
        got = study.crlb.sigmas[-1, study.crlb.state_names.index(name)]
        assert got < 0.9 * 0.4  # the column reduces it from the prior within 2 days
        assert got == pytest.approx(bound.sigmas[-1, bound.state_names.index(name)], rel=1e-6)
