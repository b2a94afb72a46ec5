"""`liaison run` end to end on short versions of the paper scenarios (hours, a few runs)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from liaison_cli.cli import app
from liaison_cli.results import read_campaign

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
runner = CliRunner()


def short(
    tmp_path: Path, name: str = "baseline", *, hours: float = 6.0, runs: int = 4, extra: str = ""
) -> Path:
    """The paper scenario `name` cut to `hours` and `runs` (same file otherwise)."""
    text = (PAPER / f"{name}.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", f"duration_s: {hours * 3600.0}")
    text = text.replace("runs: 100 ", f"runs: {runs} ")
    text = text.replace("after_day: 6 ", f"after_day: {hours / 48.0} ")
    path = tmp_path / f"{name}_short.yaml"
    path.write_text(text + extra)
    return path


def _run(*args: str) -> dict:
    result = runner.invoke(app, ["run", *args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_run_json_has_the_documented_keys_and_writes_units_on_every_dataset(tmp_path):
    out = tmp_path / "r.h5"
    data = _run(str(short(tmp_path)), "-o", str(out), "--no-plots")
    keys = {
        "position_rms_m",
        "velocity_rms_m_s",
        "position_sigma_rms_m",
        "velocity_sigma_rms_m_s",
        "position_rms_after_m",
        "velocity_rms_after_m_s",
        "position_sigma_rms_after_m",
        "velocity_sigma_rms_after_m_s",
    }
    assert data["runs"] == 4 and data["seed"] == 20221213 and data["diverged_runs"] == 0
    assert keys <= set(data["spacecraft"]["LUMIO"]) and keys <= set(data["mean"])
    assert data["elapsed_s"] > 0
    missing = []
    with h5py.File(out, "r") as f:  # plain h5py, no liaison
        f.visititems(
            lambda name, obj: (
                missing.append(name)
                if isinstance(obj, h5py.Dataset) and not obj.attrs.get("units")
                else None
            )
        )
        assert f["scenario/text"][()].decode().startswith("# The founding paper's baseline")
    assert missing == []


def test_seed_and_runs_options_override_the_scenario(tmp_path):
    data = _run(
        str(short(tmp_path)),
        "--runs",
        "2",
        "--seed",
        "7",
        "-o",
        str(tmp_path / "r.h5"),
        "--no-plots",
    )
    assert data["runs"] == 2 and data["seed"] == 7


def test_same_seed_same_numbers_whatever_the_chunking(tmp_path):
    """Run i's noise and initial error come from its own seed: 3 runs alone equal the first 3
    of 5, and the chunk size of the filter kernel does not matter."""
    from liaison_cli.campaign.monte_carlo import (
        run_campaign,
    )
    from liaison_cli.scenario import load_scenario
    from liaison_cli.scenario.assemble import assemble_campaign

    setup, _ = assemble_campaign(load_scenario(short(tmp_path, hours=2.0)))
    five = run_campaign(setup, n_runs=5, seed=3, chunk_runs=2)
    three = run_campaign(setup, n_runs=3, seed=3, chunk_runs=3)
    np.testing.assert_array_equal(five.errors[:3], three.errors)
    np.testing.assert_array_equal(five.residuals[:3], three.residuals)


def test_results_file_reads_back(tmp_path):
    out = tmp_path / "r.h5"
    data = _run(str(short(tmp_path, "bias_estimated")), "-o", str(out), "--no-plots")
    stored = read_campaign(out)
    assert stored.result.n_runs == 4
    assert stored.result.state_names[-1] == "LUMIO-LPF.range.bias"
    assert stored.result.summary.mean.position_rms_m == pytest.approx(
        data["mean"]["position_rms_m"], rel=1e-12
    )


def test_plots_are_written_next_to_the_results(tmp_path):
    out = tmp_path / "r.h5"
    result = runner.invoke(app, ["run", str(short(tmp_path, hours=2.0)), "-o", str(out)])
    assert result.exit_code == 0, result.output
    pngs = sorted((tmp_path / "r_plots").glob("*.png"))
    assert [p.stem for p in pngs] == ["rms_error_sigma", "trajectories"]
    assert all(p.stat().st_size > 10_000 for p in pngs)
    assert "requirement" in result.stdout and "NEES" in result.stdout


def test_clock_parameters_reach_the_results_file(tmp_path):
    """A link clock the filter estimates: two more states, and the realised clock with its
    units and strategy in the file (plain h5py)."""
    path = short(tmp_path, hours=2.0)
    text = path.read_text()
    marker = "    sigma: {noise_distance: worst_case}"
    text = text.replace(marker, "    clock: {offset_s: 1.0e-7, drift_s_per_s: 1.0e-12}\n" + marker)
    text = text.replace(
        "  strategy: neglected ", "  clock_strategy: estimated\n  strategy: neglected "
    )
    path.write_text(text)
    out = tmp_path / "r.h5"
    data = _run(str(path), "-o", str(out), "--no-plots")
    assert data["diverged_runs"] == 0
    stored = read_campaign(out).result
    assert stored.state_names[-2:] == ("LUMIO-LPF.clock_offset", "LUMIO-LPF.clock_drift")
    assert stored.state_units[-2:] == ("m", "m/s")
    with h5py.File(out, "r") as f:
        names = [n.decode() for n in f["measurements/parameter_names"][()]]
        assert names == ["LUMIO-LPF.clock_offset", "LUMIO-LPF.clock_drift"]
        true = f["measurements/true_parameters"]
        assert true.attrs["units"] == "see measurements/parameter_units (m, m/s)"
        c = 299_792_458.0
        np.testing.assert_allclose(true[()], [[c * 1e-7, c * 1e-12]] * 4, rtol=1e-15)


@pytest.mark.parametrize(
    "key_path",
    [
        "bias.strategy",
        "monte_carlo.runs",
        "filter.process_noise.sigma_m_s2",
        "bias.clock_strategy",
        "bias.sigma_clock_drift_s_per_s",
    ],
)
def test_bad_campaign_values_exit_2_with_their_key_path(tmp_path, key_path):
    path = short(tmp_path)
    text = path.read_text()
    bad = {
        "bias.strategy": ("strategy: neglected", "strategy: neglectd"),
        "monte_carlo.runs": ("runs: 4 ", "runs: -3 "),
        "filter.process_noise.sigma_m_s2": ("sigma_m_s2: 0.0", "sigma_m_s2: lots"),
        "bias.clock_strategy": (
            "strategy: neglected ",
            "clock_strategy: kalman\n  strategy: neglected ",
        ),
        "bias.sigma_clock_drift_s_per_s": (
            "strategy: neglected ",
            "sigma_clock_drift_s_per_s: -1.0\n  strategy: neglected ",
        ),
    }[key_path]
    path.write_text(text.replace(*bad))
    result = runner.invoke(app, ["run", str(path), "-o", str(tmp_path / "r.h5")])
    assert result.exit_code == 2
    assert key_path in result.output
    assert not (tmp_path / "r.h5").exists()


def test_divergence_is_flagged_and_the_campaign_goes_on(tmp_path):
    """A 10,000 km range bias the filter neglects: every run diverges at its first measurement,
    the campaign still finishes and reports them."""
    path = short(tmp_path, "bias_neglected", hours=1.0)
    path.write_text(path.read_text().replace("bias: {range_m: 10.0}", "bias: {range_m: 1.0e7}"))
    out = tmp_path / "r.h5"
    result = runner.invoke(app, ["run", str(path), "-o", str(out), "--no-plots", "--json"])
    # issue 10: a campaign whose every run diverged used to exit 0; now 1, results written
    assert result.exit_code == 1, result.output
    assert json.loads(result.stdout)["diverged_runs"] == 4
    assert "4 of 4 runs diverged" in result.output and out.is_file()


def test_killed_run_leaves_no_partial_results_file(tmp_path):
    """SIGINT during the campaign's filter stage (200 runs of 14 days take well over a second
    there): no file under the output name and no temporary left.

    The signal is sent once the run reports its filter stage on stderr, not after a fixed
    sleep: on a loaded machine, or with the numba kernels still compiling (a fresh editable
    install), a fixed 3 s could land before the campaign or inside a compilation that does
    not return for a minute."""
    out = tmp_path / "killed.h5"
    path = short(tmp_path, hours=14 * 24.0, runs=200)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "liaison_cli", "run", str(path), "-o", str(out), "--no-plots"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        # a shell's background job (`pytest &`, nohup) ignores SIGINT, and the child would
        # inherit that: the run would finish and exit 0
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    seen = []
    try:
        deadline = time.monotonic() + 600.0
        for line in proc.stderr:  # one line per stage off a terminal
            seen.append(line)
            if ": filter" in line or time.monotonic() > deadline:
                break
        assert any(": filter" in line for line in seen), "".join(seen)
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode != 0
    assert list(tmp_path.glob("killed*")) == []


@pytest.mark.slow
def test_a_long_arc_warns_when_lumio_leaves_the_halo_and_counts_the_link_outage(tmp_path):
    """Issue 10: on a 90-day arc LUMIO leaves the halo (1.9 million km from the Earth) and the
    margin falls to -23.7 dB while every measurement was still taken, without a word. Now the
    link measures only while it closes, the lost epochs are counted, and the escape is warned
    about with its day (campaign/regions.py gives the rule)."""
    path = short(tmp_path, hours=40 * 24.0, runs=2)
    path.write_text(path.read_text().replace("after_day: 20.0 ", "after_day: 6 "))
    out = tmp_path / "long.h5"
    result = runner.invoke(app, ["run", str(path), "-o", str(out), "--no-plots", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    (warning,) = [w for w in data["warnings"] if w["spacecraft"] == "LUMIO"]
    assert warning["kind"] == "leaves_region" and 20.0 < warning["day"] < 40.0
    assert "warning: LUMIO leaves" in result.stderr
    availability = data["availability"]["LUMIO-LPF.range"]
    lost = availability["lost"]
    assert lost["link_closure"]["epochs"] > 0 and lost["occultation"]["epochs"] > 0
    total = availability["measured_epochs"] + sum(loss["epochs"] for loss in lost.values())
    assert total == availability["scheduled_epochs"] == 40 * 1440


@pytest.mark.slow
def test_a_year_of_the_baseline_completes_with_a_results_file_and_a_report(tmp_path):
    """Issue 10: a 365-day baseline crashed after 24 s with `LinAlgError: Singular matrix` in
    the Cramér-Rao bound and wrote nothing. (The acceptance's 25 runs: docs/design/long-arcs.md
    gives their time and memory; 2 runs here keep CI short.)"""
    path = short(tmp_path, hours=365 * 24.0, runs=2)
    path.write_text(path.read_text().replace("after_day: 182.5 ", "after_day: 6 "))
    out = tmp_path / "year.h5"
    result = runner.invoke(app, ["run", str(path), "-o", str(out), "--no-plots", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["diverged_runs"] == 0 and "Traceback" not in result.output
    assert {w["spacecraft"] for w in data["warnings"]} == {"LUMIO", "LPF"}  # escape, impact
    report = runner.invoke(app, ["report", str(out)])
    assert report.exit_code == 0, report.output
    assert (tmp_path / "year_report" / "report.md").is_file()
