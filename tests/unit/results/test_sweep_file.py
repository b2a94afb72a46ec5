"""Sweep files (results/sweep_file.py): an output of another sweep is refused before the work,
and the clean-up after a merge removes only what no live process is writing."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from liaison_cli.errors import OutputPathError, ResultsFileError
from liaison_cli.results import atomic, check_sweep_output
from liaison_cli.results.sweep_file import (
    CaseSource,
    SweepCaseRecord,
    part_path,
    parts_directory,
    read_sweep,
    remove_parts,
    write_sweep,
)


def _sweep(path: Path, name: str, part: Path) -> Path:
    record = SweepCaseRecord(
        name="a", index=0, status="ok", fingerprint="f" * 64, seed=1, n_runs=5, overrides={}
    )
    return write_sweep(
        path,
        sweep_name=name,
        sweep_text=f"name: {name}\n",
        base_text="name: base\n",
        sweep_seed=1,
        seeds="derived",
        mode="product",
        software_version="0.1.0",
        cases=[(record, CaseSource(part))],
    )


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_an_output_of_another_sweep_is_refused(tmp_path, campaign_file):
    out = _sweep(tmp_path / "s.h5", "tiny", campaign_file)
    assert check_sweep_output(tmp_path / "new.h5", sweep_name="tiny") == tmp_path / "new.h5"
    assert check_sweep_output(out, sweep_name="tiny") == out  # the same sweep: resumed
    with pytest.raises(ResultsFileError) as error:
        check_sweep_output(out, sweep_name="other")
    message = str(error.value)
    assert f"{out} holds the results of sweep 'tiny', not of sweep 'other'" in message
    assert "give another --output, or delete it" in message and "\n" not in message
    assert check_sweep_output(out, sweep_name="other", force=True) == out


def test_an_output_that_is_not_a_sweep_file_is_refused(tmp_path, campaign_file):
    with pytest.raises(OutputPathError, match="is a liaison results file of one campaign"):
        check_sweep_output(campaign_file, sweep_name="tiny")
    notes = tmp_path / "notes.txt"
    notes.write_text("x")
    with pytest.raises(OutputPathError, match="is not an HDF5 file, not a sweep results file"):
        check_sweep_output(notes, sweep_name="tiny")


@pytest.mark.skipif(atomic.fcntl is None, reason="flock liveness is POSIX")
def test_remove_parts_keeps_live_temporaries_and_other_cases(tmp_path, campaign_file):
    out = tmp_path / "s.h5"
    parts = parts_directory(out)
    parts.mkdir()
    merged = part_path(out, "a" * 64)
    other = part_path(out, "b" * 64)  # a case of another version of the sweep: resumable
    for part in (merged, other):
        part.write_bytes(campaign_file.read_bytes())
    stale = parts / f"{'c' * 64}.h5.tmp-{_dead_pid()}-0123abcd"
    stale.write_bytes(b"half a case")
    live = atomic._LockedTemporary(part_path(out, "d" * 64))  # a worker writing a case
    try:
        remove_parts(out, ["a" * 64])
        assert sorted(os.listdir(parts)) == sorted([other.name, live.path.name])
    finally:
        live.close()
    other.unlink()
    remove_parts(out, [])
    assert not parts.exists()  # the stale temporary went, then the empty directory


def test_write_sweep_removes_the_temporary_a_killed_sweep_left(tmp_path, campaign_file):
    out = tmp_path / "s.h5"
    stale = tmp_path / f"s.h5.tmp-{_dead_pid()}"  # a liaison before locks: judged by its pid
    stale.write_bytes(b"half a sweep")
    _sweep(out, "tiny", campaign_file)
    assert sorted(os.listdir(tmp_path)) == sorted(["s.h5", campaign_file.name])
    assert [case.name for case in read_sweep(out).cases] == ["a"]
