"""Figures of long arcs: drawn at every j-th epoch when an arc has more than MAX_PLOT_POINTS,
saying so in the title, from statistics computed on every epoch (report/figures.py); the
report's tables of outages and warnings (report/markdown.py)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from liaison_cli.analysis.statistics import rms_over_runs
from liaison_cli.campaign.monte_carlo import (
    run_campaign,
)
from liaison_cli.campaign.result import (
    CampaignWarning,
    MeasurementLoss,
    ObservableAvailability,
)
from liaison_cli.report import figures, markdown
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

BASELINE = Path(__file__).resolve().parents[3] / "scenarios" / "paper" / "baseline.yaml"


@pytest.fixture(scope="module")
def result():
    """6 hours of the baseline, 2 runs: 361 epochs."""
    text = BASELINE.read_text().replace("duration_s: 1209600.0", "duration_s: 21600.0")
    text = text.replace("after_day: 6 ", "after_day: 0.125 ")
    return run_campaign(assemble_campaign(load_scenario_text(text))[0], n_runs=2, seed=1)


def test_the_stride_keeps_at_most_the_limit():
    """A year at 60 s (525,601 epochs) is drawn every 27th epoch: 19,467 points."""
    assert figures.plot_stride(525_601) == 27 and -(-525_601 // 27) <= figures.MAX_PLOT_POINTS
    assert figures.plot_stride(figures.MAX_PLOT_POINTS) == 1
    assert figures.plot_stride(figures.MAX_PLOT_POINTS + 1) == 2
    assert figures._drawn(10, 4).tolist() == [0, 4, 8, 9]  # the last epoch always drawn


def test_a_decimated_figure_draws_the_full_resolution_values_and_says_so(result, monkeypatch):
    """With the limit at 50 points, the 361-epoch RMS figure draws every 8th epoch (46
    points; the last, 360, is one of them), each the RMS over runs computed at that epoch,
    and its title says 'every 8th of 361 epochs drawn'."""
    monkeypatch.setattr(figures, "MAX_PLOT_POINTS", 50)
    fig = figures.plot_rms_error_and_sigma(result)
    assert "every 8th of 361 epochs drawn" in fig.get_suptitle()
    line = fig.axes[0].get_lines()[0]  # LUMIO position RMS error
    drawn = np.arange(0, 361, 8)
    np.testing.assert_array_equal(line.get_xdata(), result.t_s[drawn] / 86400.0)
    full = rms_over_runs(result.errors[..., 0:3])
    np.testing.assert_array_equal(line.get_ydata(), full[drawn])


def test_an_arc_within_the_limit_is_drawn_whole(result):
    fig = figures.plot_rms_error_and_sigma(result)
    assert "drawn" not in fig.get_suptitle()
    assert fig.axes[0].get_lines()[0].get_xdata().size == result.t_s.size


def test_the_report_tables_list_outages_and_warnings(result):
    """The summary's availability and warnings become a table row and a bullet."""
    loss = MeasurementLoss(epochs=90, lost_s=5400.0, intervals=1, spans_s=((7200.0, 12540.0),))
    availability = ObservableAvailability(
        observable="LUMIO-LPF.range",
        cadence_s=60.0,
        scheduled_epochs=360,
        measured_epochs=260,
        occultation=MeasurementLoss(epochs=10, lost_s=600.0, intervals=1, spans_s=((0, 540),)),
        link_closure=loss,
    )
    warning = CampaignWarning(
        spacecraft="LUMIO",
        kind="leaves_region",
        t_s=2.5e6,
        day=2.5e6 / 86400.0,
        distance_m=2.4e8,
        limit_m=2.3e8,
        message="LUMIO leaves the neighbourhood of L2 on day 28.9",
    )
    summary = dataclasses.replace(
        result.summary,
        availability={"LUMIO-LPF.range": availability},
        warnings=(warning,),
    )
    text = "\n".join(markdown._summary_tables(dataclasses.replace(result, summary=summary)))
    assert "| LUMIO-LPF.range | 360 | 260 | 0 | 10 (1 intervals) | 90 (0.06 days) | 1: " in text
    assert "day 0.08-0.15" in text
    assert "- LUMIO leaves the neighbourhood of L2 on day 28.9." in text
