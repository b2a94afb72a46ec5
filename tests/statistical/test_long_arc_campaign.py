"""The 90-day baseline (issue 10): LUMIO leaves its halo after about 26 days and the link
stops closing. Measured only while it closes, the 25-run campaign is consistent while it
measures (NEES inside its 95 % bounds from day 6 to the outage) and its noise is the budget
of the measurements it takes; measured whatever the margin (``min_margin_db: null``, the
former behaviour, down to -23.7 dB with a 64 m noise sigma), it is not consistent: NEES 17
against 10-14. docs/design/long-arcs.md gives the numbers.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from liaison_cli.analysis.statistics import chi2_mean_bounds
from liaison_cli.campaign.monte_carlo import (
    run_campaign,
)
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

BASELINE = Path(__file__).resolve().parents[2] / "scenarios" / "paper" / "baseline.yaml"
DAY = 86400.0

pytestmark = pytest.mark.slow


@cache
def _campaign(days: float, min_margin: str | None = None, runs: int = 25):
    text = BASELINE.read_text().replace("duration_s: 1209600.0", f"duration_s: {days * DAY}")
    text = text.replace("runs: 100 ", f"runs: {runs} ")
    if min_margin is not None:
        marker = "    measurements: [range]\n"
        text = text.replace(marker, marker + f"    min_margin_db: {min_margin}\n")
    return run_campaign(assemble_campaign(load_scenario_text(text))[0])


def _distance(result) -> np.ndarray:
    truth = result.truth_states[:, 1:, :3]
    return np.linalg.norm(truth[0] - truth[1], axis=-1)


def test_measured_only_while_the_link_closes_the_long_arc_is_consistent_while_it_measures():
    """With the default threshold (0 dB): no measurement after day 26.1, one closure outage
    to the end of the arc, LUMIO's escape warned on day 29.6; the run-averaged NEES from day 6
    to the outage inside the 95 % bounds of 25 runs.

    The noise is the budget at the largest distance at which the link closes (worst_case
    noise distance over the measurements taken, 125,697 km), not at the 1.92 million km of
    the escape: PN ranging's sigma is ``c / (..) sqrt(N0 / P_rc)`` with ``P_rc`` falling as
    ``1 / d^2``, so it is the 14-day baseline's sigma times the ratio of the two distances."""
    result = _campaign(90.0)
    (a,) = result.summary.availability.values()
    assert a.link_closure.intervals == 1
    start, stop = a.link_closure.spans_s[0]
    assert start / DAY == pytest.approx(26.09, abs=0.01) and stop == result.measurement_t_s[-1]
    assert np.all(np.isnan(result.residuals[:, result.measurement_t_s >= start]))
    leaves = [w for w in result.warnings if w.kind == "leaves_region"]
    assert [(w.spacecraft, round(w.day, 1)) for w in leaves] == [("LUMIO", 29.6)]
    # consistent while measured (every run's NEES is defined there, whatever its status)
    window = (result.t_s >= 6 * DAY) & (result.t_s < start)
    nees = np.mean(result.nees[:, window], axis=0)
    low, high = chi2_mean_bounds(12, result.n_runs)
    assert low <= np.mean(nees) <= high
    # the noise of the measurements taken
    closes = np.isfinite(result.measurement_sigma[:, 0])
    assert np.all(np.isnan(result.residuals[:, ~closes]))
    short = _campaign(14.0, runs=2)
    d90, d14 = _distance(result)[closes].max(), _distance(short).max()
    assert d90 == pytest.approx(125_697e3, rel=1e-4)
    np.testing.assert_allclose(
        result.measurement_sigma[closes, 0], short.measurement_sigma[0, 0] * d90 / d14, rtol=1e-9
    )


def test_measured_whatever_the_margin_the_long_arc_is_not_consistent():
    """``min_margin_db: null`` measures through margins of -23.7 dB (noise sigma 64 m, the
    budget at 1.92 million km) on an orbit that has left its region: NEES after day 6 above
    its bound."""
    result = _campaign(90.0, "null")
    (a,) = result.summary.availability.values()
    assert a.link_closure.epochs == 0
    assert np.max(_distance(result)) == pytest.approx(1.919e9, rel=1e-3)
    assert np.nanmax(result.measurement_sigma) > 60.0
    c = result.summary.consistency
    assert c.nees_mean > c.nees_bounds[1]
