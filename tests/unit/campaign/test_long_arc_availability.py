"""Measurements only while the link closes, the outages counted beside occultations and
tracking windows, and no campaign without a single measurement (campaign/monte_carlo.py,
docs/design/long-arcs.md).

Reference of the closure: the free-space path loss grows as ``20 log10(d)`` (Friis), and the
baseline's receivers are sized so that each leg's margin is 3 dB at 89,000 km
(docs/design/link-budget.md), so a leg's margin is ``3 - 20 log10(d / 89,000 km)`` dB.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from liaison_cli.campaign.availability import (
    availability_masks,
    measurement_grid,
)
from liaison_cli.campaign.monte_carlo import (
    prepare_campaign,
    run_campaign,
)
from liaison_cli.errors import InputError
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

BASELINE = Path(__file__).resolve().parents[3] / "scenarios" / "paper" / "baseline.yaml"
DAY = 86400.0
LINK_KEY = "    measurements: [range]\n"


def _setup(days: float, *, link_extra: str = "", after_day: float | None = None):
    text = BASELINE.read_text().replace("duration_s: 1209600.0", f"duration_s: {days * DAY}")
    if link_extra:
        text = text.replace(LINK_KEY, LINK_KEY + link_extra)
    if after_day is not None:
        text = text.replace("after_day: 6 ", f"after_day: {after_day} ")
    return assemble_campaign(load_scenario_text(text))[0]


@cache
def _baseline_inputs():
    setup = _setup(14.0)
    return setup, prepare_campaign(setup, n_runs=2, seed=1)


def test_the_paper_baseline_loses_nothing_to_closure():
    """Over 14 days the distance stays below 86,700 km, where both margins exceed 3 dB: the
    campaign keeps the 19,624 measurements of docs/design/observability.md (arc A), losing
    536 epochs in 13 occultations and none to the link."""
    _, inp = _baseline_inputs()
    (a,) = inp.availability.values()
    assert (a.scheduled_epochs, a.measured_epochs) == (20160, 19624)
    assert (a.occultation.epochs, a.occultation.intervals) == (536, 13)
    assert a.link_closure == type(a.link_closure)()  # nothing lost, no interval
    assert a.tracking_windows.epochs == 0
    assert np.count_nonzero(np.isfinite(inp.y[0])) == 19624


def test_closure_follows_the_free_space_loss_and_its_outages_are_counted():
    """With ``min_margin_db: 3.5`` the link closes only where ``3 - 20 log10(d / 89,000 km) >=
    3.5``, i.e. d <= 84,020 km: the measurements disappear exactly there, and the epochs and
    contiguous intervals lost are those of that distance test (counted independently, by
    itertools.groupby), the occultations unchanged."""
    setup = _setup(14.0, link_extra="    min_margin_db: 3.5\n")
    inp = prepare_campaign(setup, n_runs=2, seed=1)
    t = inp.t_meas
    d = np.linalg.norm(inp.truth[0, 1:, :3] - inp.truth[1, 1:, :3], axis=-1)
    limit = 89_000e3 * 10 ** (-(3.5 - 3.0) / 20)
    away = np.abs(d / limit - 1) > 1e-9  # no epoch sits on the threshold to rounding
    masks = availability_masks(setup, measurement_grid(setup), inp.truth[:, 1:])
    np.testing.assert_array_equal(masks.closes[away, 0], d[away] <= limit)
    (a,) = inp.availability.values()
    base = _baseline_inputs()[1].availability[a.observable]
    assert a.occultation == base.occultation
    lost = masks.line_of_sight[:, 0] & ~masks.closes[:, 0]
    assert a.link_closure.epochs == np.count_nonzero(lost) > 0
    assert a.measured_epochs == base.measured_epochs - a.link_closure.epochs
    runs = [list(g) for key, g in itertools.groupby(range(t.size), key=lambda k: d[k] > limit)]
    far = [g for g in runs if d[g[0]] > limit]
    assert a.link_closure.intervals == len(far) > 0
    assert a.link_closure.spans_s == tuple((t[g[0]], t[g[-1]]) for g in far)
    assert a.link_closure.lost_s == a.link_closure.epochs * 60.0
    # no measurement is simulated where the link does not close
    assert np.all(np.isnan(inp.y[:, ~masks.closes[:, 0], 0]))


def test_a_link_that_never_closes_is_refused_up_front():
    """A 40 dB threshold: no epoch closes; run_campaign raises before any filter runs, and
    says the link closure removed every measurement (occultation the rest)."""
    setup = _setup(0.5, link_extra="    min_margin_db: 40.0\n", after_day=0.25)
    with pytest.raises(InputError, match="no measurement over the arc") as err:
        run_campaign(setup, n_runs=2)
    assert "link not closing" in str(err.value) and "LUMIO-LPF.range" in str(err.value)


def test_a_tracking_window_inside_an_occultation_is_refused_up_front():
    """A window over the first 1000 s, when the Moon hides LPF from LUMIO (the baseline's
    first occultation, 0 to 0.02 days): every epoch is outside the window or occulted."""
    setup = _setup(0.5, link_extra="    tracking_windows_s: [[0.0, 1000.0]]\n", after_day=0.25)
    with pytest.raises(InputError, match="no measurement over the arc") as err:
        prepare_campaign(setup, n_runs=1, seed=1)
    message = str(err.value)
    assert "outside its tracking windows" in message and "occulted" in message


def test_the_summary_carries_the_outages_and_warnings_as_plain_data():
    """run_campaign's summary has the availability of each observable and the (here empty)
    warnings; both survive ``dataclasses.asdict`` + JSON, the results file's summary/json."""
    setup = _setup(0.5, link_extra="    min_margin_db: 3.5\n", after_day=0.25)
    result = run_campaign(setup, n_runs=2, seed=3)
    summary = result.summary
    assert list(summary.availability) == ["LUMIO-LPF.range"]
    assert result.warnings == summary.warnings == ()
    copy = json.loads(json.dumps(dataclasses.asdict(summary)))
    a, b = copy["availability"]["LUMIO-LPF.range"], summary.availability["LUMIO-LPF.range"]
    assert a["measured_epochs"] == b.measured_epochs
    assert a["link_closure"]["epochs"] == b.link_closure.epochs
