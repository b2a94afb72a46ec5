"""A `prepare` for sweep tests that kills the worker process running it (importable by name
from spawned workers: tests/ is on their sys.path)."""

from __future__ import annotations

import multiprocessing
import os
import signal

from liaison_cli.scenario.sweep_reader import prepare_case


def prepare_or_die(payload):
    """``prepare_case``, except that a case labelled ``die`` SIGKILLs the worker process it
    runs in (never the test process itself)."""
    if payload[1] == "die" and multiprocessing.parent_process() is not None:
        os.kill(os.getpid(), signal.SIGKILL)
    return prepare_case(payload)
