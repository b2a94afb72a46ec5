"""`liaison halo` end to end with typer's CliRunner."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from liaison_cli.cli import app

runner = CliRunner()


def test_json_output_for_l2_south_at_jacobi_309():
    result = runner.invoke(
        app, ["halo", "--point", "L2", "--family", "south", "--jacobi", "3.09", "--json"]
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert len(data["state_rot_nd"]) == 6 and len(data["state_rot_si"]) == 6
    assert data["jacobi"] == pytest.approx(3.09, abs=1e-12)
    assert data["period_days"] == pytest.approx(14.16, abs=0.01)
    assert data["periodicity_error_nd"] <= 1e-8
    assert data["stability_index"] > 1.0
    assert data["state_rot_nd"][2] < 0.0
    assert (data["point"], data["family"]) == ("L2", "south")


@pytest.mark.parametrize("amplitude", ["30000km", "3e7m", "3.0e7 m"])
def test_table_output_with_amplitude_target_with_its_unit(amplitude):
    result = runner.invoke(
        app, ["halo", "--point", "L1", "--family", "north", "--z-amplitude", amplitude]
    )
    assert result.exit_code == 0, result.output
    for text in (
        "L1 north halo",
        "Jacobi constant",
        "stability index",
        "periodicity error",
        "days",
    ):
        assert text in result.stdout
    assert "30000000.000" in result.stdout


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--point", "L3", "--family", "south", "--jacobi", "3.09"], "--point"),
        (["--point", "L2", "--family", "east", "--jacobi", "3.09"], "--family"),
        (["--point", "L2", "--family", "south"], "--jacobi"),
        (
            ["--point", "L2", "--family", "south", "--jacobi", "3.09", "--z-amplitude", "1e7m"],
            "--z-amplitude",
        ),
        (["--point", "L2", "--family", "south", "--z-amplitude", "-1km"], "--z-amplitude"),
        (["--point", "L2", "--family", "south", "--z-amplitude", "58e6"], "--z-amplitude"),
        # issue 10: nan and inf were a traceback (the YAML path refused them cleanly)
        (["--point", "L2", "--family", "south", "--jacobi", "nan"], "--jacobi"),
        (["--point", "L2", "--family", "south", "--jacobi", "inf"], "--jacobi"),
        (["--point", "L2", "--family", "south", "--jacobi", "-inf"], "--jacobi"),
        (["--point", "L2", "--family", "south", "--z-amplitude", "infkm"], "--z-amplitude"),
    ],
)
def test_bad_values_exit_with_usage_code_2(args, option):
    result = runner.invoke(app, ["halo", *args])
    assert result.exit_code == 2
    assert option in result.output and "Traceback" not in result.output


def test_unreachable_jacobi_constant_exits_with_code_2_and_the_range():
    result = runner.invoke(app, ["halo", "--point", "L2", "--family", "south", "--jacobi", "3.3"])
    assert result.exit_code == 2  # a target out of the family's range is bad input
    assert "3.152" in result.output and "Traceback" not in result.output
