"""`liaison report` end to end: a results file in, PNGs and report.md out, exit codes."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from liaison_cli.cli import app

REPO = Path(__file__).resolve().parents[2]
runner = CliRunner()


def test_report_writes_figures_and_markdown_next_to_the_file(tmp_path):
    text = (REPO / "scenarios" / "paper" / "baseline.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", "duration_s: 7200.0")
    text = text.replace("runs: 100 ", "runs: 2 ").replace("after_day: 6 ", "after_day: 0.04 ")
    (tmp_path / "s.yaml").write_text(text)
    run = runner.invoke(
        app, ["run", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "r.h5"), "--no-plots"]
    )
    assert run.exit_code == 0, run.output
    result = runner.invoke(app, ["report", str(tmp_path / "r.h5")])
    assert result.exit_code == 0, result.output
    out = tmp_path / "r_report"
    assert (out / "report.md").is_file()
    assert sorted(p.name for p in out.glob("*.png")) == [
        "consistency.png",
        "estimation_error_LPF.png",
        "estimation_error_LUMIO.png",
        "filter_efficiency.png",
        "rms_error_sigma.png",
        "trajectories.png",
    ]
    assert "6 figures" in result.stdout and "not drawn: Bias estimation error" in result.stdout
    other = runner.invoke(app, ["report", str(tmp_path / "r.h5"), "-o", str(tmp_path / "x")])
    assert other.exit_code == 0 and (tmp_path / "x" / "report.md").is_file()


def test_report_of_a_file_that_is_not_results_exits_2(tmp_path):
    """A file that is not a results file is bad input (exit 2), one error line."""
    bad = tmp_path / "x.h5"
    bad.write_bytes(b"not hdf5")
    result = runner.invoke(app, ["report", str(bad)])
    assert result.exit_code == 2 and "not an HDF5 file" in result.output
    assert "Traceback" not in result.output


def test_an_output_that_cannot_be_a_directory_fails_before_drawing(tmp_path, monkeypatch):
    """A read-only or impossible --output was a traceback after every figure was drawn."""

    def must_not_draw(*args, **kwargs):
        raise AssertionError("the report was drawn before its directory was checked")

    monkeypatch.setattr("liaison_cli.report.markdown.write_report", must_not_draw)
    results = tmp_path / "r.h5"
    results.write_bytes(b"")  # never opened: the output is refused first
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for output in (a_file, a_file / "sub"):
        result = runner.invoke(app, ["report", str(results), "-o", str(output)])
        assert result.exit_code == 2 and "error:" in result.output, result.output
        assert "Traceback" not in result.output
