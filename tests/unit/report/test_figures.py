"""Report figures (report/figures.py): one function per figure, drawn from a results file read
back, with units on the axes, days on the time axis and the laptop-sized canvas."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from liaison_cli import __version__
from liaison_cli.campaign.monte_carlo import (
    run_campaign,
)
from liaison_cli.report import figures
from liaison_cli.results import read_campaign, write_campaign
from liaison_cli.scenario import load_scenario
from liaison_cli.scenario.assemble import assemble_campaign, campaign_parameters

REPO = Path(__file__).resolve().parents[3]


def short_scenario(tmp_path: Path, name: str, hours: float = 6.0, runs: int = 3) -> Path:
    text = (REPO / "scenarios" / "paper" / f"{name}.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", f"duration_s: {hours * 3600.0}")
    text = text.replace("runs: 100 ", f"runs: {runs} ").replace(
        "after_day: 6 ", f"after_day: {hours / 48.0} "
    )
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def estimated(tmp_path_factory):
    """A 6-hour, 3-run campaign estimating the 10 m range bias, read back from its file."""
    tmp = tmp_path_factory.mktemp("figures")
    scenario = load_scenario(short_scenario(tmp, "bias_estimated"))
    setup, store_every_s = assemble_campaign(scenario)
    path = write_campaign(
        tmp / "r.h5",
        run_campaign(setup),
        scenario_text=scenario.source_text,
        resolved_parameters=campaign_parameters(scenario, setup),
        software_version=__version__,
        store_every_s=store_every_s,
    )
    return read_campaign(path).result


def pixels(fig) -> tuple[int, int]:
    """Width and height of the figure drawn at the report's resolution, pixels."""
    fig.set_dpi(figures.DPI)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_width_height()


def labels(fig) -> list[str]:
    return [ax.get_ylabel() for ax in fig.axes] + [ax.get_xlabel() for ax in fig.axes]


def test_every_figure_is_laptop_sized_with_units_and_days(estimated):
    made = {
        "trajectories": figures.plot_trajectories(estimated, moon_x_m=3.8e8),
        "error": figures.plot_estimation_error(estimated, "LUMIO"),
        "rms": figures.plot_rms_error_and_sigma(estimated),
        "bias": figures.plot_bias_estimation(estimated),
        "compare": figures.plot_case_comparison({"a": estimated, "b": estimated}, title="t"),
        "consistency": figures.plot_consistency(estimated),
        "efficiency": figures.plot_filter_efficiency(estimated),
    }
    for name, fig in made.items():
        assert pixels(fig) == (1320, 720), name
        text = " ".join(labels(fig))
        assert "[" in text and "]" in text, name  # every quantity axis names its unit
        if name != "trajectories":
            assert "time [days]" in text, name


def test_errors_spanning_decades_are_on_log_axes(estimated):
    for fig in (
        figures.plot_estimation_error(estimated, "LPF"),
        figures.plot_rms_error_and_sigma(estimated),
        figures.plot_filter_efficiency(estimated),
    ):
        assert {ax.get_yscale() for ax in fig.axes} == {"log"}


def test_one_run_figure_has_a_panel_per_state(estimated):
    fig = figures.plot_estimation_error(estimated, "LPF", run=1)
    assert len(fig.axes) == 6
    assert [ax.get_ylabel() for ax in fig.axes] == [  # a CRTBP result: rotating components
        "rotating x [m]",
        "rotating x [mm/s]",
        "rotating y [m]",
        "rotating y [mm/s]",
        "rotating z [m]",
        "rotating z [mm/s]",
    ]
    assert "run 1" in fig.get_suptitle()
    assert "components: Earth-Moon rotating frame" in fig.get_suptitle()


def test_bias_figure_needs_an_estimated_bias(estimated):
    assert figures.estimated_parameters(estimated) == (12,)
    no_bias = type(estimated).__new__(type(estimated))
    for field in estimated.__dataclass_fields__:
        object.__setattr__(no_bias, field, getattr(estimated, field))
    object.__setattr__(no_bias, "state_names", estimated.state_names[:12])
    with pytest.raises(ValueError, match="estimated no bias"):
        figures.plot_bias_estimation(no_bias)


def test_observation_effectiveness_takes_the_observability_layout():
    t = np.linspace(0.0, 86400.0, 50)
    inst = np.full((2, 50), 1e-3)
    cum = 1.0 - np.exp(-t / 3e4)[None, :].repeat(2, axis=0)
    fig = figures.plot_observation_effectiveness(t, inst, cum, ("A", "B"))
    assert pixels(fig) == (1320, 720) and len(fig.axes) == 2
    assert fig.axes[1].get_xlabel() == "time [days]"
