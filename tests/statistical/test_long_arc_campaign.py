"""The 90-day baseline (issue 10): LUMIO leaves its halo after about 26 days and the link
stops closing. Measured only while it closes, the 25-run campaign is consistent (NEES inside
its 95 % bounds); measured whatever the margin (``min_margin_db: null``, the former
behaviour, down to -23.7 dB with a 64 m noise sigma), it is not: NEES 17 against 10-14.
docs/design/long-arcs.md gives the numbers.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from liaison_cli.campaign.monte_carlo import run_campaign
from liaison_cli.campaign.result import STATUS_OK
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

BASELINE = Path(__file__).resolve().parents[2] / "scenarios" / "paper" / "baseline.yaml"
DAY = 86400.0

pytestmark = pytest.mark.slow


@cache
def _ninety_days(min_margin: str | None):
    text = BASELINE.read_text().replace("duration_s: 1209600.0", f"duration_s: {90 * DAY}")
    text = text.replace("runs: 100 ", "runs: 25 ")
    if min_margin is not None:
        marker = "    measurements: [range]\n"
        text = text.replace(marker, marker + f"    min_margin_db: {min_margin}\n")
    return run_campaign(assemble_campaign(load_scenario_text(text))[0])


def test_measured_only_while_the_link_closes_the_long_arc_is_consistent():
    """With the default threshold (0 dB): no measurement after day 26.1, one closure outage
    to the end of the arc, LUMIO's escape warned on day 29.6, and the NEES of the runs that
    did not fail inside its 95 % bounds after day 6. (3 of the 25 runs stop where their
    covariance, after 37 days without a measurement, fails the kernel's NEES Cholesky: a
    numerically semi-definite P, not a divergence; docs/design/long-arcs.md, "What the filter
    kernel still needs". With that change all 25 give 13.19 against 10.16-13.99.)"""
    result = _ninety_days(None)
    (a,) = result.summary.availability.values()
    assert a.link_closure.intervals == 1
    start, stop = a.link_closure.spans_s[0]
    assert start / DAY == pytest.approx(26.09, abs=0.01) and stop == result.measurement_t_s[-1]
    assert np.all(np.isnan(result.residuals[:, result.measurement_t_s > start]))
    leaves = [w for w in result.warnings if w.kind == "leaves_region"]
    assert [(w.spacecraft, round(w.day, 1)) for w in leaves] == [("LUMIO", 29.6)]
    c = result.summary.consistency
    assert np.sum(result.status == STATUS_OK) >= 20
    assert c.nees_bounds[0] <= c.nees_mean <= c.nees_bounds[1]


def test_measured_whatever_the_margin_the_long_arc_is_not_consistent():
    """``min_margin_db: null`` measures through margins of -23.7 dB (noise sigma 64 m at 1.9
    million km) on an orbit that has left its region: NEES after day 6 above its bound."""
    result = _ninety_days("null")
    (a,) = result.summary.availability.values()
    assert a.link_closure.epochs == 0
    assert np.nanmax(result.measurement_sigma) > 60.0
    c = result.summary.consistency
    assert c.nees_mean > c.nees_bounds[1]
