"""The executors of campaign/executors.py: Serial and LocalPool give the same numbers per case,
a worker killed mid-case fails that case alone, Ctrl-C and an abandoned iteration stop the
workers, and a run leaves no state behind (environment, numba threads, processes, threads,
module attributes)."""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import threading
from pathlib import Path

import numba
import numpy as np
import pytest

from liaison_cli.campaign import executors
from liaison_cli.campaign.executors import CaseTask, Executor, LocalPool, Serial
from liaison_cli.campaign.result import CampaignResult
from liaison_cli.campaign.sweep import CaseWork, run_cases
from liaison_cli.errors import InputError
from liaison_cli.scenario.sweep_reader import load_sweep, prepare_case

REPO = Path(__file__).resolve().parents[3]

#: Every per-run and per-epoch array of a CampaignResult, compared bit for bit.
ARRAYS = [
    f.name
    for f in dataclasses.fields(CampaignResult)
    if f.name not in ("elapsed_s", "summary")
    and f.type in ("np.ndarray", "np.ndarray | None")  # the annotations are strings
]


def _tiny_tasks(tmp_path, *, extra=()):
    """Three cases of the baseline cut to an hour, two runs each (cadences 60, 90, 120 s)."""
    path = tmp_path / "tiny.yaml"
    path.write_text(
        f"name: tiny\nbase: {REPO / 'scenarios/paper/baseline.yaml'}\nruns: 2\n"
        "set: {duration_s: 3600.0, output.after_day: 0.02}\n"
        "axes:\n  links[0].cadence_s: [60, 90, 120]\n"
    )
    sweep = load_sweep(path)
    tasks = [
        CaseTask(name=c.name, payload=(sweep.case_texts[c.name], c.name), n_runs=2)
        for c in sweep.cases
    ]
    return [*extra, *tasks]


def _collect(executor, tasks, work):
    started, progress = [], []
    outcomes = list(
        executor.run(
            tasks,
            work,
            on_start=started.append,
            on_progress=lambda name, done, total: progress.append((name, done, total)),
        )
    )
    return {o.name: o for o in outcomes}, started, progress


def _assert_same_numbers(a, b):
    assert ARRAYS, "no array field found to compare"
    for name in ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        if x is None or y is None:
            assert x is None and y is None, name
        else:
            assert x.dtype == y.dtype and x.shape == y.shape, name
            np.testing.assert_array_equal(x, y, err_msg=name)  # NaN equals NaN here
    assert _bits(a.summary) == _bits(b.summary)
    assert a.seed == b.seed and a.state_names == b.state_names


def _bits(value):
    """``value`` (nested dataclasses, mappings, sequences, floats) with every float replaced by
    its 8 bytes: equal only if bit-identical, NaN included."""
    if dataclasses.is_dataclass(value):
        return _bits({f.name: getattr(value, f.name) for f in dataclasses.fields(value)})
    if isinstance(value, dict):
        return tuple((k, _bits(v)) for k, v in value.items())
    if isinstance(value, list | tuple):
        return tuple(_bits(v) for v in value)
    if isinstance(value, float | np.floating):
        return np.float64(value).tobytes()
    return value


def test_both_executors_satisfy_the_protocol_and_refuse_bad_counts():
    assert isinstance(Serial(), Executor) and isinstance(LocalPool(workers=2), Executor)
    assert (Serial(2).lanes, LocalPool(workers=3, threads=2).lanes) == (1, 3)
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InputError, match="integer >= 1"):
            LocalPool(workers=bad)
        with pytest.raises(InputError, match="integer >= 1"):
            Serial(threads=bad)


@pytest.mark.parametrize("workers", [2, 3])
def test_serial_and_local_pool_give_bit_identical_results_per_case(tmp_path, workers):
    """Each case's arrays and summary are the same bits whichever lane computed it (a worker
    process, forked, or this process's lane); a case whose payload is not a scenario fails
    alone, and every case reports start and runs from its lane."""
    broken = CaseTask(name="broken", payload=("name: [unclosed", "broken"), n_runs=2)
    tasks = _tiny_tasks(tmp_path, extra=[broken])
    work = CaseWork(prepare_case)
    serial, _, _ = _collect(Serial(), tasks, work)
    pooled, started, progress = _collect(LocalPool(workers=workers), tasks, work)
    assert sorted(pooled) == sorted(serial) == sorted(t.name for t in tasks)
    assert sorted(started) == sorted(pooled)
    for name in pooled:
        if name == "broken":
            assert not pooled[name].ok and pooled[name].error.startswith("ScenarioError")
            assert pooled[name].error == serial[name].error
            continue
        assert pooled[name].ok and (name, 2, 2) in progress
        assert pooled[name].extra == serial[name].extra
        _assert_same_numbers(pooled[name].result, serial[name].result)


def test_a_worker_killed_mid_case_fails_that_case_and_the_rest_complete(tmp_path):
    """The first task goes to a worker process, which SIGKILLs itself inside the campaign (at
    its first progress report): that case alone is WorkerDied, a spawned worker replaces it,
    and the other cases (more than the lanes) finish with the numbers of a serial run."""
    from sweep_helpers import DieMidCase

    tasks = _tiny_tasks(tmp_path)
    die = CaseTask(name="die", payload=tasks[0].payload, n_runs=2)
    again = CaseTask(name="again", payload=tasks[0].payload, n_runs=2)
    pooled, started, progress = _collect(LocalPool(workers=2), [die, *tasks, again], DieMidCase())
    assert "die" in started and any(p[0] == "die" for p in progress)  # it was mid-case
    assert not pooled["die"].ok and pooled["die"].error.startswith("WorkerDied")
    serial, _, _ = _collect(Serial(), tasks, CaseWork(prepare_case))
    for task in tasks:
        _assert_same_numbers(pooled[task.name].result, serial[task.name].result)
    _assert_same_numbers(pooled["again"].result, serial[tasks[0].name].result)
    assert multiprocessing.active_children() == []


def _state():
    """What a run must leave as it found it."""
    return {
        "environ": dict(os.environ),
        "numba_threads": numba.get_num_threads(),
        "threads": sorted(t.name for t in threading.enumerate()),
        "children": multiprocessing.active_children(),
        "module": {k: id(v) for k, v in vars(executors).items()},
    }


def test_no_state_is_left_after_a_run_or_an_abandoned_one(tmp_path):
    """After a complete run, and after one abandoned at its first outcome, the environment,
    numba's thread count, the threads, the child processes and the executors module's
    attributes are what they were before."""
    tasks = _tiny_tasks(tmp_path)
    before = _state()
    for executor in (Serial(threads=1), LocalPool(workers=2), LocalPool(workers=3)):
        assert len(list(executor.run(tasks, CaseWork(prepare_case)))) == len(tasks)
        assert _state() == before, executor
        outcomes = executor.run(tasks, CaseWork(prepare_case))
        next(outcomes)
        outcomes.close()
        assert _state() == before, f"{executor}, abandoned"


def test_ctrl_c_stops_the_workers_mid_case(tmp_path):
    """KeyboardInterrupt while the caller handles an outcome (two workers still inside a
    ten-minute case, this process's lane done): it propagates, and no worker is left."""
    from sweep_helpers import prepare_slowly_in_a_worker

    tasks = _tiny_tasks(tmp_path)
    started = []
    with pytest.raises(KeyboardInterrupt):
        for _ in run_cases(
            tasks, prepare_slowly_in_a_worker, LocalPool(workers=3), on_start=started.append
        ):
            raise KeyboardInterrupt
    assert sorted(started) == sorted(t.name for t in tasks)  # all three lanes were busy
    assert multiprocessing.active_children() == []
