"""A few kill -9 trials of `liaison run` and `liaison sweep` (tests/fault/kill_trials.py has
the full run: ``python tests/fault/kill_trials.py --trials 20``): nothing corrupt, no process
left 5 s after the kill, nothing stray after the command is run again."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="the trials read /proc"),
]


def _kill_trials():
    """The script as a module (tests are not a package: loaded by path)."""
    path = Path(__file__).with_name("kill_trials.py")
    spec = importlib.util.spec_from_file_location("kill_trials", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


kill_trials = _kill_trials()


def _assert_trials_ok(command, n: int) -> None:
    calibration, trials = kill_trials.trials_of(command, n, seed=20261217)
    table = "\n".join(
        [kill_trials.header()] + [kill_trials.row(i, t) for i, t in enumerate(trials)]
    )
    assert all(t.ok for t in trials), table
    assert calibration.left_after_exit == 0, "processes outlived a sweep that ended normally"


def test_killed_runs_leave_a_complete_file_or_none_and_no_temporaries(tmp_path):
    """Trial 1 is killed inside the HDF5 write, trial 2 at a random time; trial 3 over a
    complete file of an earlier run, which must survive."""
    command = kill_trials.run_command(tmp_path, hours=24.0, runs=8)
    _assert_trials_ok(command, 3)


def test_killed_sweeps_leave_no_workers_and_resume_cleanly(tmp_path):
    """Trial 1 is killed while a case is being written, trial 2 once the workers compute."""
    command = kill_trials.sweep_command(tmp_path, hours=6.0, runs=2)
    _assert_trials_ok(command, 2)
