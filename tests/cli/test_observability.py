"""`liaison observability` end to end on a 2-day cut of the paper baseline; the filter
efficiency `liaison run` gains."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import pytest
from typer.testing import CliRunner

from liaison_cli.cli import app
from liaison_cli.results import read_campaign, read_observability

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
runner = CliRunner()


def short(tmp_path: Path, *, days: float = 2.0, runs: int = 3, extra: str = "") -> Path:
    text = (PAPER / "baseline.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", f"duration_s: {days * 86400.0}")
    text = text.replace("runs: 100 ", f"runs: {runs} ").replace("after_day: 6 ", "after_day: 1 ")
    path = tmp_path / "baseline_short.yaml"
    path.write_text(text + extra)
    return path


def _observability(*args: str) -> dict:
    result = runner.invoke(app, ["observability", *args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_json_has_the_documented_keys_and_the_file_its_units(tmp_path):
    out = tmp_path / "obs.h5"
    data = _observability(str(short(tmp_path)), "--window", "12h", "-o", str(out))
    assert data["normalisation"] == "nondimensional"
    assert len(data["singular_values"]) == 12 and len(data["ranking"]) == 12
    assert data["singular_values"] == sorted(data["singular_values"], reverse=True)
    assert data["condition_number"] == pytest.approx(
        data["singular_values"][0] / data["singular_values"][-1], rel=1e-12
    )
    assert data["unobservability_index"] == pytest.approx(1 / data["singular_values"][-1])
    names = {f"{sc}.{c}" for sc in ("LUMIO", "LPF") for c in ("x", "y", "z", "vx", "vy", "vz")}
    assert set(data["ranking"]) == names
    assert data["local"]["window_s"] == 43200.0
    assert [w["day"] for w in data["tracking"]["windows"]] == [0, 1]
    assert all(w["stop_s"] - w["start_s"] == 14400.0 for w in data["tracking"]["windows"])
    missing = []
    with h5py.File(out, "r") as f:
        f.visititems(
            lambda name, obj: (
                missing.append(name)
                if isinstance(obj, h5py.Dataset) and not obj.attrs.get("units")
                else None
            )
        )
        assert f["observability/normalisation"].asstr()[()] == "nondimensional"
        assert f["observability/crlb/position_bound_m"].attrs["units"] == "m"
        assert f["observability/gramian/singular_values"].attrs["units"] == "1"
    assert missing == []
    stored = read_observability(out)
    assert list(stored.ranking) == data["ranking"]
    assert stored.condition_number == pytest.approx(data["condition_number"], rel=1e-12)


def test_options_override_the_scenario_section(tmp_path):
    extra = "observability: {normalisation: si, tracking_budget_s: 7200.0, window_s: 86400.0}\n"
    path = short(tmp_path, extra=extra)
    out = str(tmp_path / "o.h5")
    from_file = _observability(str(path), "-o", out)
    assert from_file["normalisation"] == "si"
    assert from_file["tracking"]["budget_s"] == 7200.0
    overridden = _observability(
        str(path), "-o", out, "--normalisation", "a_priori", "--tracking-budget", "none"
    )
    assert overridden["normalisation"] == "a_priori" and overridden["tracking"] is None
    assert overridden["ranking"] != from_file["ranking"]  # the units change the ranking


def test_group_is_added_to_a_run_file_which_stays_readable(tmp_path):
    path = short(tmp_path)
    out = tmp_path / "run.h5"
    result = runner.invoke(app, ["run", str(path), "-o", str(out), "--no-plots", "--json"])
    assert result.exit_code == 0, result.output
    _observability(str(path), "-o", str(out))
    _observability(str(path), "-o", str(out), "--window", "1d")  # replaced, not duplicated
    stored = read_campaign(out)
    assert stored.result.n_runs == 3
    assert read_observability(out).datasets["local/window_s"] == 86400.0


def test_tables_show_the_svd_and_the_recommended_windows(tmp_path):
    result = runner.invoke(
        app, ["observability", str(short(tmp_path)), "-o", str(tmp_path / "o.h5")]
    )
    assert result.exit_code == 0, result.output
    for text in ("singular value", "condition number", "Recommended tracking windows", "CRLB"):
        assert text in result.stdout


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--window", "1x"),
        ("--window", "0h"),
        ("--window", "5d"),  # longer than the 2-day scenario
        ("--normalisation", "metric"),
        ("--tracking-budget", "25h"),
        ("--tracking-budget", "lots"),
    ],
)
def test_bad_option_values_exit_2(tmp_path, option, value):
    out = tmp_path / "o.h5"
    result = runner.invoke(
        app, ["observability", str(short(tmp_path)), option, value, "-o", str(out)]
    )
    assert result.exit_code == 2, result.output
    assert option in result.output
    assert not out.exists()


def test_bad_section_value_exits_2_with_its_key_path(tmp_path):
    path = short(tmp_path, extra="observability: {normalisation: nondimensionl}\n")
    result = runner.invoke(app, ["observability", str(path), "-o", str(tmp_path / "o.h5")])
    assert result.exit_code == 2
    assert "observability.normalisation" in result.output
    assert "did you mean 'nondimensional'?" in result.output


def test_run_json_and_footer_report_the_filter_efficiency(tmp_path):
    path = short(tmp_path)
    result = runner.invoke(app, ["run", str(path), "-o", str(tmp_path / "r.h5"), "--no-plots"])
    assert result.exit_code == 0, result.output
    assert "filter efficiency after day 1" in result.stdout
    result = runner.invoke(
        app, ["run", str(path), "-o", str(tmp_path / "r.h5"), "--no-plots", "--json"]
    )
    data = json.loads(result.stdout)
    assert data["crlb_prior"] == "monte_carlo"
    for name in ("LUMIO", "LPF"):
        e = data["filter_efficiency"][name]
        assert 0.2 < e["position"] < 5 and 0.2 < e["velocity"] < 5
        assert e["position_crlb_after_m"] > 0 and e["position_standard_error"] > 0


def test_a_results_file_of_another_scenario_is_refused_unless_forced(tmp_path):
    """Issue 10: `-o FILE` silently replaced the observability/ group of a file holding a
    campaign of another scenario, and `liaison report` drew one next to the other."""
    run_file = tmp_path / "run.h5"
    first = short(tmp_path)
    result = runner.invoke(app, ["run", str(first), "-o", str(run_file), "--no-plots"])
    assert result.exit_code == 0, result.output
    other = tmp_path / "other.yaml"
    other.write_text(first.read_text().replace("cadence_s: 60.0 ", "cadence_s: 120.0 "))
    before = run_file.read_bytes()
    refused = runner.invoke(app, ["observability", str(other), "-o", str(run_file)])
    assert refused.exit_code == 2 and "--force" in refused.output, refused.output
    assert run_file.read_bytes() == before  # nothing was written
    forced = runner.invoke(app, ["observability", str(other), "-o", str(run_file), "--force"])
    assert forced.exit_code == 0, forced.output
    assert read_observability(run_file).state_names  # the group is there now


def test_the_default_window_fits_a_short_arc(tmp_path):
    """The scenario's default 1-day window on a 6-hour arc is the whole arc, not an error."""
    path = short(tmp_path, days=0.25)
    path.write_text(path.read_text().replace("after_day: 1 ", "after_day: 0.1 "))
    data = _observability(str(path), "-o", str(tmp_path / "o.h5"))
    assert data["local"]["window_s"] == 21600.0
