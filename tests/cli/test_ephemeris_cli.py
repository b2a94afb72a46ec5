"""`liaison run`, `linkbudget`, `observability` and `sweep` on an ephemeris scenario (issue 12
item 7), end to end on a short, small version of scenarios/paper/ephemeris.yaml; bad input
exits 2 and writes nothing."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from liaison_cli.cli import app
from liaison_cli.dynamics.fleet import propagate_fleet
from liaison_cli.frames import Frame
from liaison_cli.results import read_campaign
from liaison_cli.scenario import load_scenario
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"
runner = CliRunner()


def short(tmp_path: Path, *, hours: float = 8.0, runs: int = 3, extra: str = "") -> Path:
    text = (PAPER / "ephemeris.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", f"duration_s: {hours * 3600.0}")
    text = text.replace("runs: 100 ", f"runs: {runs} ")
    text = text.replace("after_day: 6 ", f"after_day: {hours / 48.0} ")
    path = tmp_path / "ephemeris_short.yaml"
    path.write_text(text + extra)
    return path


def test_run_filters_the_ephemeris_truth_and_stores_it_in_gcrf(tmp_path):
    path = short(tmp_path)
    out = tmp_path / "r.h5"
    result = runner.invoke(app, ["run", str(path), "-o", str(out), "--no-plots", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["diverged_runs"] == 0
    stored = read_campaign(out)
    assert stored.state_reference.frame is Frame.EARTH_CENTRED_INERTIAL
    # the stored truth is the fleet propagation of the scenario's states (each spacecraft
    # with its own SRP), at the stored epochs
    setup, _ = assemble_campaign(load_scenario(path))
    with h5py.File(out) as f:
        t = f["time/t_s"][...]
        truth = f["truth/states"][...]
    expected = propagate_fleet(setup.truth_dynamics, setup.initial_states_si, t).states
    assert np.allclose(truth, expected, rtol=0, atol=1e-3)
    # a filter that knows the model is not overconfident: NEES below its upper 95 % bound (it
    # starts near 3, not 12: the initial errors are drawn at 500 m and 1 mm/s, the a-priori
    # sigmas are 1 km and 1 cm/s; the 100-run 14-day case is inside, test_ephemeris_paper.py)
    consistency = data["consistency"]
    assert 0.0 < consistency["nees_mean"] < consistency["nees_bounds_95"][1], consistency


def test_linkbudget_and_observability_follow_the_ephemeris_trajectories(tmp_path):
    path = short(tmp_path, hours=12.0)
    result = runner.invoke(app, ["linkbudget", str(path), "--json"])
    assert result.exit_code == 0, result.output
    budget = json.loads(result.stdout)
    assert budget["links"][0]["name"] == "LUMIO-LPF"
    out = tmp_path / "o.h5"
    result = runner.invoke(app, ["observability", str(path), "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    obs = json.loads(result.stdout)
    assert obs["rank"] == 12  # both spacecraft's states observed over half a day
    assert out.exists()


def test_sweep_of_the_filter_model(tmp_path):
    short(tmp_path, hours=6.0, runs=2)
    spec = tmp_path / "s.yaml"
    spec.write_text(
        "name: e\nbase: ephemeris_short.yaml\nmode: zip\nseeds: common\nseed: 1\nruns: 2\n"
        "axes:\n  filter.dynamics: [{}, {solar_radiation_pressure: false}]\n"
        "names: [shared, no-srp]\n"
    )
    result = runner.invoke(
        app, ["sweep", str(spec), "-o", str(tmp_path / "s.h5"), "--workers", "1"]
    )
    assert result.exit_code == 0, result.output
    assert "no-srp" in result.output and "2 case(s) run" in result.output


@pytest.mark.parametrize(
    "old, new, key",
    [
        ("epoch_utc: 2024-04-18T21:00:00", "epoch_utc: 2024-13-18T21:00:00", "epoch_utc"),
        ("bodies: [earth, moon, sun]", "bodies: [earth, moon, venus]", "dynamics.bodies[2]"),
        ("ephemeris: de405 ", "ephemeris: missing.bsp ", "dynamics.ephemeris"),
        ("    mass_kg: 22.0 ", "    # ", "spacecraft[0].mass_kg"),
    ],
)
def test_bad_input_exits_2_naming_the_key_and_writes_nothing(tmp_path, old, new, key):
    text = short(tmp_path).read_text()
    assert old in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(old, new))
    out = tmp_path / "bad.h5"
    result = runner.invoke(app, ["run", str(path), "-o", str(out), "--no-plots"])
    assert result.exit_code == 2, result.output
    assert key in result.output and "bad.yaml" in result.output
    assert not out.exists() and not list(tmp_path.glob("bad*.h5*"))
