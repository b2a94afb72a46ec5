"""The consider filter's reported covariance against the Monte Carlo scatter of its errors when
the bias is real (issue 4: the test that catches the paper's misprinted consider equation)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from liaison_cli.campaign.monte_carlo import (
    run_campaign,
)
from liaison_cli.scenario import load_scenario
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"


@pytest.mark.slow
def test_considered_bias_covariance_matches_error_scatter(tmp_path):
    """Bias drawn per run from N(0, (10 m)^2), the considered a-priori value and sigma, and the
    initial error from the filter's P0: with 200 runs the sample RMS of each position error scatters
    by about 1/sqrt(2 x 200) = 5 % around the filter's sigma; we allow 20 % (4 sigma) on the
    3-D RMS of each spacecraft at the end of a 2-day arc."""
    text = (PAPER / "bias_considered.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", "duration_s: 172800.0")
    text = text.replace("after_day: 6 ", "after_day: 1 ")  # within the 2-day arc
    text = text.replace("bias: {range_m: 10.0}", "bias: {range_m: 0.0}")
    text = text.replace("  sigma_range_m: 10.0", "  sigma_range_m: 10.0\n  realisation: gaussian")
    # initial errors drawn from the filter's own a-priori covariance (1 km, 1 cm/s per axis)
    text = text.replace(
        "{position_m: 500.0, velocity_m_s: 0.001}", "{position_m: 1000.0, velocity_m_s: 0.01}"
    )
    path = tmp_path / "considered.yaml"
    path.write_text(text)
    setup, _ = assemble_campaign(load_scenario(path))
    result = run_campaign(setup, n_runs=200, seed=5)
    assert result.summary.diverged_runs == 0
    for s in range(2):
        err = result.errors[:, -1, 6 * s : 6 * s + 3]
        sig = result.sigmas[:, -1, 6 * s : 6 * s + 3]
        rms_err = np.sqrt(np.mean(np.sum(err**2, axis=1)))
        rms_sig = np.sqrt(np.mean(np.sum(sig**2, axis=1)))
        assert rms_err == pytest.approx(rms_sig, rel=0.2)
    # the realised biases have the considered spread
    assert np.std(result.true_bias[:, 0]) == pytest.approx(10.0, rel=0.2)
