"""The sweep's memory check (scenario/sweep_reader.py Sweep.check_memory) counts what runs at
once: the largest ``workers`` cases, and with more than one worker the largest result once
more, which the sweep process holds while it receives and writes it (campaign/executors.py:
workers return campaigns as data)."""

from __future__ import annotations

from pathlib import Path

import pytest

from liaison_cli.errors import ScenarioError
from liaison_cli.scenario import sweep_reader
from liaison_cli.scenario.sweep_reader import load_sweep

CI_SWEEP = Path(__file__).resolve().parents[3] / "scenarios" / "ci" / "ci_sweep.yaml"


@pytest.fixture
def sweep():
    return load_sweep(CI_SWEEP)


def _sizes(sweep) -> list[int]:
    return sorted((sweep.case_memory_bytes[c.name] for c in sweep.cases), reverse=True)


def test_one_worker_needs_the_largest_case(sweep, monkeypatch):
    names = [c.name for c in sweep.cases]
    largest = _sizes(sweep)[0]
    monkeypatch.setattr(sweep_reader, "available_memory_bytes", lambda: largest)
    sweep.check_memory(names, workers=1)  # fits exactly
    monkeypatch.setattr(sweep_reader, "available_memory_bytes", lambda: largest - 1)
    with pytest.raises(ScenarioError):
        sweep.check_memory(names, workers=1)


def test_two_workers_also_count_the_result_the_sweep_process_writes(sweep, monkeypatch):
    names = [c.name for c in sweep.cases]
    sizes = _sizes(sweep)
    assert len(sizes) > 2
    needed = sizes[0] + sizes[1] + sizes[0]
    monkeypatch.setattr(sweep_reader, "available_memory_bytes", lambda: needed)
    sweep.check_memory(names, workers=2)
    monkeypatch.setattr(sweep_reader, "available_memory_bytes", lambda: needed - 1)
    with pytest.raises(ScenarioError, match="plus the largest result as it is written"):
        sweep.check_memory(names, workers=2)
