"""`prepare` and `work` functions for sweep tests that kill or stall the worker process running
them (importable by name from spawned workers: tests/ is on their sys.path)."""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import signal
import time

from liaison_cli.campaign.sweep import run_case
from liaison_cli.scenario.sweep_reader import prepare_case


def prepare_or_die(payload):
    """``prepare_case``, except that a case labelled ``die`` SIGKILLs the worker process it
    runs in (never the test process itself)."""
    if payload[1] == "die" and multiprocessing.parent_process() is not None:
        os.kill(os.getpid(), signal.SIGKILL)
    return prepare_case(payload)


def prepare_slowly_in_a_worker(payload):
    """``prepare_case`` in this process; in a worker process, sleep for ten minutes (a case
    that is still running when the test stops the pool)."""
    if multiprocessing.parent_process() is not None:
        time.sleep(600.0)
    return prepare_case(payload)


@dataclasses.dataclass(frozen=True)
class DieMidCase:
    """A ``work`` function (campaign/executors.py): ``run_case`` with ``prepare_case``, except
    that in a worker process the case named ``die`` SIGKILLs its process at its first progress
    report, i.e. inside its campaign, after the pool has seen it start and report."""

    def __call__(self, task, on_progress=None):
        def progress(name, done, total):
            if on_progress is not None:
                on_progress(name, done, total)
            if name == "die" and multiprocessing.parent_process() is not None:
                os.kill(os.getpid(), signal.SIGKILL)

        return run_case(task, prepare_case, progress)
