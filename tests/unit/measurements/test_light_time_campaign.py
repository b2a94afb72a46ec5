"""`liaison run` with ``light_time: true``: the simulator's truth is the light-time range and
the filter models it too, so the filter stays consistent."""

from __future__ import annotations

from pathlib import Path

import pytest

from liaison_cli.campaign.monte_carlo import (
    run_campaign,
)
from liaison_cli.estimation import batch_filter
from liaison_cli.scenario import load_scenario
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[3] / "scenarios" / "paper"


def _light_time_baseline(tmp_path: Path) -> Path:
    """The paper baseline over 2 days (statistics after day 1) with a light-time link."""
    text = (PAPER / "baseline.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", "duration_s: 172800.0")
    text = text.replace("after_day: 6 ", "after_day: 1 ")
    marker = "    cadence_s: 60.0"
    assert marker in text
    text = text.replace(marker, "    light_time: true\n" + marker, 1)
    path = tmp_path / "light_time.yaml"
    path.write_text(text)
    return path


def test_light_time_scenario_reaches_the_filter_as_the_light_time_kernel(tmp_path):
    setup, _ = assemble_campaign(load_scenario(_light_time_baseline(tmp_path)))
    (obs,) = setup.observables
    assert obs.spec.light_time and obs.spec.code == batch_filter.OBS_RANGE_LIGHT_TIME


@pytest.mark.slow
def test_light_time_campaign_is_consistent(tmp_path):
    """100 runs, 2 days, the paper's initial errors: no run diverges and the run-averaged NEES
    (12 states) and NIS after day 1 lie inside their two-sided 95 % chi-square bounds
    (analysis/statistics.py). The filter's model and the truth share the one light-time
    kernel. (A filter that ignored the light time would meet range errors of up to 380 m, 130
    times the 2.9 m noise: NIS about 117 over 14 days, docs/design/measurements.md.)"""
    setup, _ = assemble_campaign(load_scenario(_light_time_baseline(tmp_path)))
    result = run_campaign(setup, n_runs=100, seed=20221213)
    s = result.summary
    assert s.diverged_runs == 0
    c = s.consistency
    lo, hi = c.nees_bounds
    assert lo <= c.nees_mean <= hi and c.nees_inside, (c.nees_mean, c.nees_bounds)
    assert c.nis_inside, (c.nis_mean, c.nis_bounds)
