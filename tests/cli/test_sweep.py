"""`liaison sweep` end to end: JSON, tables, failed cases, single cases, resume after an
interruption (Ctrl-C in the process, and a killed process) with the same file content."""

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

from liaison_cli.campaign import sweep as campaign_sweep
from liaison_cli.cli import app
from liaison_cli.errors import PropagationError
from liaison_cli.results import read_campaign
from liaison_cli.results.sweep_file import case_group, parts_directory, read_sweep

REPO = Path(__file__).resolve().parents[2]
BASE = REPO / "scenarios" / "paper" / "baseline.yaml"
runner = CliRunner()

#: What differs between two runs of the same sweep: the writing time and the wall times.
#: "created", and HDF5's dimension-scale bookkeeping: object references, file addresses that
#: depend on the order of writing (tests/unit/results/test_netcdf_view.py checks the dimensions).
VOLATILE_ATTRIBUTES = {"created", "DIMENSION_LIST", "REFERENCE_LIST"}
VOLATILE_DATASETS = ("run/elapsed_s",)


def sweep_file(tmp_path: Path, *, hours: float = 1.0, runs: int = 2, extra: str = "") -> Path:
    """Three cases of the paper baseline cut to `hours`: range with two cadences, range-rate."""
    path = tmp_path / "sweep.yaml"
    path.write_text(
        f"name: tiny\nbase: {BASE}\nseed: 11\nruns: {runs}\nmode: zip\n"
        f"set: {{duration_s: {hours * 3600.0}, output.after_day: {hours / 48.0}, "
        "output.store_every_s: 600.0}\n"
        "axes:\n"
        "  links[0].measurements: [[range], [range], [range_rate]]\n"
        "  links[0].cadence_s: [60, 120, 60]\n"
        "names: [range-60s, range-120s, range-rate]\n" + extra
    )
    return path


def invoke(*args: str):
    return runner.invoke(app, ["sweep", *map(str, args)])


def content(path: Path) -> dict:
    """Every dataset and attribute of an HDF5 file, but the volatile ones."""
    out: dict = {}
    with h5py.File(path, "r") as file:
        out["/"] = {k: v for k, v in file.attrs.items() if k not in VOLATILE_ATTRIBUTES}

        def visit(name: str, obj) -> None:
            out[name + "@"] = {k: v for k, v in obj.attrs.items() if k not in VOLATILE_ATTRIBUTES}
            if isinstance(obj, h5py.Dataset) and not name.endswith(VOLATILE_DATASETS):
                out[name] = obj[()]

        file.visititems(visit)
    return out


def assert_same_content(a: Path, b: Path) -> None:
    ca, cb = content(a), content(b)
    assert list(ca) == list(cb)  # same objects, in the same order
    for key in ca:
        x, y = ca[key], cb[key]
        if isinstance(x, dict):
            assert x.keys() == y.keys(), key
            for k in x:
                assert np.array_equal(np.asarray(x[k]), np.asarray(y[k])), f"{key} {k}"
        elif np.asarray(x).dtype.kind == "f":
            np.testing.assert_array_equal(x, y, err_msg=key)  # NaN equals NaN here
        else:
            assert np.array_equal(np.asarray(x), np.asarray(y)), key


def test_json_has_every_case_and_a_case_reruns_alone_with_liaison_run(tmp_path):
    """`--json` holds `liaison run --json` per case; the case's scenario printed by
    `--print-scenario` and run by `liaison run` gives the same numbers (same seed)."""
    path = sweep_file(tmp_path)
    result = invoke(path, "-o", tmp_path / "s.h5", "--workers", "1", "--json")
    assert result.exit_code == 0, result.output
    cases = json.loads(result.stdout)["cases"]
    assert list(cases) == ["range-60s", "range-120s", "range-rate"]
    assert cases["range-60s"]["runs"] == 2 and cases["range-60s"]["diverged_runs"] == 0
    printed = invoke(path, "--case", "range-120s", "--print-scenario")
    assert printed.exit_code == 0, printed.output
    (tmp_path / "case.yaml").write_text(printed.stdout)
    alone = runner.invoke(
        app,
        ["run", str(tmp_path / "case.yaml"), "-o", str(tmp_path / "r.h5"), "--no-plots", "--json"],
    )
    assert alone.exit_code == 0, alone.output
    a, b = json.loads(alone.stdout), cases["range-120s"]
    a.pop("elapsed_s"), b.pop("elapsed_s")
    assert a.pop("output")["results"] == str(tmp_path / "r.h5")  # run --json names its file
    assert a == b


def test_table_lists_the_cases_in_the_paper_layout(tmp_path):
    result = invoke(sweep_file(tmp_path), "-o", tmp_path / "s.h5", "--workers", "1")
    assert result.exit_code == 0, result.output
    for text in (
        "range-60s",
        "range-120s",
        "range-rate",
        "position",
        "velocity",
        "NEES",
        "3 case(s) run, 0 resumed",
    ):
        assert text in result.stdout


def test_a_finished_file_is_resumed_and_cases_run_alone_keep_the_others(tmp_path):
    out = tmp_path / "s.h5"
    path = sweep_file(tmp_path)
    assert invoke(path, "-o", out, "--workers", "1").exit_code == 0
    again = invoke(path, "-o", out, "--workers", "1")
    assert again.exit_code == 0 and "0 case(s) run, 3 resumed" in again.stdout
    one = invoke(path, "-o", out, "--case", "range-rate", "--overwrite")
    assert one.exit_code == 0 and "1 case(s) run, 0 resumed" in one.stdout
    assert [c.name for c in read_sweep(out).cases] == ["range-60s", "range-120s", "range-rate"]
    more = invoke(path, "-o", out, "--runs", "3", "--case", "range-60s")  # a new fingerprint
    assert more.exit_code == 0 and "1 case(s) run" in more.stdout
    assert read_campaign(out, group=case_group("range-60s")).result.n_runs == 3
    assert [c.name for c in read_sweep(out).cases] == ["range-60s", "range-120s", "range-rate"]
    assert not parts_directory(out).exists()


def test_two_workers_write_the_same_numbers_as_one(tmp_path):
    """--workers 1 (one core), --workers 2 (two lanes of one thread) and --workers 1
    --threads 2 (numba threads) write the same file."""
    path = sweep_file(tmp_path)
    one = invoke(path, "-o", tmp_path / "one.h5", "--workers", "1")
    assert one.exit_code == 0 and "on 1 worker(s) x 1 thread(s)" in " ".join(one.stdout.split())
    two = invoke(path, "-o", tmp_path / "two.h5", "--workers", "2")
    assert two.exit_code == 0, two.output
    assert "on 2 worker(s) x 1 thread(s)" in " ".join(two.stdout.split())
    assert_same_content(tmp_path / "one.h5", tmp_path / "two.h5")
    threads = invoke(path, "-o", tmp_path / "threads.h5", "--workers", "1", "--threads", "2")
    assert threads.exit_code == 0
    assert "on 1 worker(s) x 2 thread(s)" in " ".join(threads.stdout.split())
    assert_same_content(tmp_path / "one.h5", tmp_path / "threads.h5")


def test_interrupted_sweep_resumes_to_the_same_file(tmp_path, monkeypatch):
    """Ctrl-C during the second case (KeyboardInterrupt in the campaign): exit 130, the first
    case kept in a part file; the rerun computes only the two others, and the file equals that
    of a sweep never interrupted."""
    path = sweep_file(tmp_path)
    reference = tmp_path / "reference.h5"
    assert invoke(path, "-o", reference, "--workers", "1").exit_code == 0

    real = campaign_sweep.run_campaign
    calls: list[str] = []

    def interrupted(setup, **kwargs):
        calls.append(setup.name)
        if setup.name.endswith("range-120s"):
            raise KeyboardInterrupt
        return real(setup, **kwargs)

    out = tmp_path / "resumed.h5"
    monkeypatch.setattr(campaign_sweep, "run_campaign", interrupted)
    killed = invoke(path, "-o", out, "--workers", "1")
    assert killed.exit_code == 130
    assert not out.exists() and len(list(parts_directory(out).glob("*.h5"))) == 1

    calls.clear()
    monkeypatch.setattr(
        campaign_sweep, "run_campaign", lambda s, **k: calls.append(s.name) or real(s, **k)
    )
    resumed = invoke(path, "-o", out, "--workers", "1")
    assert resumed.exit_code == 0, resumed.output
    assert "2 case(s) run, 1 resumed" in resumed.stdout
    assert calls == ["tiny:range-120s", "tiny:range-rate"]
    assert not parts_directory(out).exists()
    assert_same_content(reference, out)


def test_killed_sweep_process_resumes_to_the_same_file(tmp_path):
    """SIGKILL the `liaison sweep` process once a case has finished (no cleanup at all runs):
    the rerun skips the finished cases and writes the same file as an uninterrupted sweep."""
    path = sweep_file(tmp_path, hours=48.0, runs=8)
    out = tmp_path / "killed.h5"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "liaison_cli", "sweep", str(path), "-o", str(out), "--workers", "1"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    parts = parts_directory(out)
    deadline = time.monotonic() + 120.0
    while not list(parts.glob("*.h5")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert not out.exists(), "the sweep finished before it could be killed: lengthen the cases"
    finished = len(list(parts.glob("*.h5")))
    assert 1 <= finished < 3

    resumed = invoke(path, "-o", out, "--workers", "1")
    assert resumed.exit_code == 0, resumed.output
    assert f"{3 - finished} case(s) run, {finished} resumed" in resumed.stdout
    reference = tmp_path / "reference.h5"
    assert invoke(path, "-o", reference, "--workers", "2").exit_code == 0
    assert_same_content(reference, out)


def test_a_failed_case_is_reported_in_table_file_and_exit_code(tmp_path, monkeypatch):
    """A case whose campaign fails in its lane (here its truth integration, made to fail: a
    state at the Moon's centre, which used to do it, is now refused by validation) is marked
    failed in the table and the file, and the other case finishes."""
    real_run_campaign = campaign_sweep.run_campaign

    def failing(setup, **kwargs):
        if setup.name.endswith(":crash"):
            raise PropagationError("integration failed at t_s=0 (step size underflow)")
        return real_run_campaign(setup, **kwargs)

    monkeypatch.setattr(campaign_sweep, "run_campaign", failing)
    path = tmp_path / "fail.yaml"
    path.write_text(
        f"name: fail\nbase: {BASE}\nruns: 2\nset: {{duration_s: 3600.0, output.after_day: 0.01}}\n"
        "axes:\n  links[0].cadence_s: {ok: 60.0, crash: 120.0}\n"
    )
    out = tmp_path / "f.h5"
    result = invoke(path, "-o", out, "--workers", "1")
    assert result.exit_code == 1, result.output
    assert "FAILED" in result.stdout and "PropagationError" in result.stdout
    records = {r.name: r for r in read_sweep(out).cases}
    assert records["ok"].ok and records["crash"].status == "failed"
    assert "PropagationError" in records["crash"].error
    as_json = invoke(path, "-o", out, "--json", "--workers", "1")  # ok resumed, crash retried
    assert as_json.exit_code == 1
    cases = json.loads(as_json.stdout)["cases"]
    assert cases["crash"]["status"] == "failed" and cases["ok"]["runs"] == 2


def test_a_case_that_cannot_run_is_refused_before_the_sweep(tmp_path):
    """A case validation refuses (LPF at the Moon's centre) stops the sweep before any case
    runs, located at the sweep file's line of its override."""
    path = tmp_path / "bad.yaml"
    path.write_text(
        f"name: bad\nbase: {BASE}\nruns: 2\nset: {{duration_s: 3600.0, output.after_day: 0.01}}\n"
        "axes:\n  spacecraft[1].initial_state:\n"
        "    crash: {type: rotating_nd, state: [0.98785, 0.0, 0.0, 0.0, 0.0, 0.0]}\n"
    )
    result = invoke(path, "-o", tmp_path / "b.h5")
    assert result.exit_code == 2, result.output
    assert f"{path}:7" in result.output and "outside the moon" in result.output
    assert not (tmp_path / "b.h5").exists()


@pytest.mark.parametrize(
    ("text", "key_path", "line"),
    [
        ("axes:\n  links[0].measurement: [[range]]\n", "links[0].measurement", 4),
        ("axes:\n  bias.strategy: [neglected, estimatd]\n", "bias.strategy", 4),
        ("axes:\n  link[0].cadence_s: [60]\n", "axes.link[0].cadence_s", 4),
    ],
)
def test_bad_sweeps_exit_2_naming_file_line_and_key_path(tmp_path, text, key_path, line):
    path = tmp_path / "bad.yaml"
    path.write_text(f"name: bad\nbase: {BASE}\n" + text)
    result = invoke(path, "-o", tmp_path / "b.h5")
    assert result.exit_code == 2
    assert f"{path}:{line}" in result.output and key_path in result.output
    assert "did you mean" in result.output
    assert not (tmp_path / "b.h5").exists()


def test_list_shows_cases_seeds_and_overrides(tmp_path):
    result = invoke(sweep_file(tmp_path), "--list", "--json")
    assert result.exit_code == 0, result.output
    cases = json.loads(result.stdout)["cases"]
    assert cases["range-rate"]["overrides"] == {
        "links[0].measurements": ["range_rate"],
        "links[0].cadence_s": 60,
    }
    assert len({c["seed"] for c in cases.values()}) == 3


def test_table_titles_say_the_day_and_never_a_literal_after_after_day(tmp_path):
    """Issue 10: the spacecraft table's title printed `(after after_day)`."""
    same = invoke(sweep_file(tmp_path), "-o", tmp_path / "s.h5", "--workers", "1")
    assert same.exit_code == 0, same.output
    text = " ".join(same.stdout.split())
    assert "after after_day" not in text and text.count(f"(after day {1.0 / 48.0:g})") == 2
    mixed = tmp_path / "mixed.yaml"
    mixed.write_text(
        f"name: mixed\nbase: {BASE}\nseed: 11\nruns: 2\nmode: zip\n"
        "set: {duration_s: 3600.0, output.store_every_s: 600.0}\n"
        "axes:\n  output.after_day: [0.01, 0.02]\nnames: [early, late]\n"
    )
    result = invoke(mixed, "-o", tmp_path / "m.h5", "--workers", "1")
    assert result.exit_code == 0, result.output
    text = " ".join(result.stdout.split())
    assert "after after_day" not in text and "after each case's own output.after_day" in text


def test_a_bad_output_fails_before_any_case_runs(tmp_path, monkeypatch):
    """A read-only or missing output directory was a traceback after the whole sweep."""

    def must_not_run(*args, **kwargs):
        raise AssertionError("a case ran before the output was checked")

    monkeypatch.setattr("liaison_cli.cli.sweep.run_cases", must_not_run)
    path = sweep_file(tmp_path)
    for output in (tmp_path / "missing" / "s.h5", tmp_path, path):
        result = invoke(path, "-o", output)
        assert result.exit_code == 2 and "error:" in result.output, result.output
        assert "Traceback" not in result.output
    assert path.read_text().startswith("name: tiny")  # the sweep file was not replaced


def test_progress_lines_off_a_terminal_name_each_case(tmp_path):
    result = invoke(sweep_file(tmp_path), "-o", tmp_path / "s.h5", "--workers", "1", "--json")
    assert result.exit_code == 0, result.output
    json.loads(result.stdout)
    for name in ("range-60s", "range-120s", "range-rate"):
        assert f"[liaison] case '{name}' ended" in result.stderr
