"""`liaison validate`: end to end through typer's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from liaison_cli.cli import app

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "tests" / "data" / "scenarios"
BAD = DATA / "bad"

runner = CliRunner()


def test_default_json_gives_lumio_jacobi_of_the_ictable_state():
    """Source: paper Table ICTable, LUMIO row.  That state has C = 3.0681; the paper's text
    ("Simulation setup") says C_j = 3.09, which the table state does not have."""
    result = runner.invoke(app, ["validate", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    lumio = data["spacecraft"]["LUMIO"]
    assert lumio["jacobi"] == pytest.approx(3.0681, abs=1e-4)
    assert lumio["state_rot_nd"] == [1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]
    assert len(data["spacecraft"]["LPF"]["state_rot_nd"]) == 6
    assert data["duration_s"] == 1209600.0
    assert data["system"]["mass_ratio"] == 0.01215


def test_default_tables():
    result = runner.invoke(app, ["validate"])
    assert result.exit_code == 0, result.output
    for text in ("paper-baseline", "LUMIO", "LPF", "Jacobi constant", "3.068093283", "Scenario OK"):
        assert text in result.output


def test_minimal_file():
    """A file of states without links: its states check with --states; without it, validate
    refuses it as `liaison run` does (issue 10: validate accepts exactly what run runs)."""
    result = runner.invoke(app, ["validate", str(DATA / "minimal.yaml"), "--states", "--json"])
    assert result.exit_code == 0, result.output
    assert list(json.loads(result.stdout)["spacecraft"]) == ["probe"]
    as_run = runner.invoke(app, ["validate", str(DATA / "minimal.yaml")])
    assert as_run.exit_code == 2 and "links" in as_run.output
    run = runner.invoke(app, ["run", str(DATA / "minimal.yaml"), "--no-plots"])
    assert run.exit_code == 2 and "links" in run.output


@pytest.mark.parametrize(
    ("name", "key_path", "line"),
    [
        ("misspelt_key.yaml", "spacecraft[1].initial_state.eccentricty", 15),
        ("negative_semi_major_axis.yaml", "spacecraft[1].initial_state.semi_major_axis_m", 14),
        ("string_for_number.yaml", "spacecraft[1].initial_state.inclination_deg", 16),
    ],
)
def test_bad_file_exits_2_with_place_and_key_path(name, key_path, line):
    result = runner.invoke(app, ["validate", str(BAD / name)])
    assert result.exit_code == 2
    # Rich may wrap the line between place and key path; neither contains a space.
    assert f"{BAD / name}:{line}" in result.output and key_path in result.output
    assert "1 problem found" in result.output
    assert "Traceback" not in result.output


def test_missing_file_exits_2(tmp_path):
    result = runner.invoke(app, ["validate", str(tmp_path / "absent.yaml")])
    assert result.exit_code == 2 and "no such file" in result.output
