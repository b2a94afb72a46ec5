"""One CLI (issue 10, item 8 and the exit codes of item 6): one missing-file style, flags
without a value placeholder, exit codes in --help, `run --json` naming what it wrote,
`validate` on a sweep file, outputs checked before the work, bugs reported as bugs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from liaison_cli.cli import app, console

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
runner = CliRunner()

COMMANDS = (
    "run", "sweep", "report", "observability", "validate", "linkbudget", "halo", "estimate",
    "export", "propagate",
)  # fmt: skip


def short(tmp_path: Path, *, hours: float = 3.0, runs: int = 2) -> Path:
    text = (PAPER / "baseline.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", f"duration_s: {hours * 3600.0}")
    text = text.replace("runs: 100 ", f"runs: {runs} ").replace(
        "after_day: 6 ", f"after_day: {hours / 48.0} "
    )
    path = tmp_path / "short.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("command", "suffix"),
    [("run", ".yaml"), ("sweep", ".yaml"), ("observability", ".yaml"), ("validate", ".yaml"),
     ("linkbudget", ".yaml"), ("report", ".h5"), ("export", ".h5"), ("propagate", ".yaml")],
)  # fmt: skip
def test_a_missing_file_is_one_error_line_in_every_command(tmp_path, command, suffix):
    """typer's `exists=True` printed a boxed usage error for some commands, the project's
    `error:` line for others."""
    missing = tmp_path / f"absent{suffix}"
    result = runner.invoke(app, [command, str(missing)])
    assert result.exit_code == 2, result.output
    assert "error:" in result.output and str(missing) in result.output
    assert "╭" not in result.output and "Traceback" not in result.output


@pytest.mark.parametrize("command", COMMANDS)
def test_flags_show_no_value_placeholder_in_help(command):
    result = runner.invoke(app, [command, "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    assert "<bool>" not in result.output


def test_root_help_documents_the_exit_codes():
    result = runner.invoke(app, ["--help"], env={"COLUMNS": "200"})
    text = " ".join(result.output.split())
    for code in ("0 success", "1 the command ran", "2 bad input", "3 an internal error", "130"):
        assert code in text


def test_readme_lists_every_command_with_an_example():
    readme = (REPO / "README.md").read_text()
    registered = {c.name or c.callback.__name__ for c in app.registered_commands}
    assert registered == set(COMMANDS)
    for command in COMMANDS:
        assert f"| `liaison {command}" in readme, command
        assert re.search(rf"^liaison {command} ", readme, re.MULTILINE), command


def test_run_json_names_the_scenario_and_the_files_written(tmp_path):
    out = tmp_path / "r.h5"
    result = runner.invoke(app, ["run", str(short(tmp_path)), "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["scenario"] == "paper-baseline"
    assert data["output"] == {"results": str(out), "figures": str(tmp_path / "r_plots")}
    assert out.is_file() and (tmp_path / "r_plots").is_dir()


def test_progress_goes_to_stderr_one_line_per_stage(tmp_path):
    """Off a terminal: lines on stderr, none on stdout, which holds only the JSON."""
    result = runner.invoke(
        app, ["run", str(short(tmp_path)), "-o", str(tmp_path / "r.h5"), "--json", "--no-plots"]
    )
    assert result.exit_code == 0, result.output
    json.loads(result.stdout)  # nothing but the document
    assert "[liaison] campaign 'paper-baseline': 2 runs" in result.stderr
    # the file is written as the runs come; its completion is the campaign's last stage
    assert f"[liaison] campaign 'paper-baseline': writing {tmp_path / 'r.h5'}" in result.stderr


def test_validate_recognises_a_sweep_file_and_checks_its_cases():
    """It listed 10 'unknown key' errors instead."""
    result = runner.invoke(app, ["validate", str(PAPER / "bias_sweep.yaml")])
    assert result.exit_code == 0, result.output
    assert "Sweep OK" in result.output and "3 case(s)" in result.output


def test_validate_reports_the_campaign_size():
    result = runner.invoke(app, ["validate", "--json"])
    assert result.exit_code == 0
    campaign = json.loads(result.stdout)["campaign"]
    assert campaign["runs"] == 100 and campaign["epochs"] == 20160  # 14 days every 60 s


@pytest.mark.parametrize("where", ["missing", "a directory", "a scenario file"])
def test_a_bad_output_fails_before_the_campaign_runs(tmp_path, monkeypatch, where):
    """A read-only or missing --output directory was a traceback after the whole campaign."""

    def campaign_must_not_run(*args, **kwargs):
        raise AssertionError("the campaign ran before the output was checked")

    monkeypatch.setattr("liaison_cli.cli.run.run_campaign", campaign_must_not_run)
    scenario = short(tmp_path)
    output = {
        "missing": tmp_path / "no" / "such" / "dir" / "r.h5",
        "a directory": tmp_path,
        "a scenario file": scenario,
    }[where]
    result = runner.invoke(app, ["run", str(scenario), "-o", str(output)])
    assert result.exit_code == 2, result.output
    assert "error:" in result.output and "Traceback" not in result.output
    assert scenario.read_text().startswith("#")  # the scenario file is untouched


def test_an_unexpected_exception_is_reported_as_a_bug_with_exit_3(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr("liaison_cli.cli.validate.resolved_parameters", broken)
    result = runner.invoke(app, ["validate"])
    assert result.exit_code == console.EXIT_BUG == 3
    assert "Traceback" in result.output and "internal error in liaison" in result.output
    assert "please report it" in result.output
