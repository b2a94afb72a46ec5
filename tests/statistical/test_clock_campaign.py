"""Clock offset and drift in a campaign from a scenario file: estimated, the filter stays
consistent and recovers the clock; considered, its reported covariance matches the scatter of
its errors; neglected, a real drift makes it inconsistent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from liaison_cli.campaign.monte_carlo import (
    run_campaign,
)
from liaison_cli.scenario import load_scenario
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"
C = 299_792_458.0
OFFSET_SIGMA_S, DRIFT_SIGMA = 1e-7, 1e-12  # BiasSectionSettings defaults (30 m, 0.3 mm/s)


def _campaign(
    tmp_path,
    *,
    strategy,
    realisation,
    clock="{offset_s: 0.0, drift_s_per_s: 0.0}",
    errors_from_prior=True,
    seed=17,
):
    """The baseline over 2 days with a clock on its link; the initial errors drawn from the
    filter's own prior (1 km, 1 cm/s per axis) or the paper's 500 m, 1 mm/s."""
    text = (PAPER / "baseline.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", "duration_s: 172800.0")
    text = text.replace("after_day: 6 ", "after_day: 1 ")
    marker = "    sigma: {noise_distance: worst_case}"
    assert marker in text
    text = text.replace(marker, f"    clock: {clock}\n{marker}", 1)
    bias = "  strategy: neglected               # no bias in the measurements of the baseline"
    assert bias in text
    text = text.replace(
        bias,
        f"  strategy: neglected\n  clock_strategy: {strategy}\n  clock_realisation: {realisation}",
    )
    if errors_from_prior:
        text = text.replace(
            "{position_m: 500.0, velocity_m_s: 0.001}", "{position_m: 1000.0, velocity_m_s: 0.01}"
        )
    path = tmp_path / f"clock_{strategy}.yaml"
    path.write_text(text)
    setup, _ = assemble_campaign(load_scenario(path))
    return run_campaign(setup, n_runs=100, seed=seed)


@pytest.mark.slow
def test_estimated_clock_is_consistent_and_recovered(tmp_path):
    """Clock drawn per run from the filter's prior (30 m, 0.3 mm/s range-equivalent), the
    paper's initial errors: NEES (14 states) and NIS after day 1 inside their 95 % bounds
    (analysis/statistics.py), and the RMS clock errors at the end within 20 % of the RMS sigma
    (100 runs scatter by ~7 %). (With initial errors as large as the a-priori 1 km, 1 cm/s
    the EKF's NEES runs about 30 % high with or without a clock: linearisation in the first
    hours, which Q = 0 never forgets; measured 16.6 against 12 for the baseline.)"""
    result = _campaign(
        tmp_path, strategy="estimated", realisation="gaussian", errors_from_prior=False
    )
    s = result.summary
    assert s.diverged_runs == 0
    assert result.state_names[12:] == ("LUMIO-LPF.clock_offset", "LUMIO-LPF.clock_drift")
    assert s.consistency.nees_inside, (s.consistency.nees_mean, s.consistency.nees_bounds)
    assert s.consistency.nis_inside, (s.consistency.nis_mean, s.consistency.nis_bounds)
    # the realised clocks have the prior's spread
    assert np.std(result.true_parameters[:, 0]) == pytest.approx(C * OFFSET_SIGMA_S, rel=0.25)
    assert np.std(result.true_parameters[:, 1]) == pytest.approx(C * DRIFT_SIGMA, rel=0.25)
    for i in (12, 13):
        rms_err = np.sqrt(np.mean(result.errors[:, -1, i] ** 2))
        rms_sig = np.sqrt(np.mean(result.sigmas[:, -1, i] ** 2))
        assert rms_err == pytest.approx(rms_sig, rel=0.2)
    # in two days the drift is barely separable from the orbits (its sigma ends at 0.28 of
    # the a-priori 0.30 mm/s); over the 14 days of scenarios/clock/clock_sweep.yaml its RMS
    # error falls to 7e-6 m/s


@pytest.mark.slow
def test_considered_clock_covariance_matches_error_scatter(tmp_path):
    """Considered (not estimated) clock drawn from its a-priori distribution: the 3-D RMS
    position error of each spacecraft at the end within 20 % of the reported RMS sigma (as the
    considered-bias test, tests/statistical/test_consider_scatter.py)."""
    result = _campaign(tmp_path, strategy="considered", realisation="gaussian")
    assert result.summary.diverged_runs == 0
    assert len(result.state_names) == 12
    assert result.parameter_strategies == ("considered", "considered")
    for s in range(2):
        err = result.errors[:, -1, 6 * s : 6 * s + 3]
        sig = result.sigmas[:, -1, 6 * s : 6 * s + 3]
        rms_err = np.sqrt(np.mean(np.sum(err**2, axis=1)))
        rms_sig = np.sqrt(np.mean(np.sum(sig**2, axis=1)))
        assert rms_err == pytest.approx(rms_sig, rel=0.2)


@pytest.mark.slow
def test_neglected_clock_drift_breaks_consistency(tmp_path):
    """A real 1e-12 s/s drift (0.3 mm/s, 52 m of range after 2 days) the filter ignores: the
    NEES after day 1 lies far above its upper 95 % bound (12 states)."""
    result = _campaign(
        tmp_path,
        strategy="neglected",
        realisation="fixed",
        clock="{offset_s: 0.0, drift_s_per_s: 1.0e-12}",
    )
    s = result.summary.consistency
    assert result.state_names == result.state_names[:12]
    upper = stats.chi2.ppf(0.975, 12 * result.n_runs) / result.n_runs
    assert s.nees_bounds[1] == pytest.approx(upper, rel=0.05)
    assert s.nees_mean > 3.0 * upper
