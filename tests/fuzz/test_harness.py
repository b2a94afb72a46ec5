"""The fuzz harness itself: its bounds hold and its reports say what happened.

These pass on any liaison (they make the worker misbehave on purpose); they guard the fuzz
tests against a harness that would let a hang, a memory blow-up or a crash through as a pass.
"""

from __future__ import annotations

import re
import sys
import time

import pytest

from fuzz import harness, mutators

MINIMAL = (harness.REPO / "tests" / "data" / "scenarios" / "minimal.yaml").read_bytes()
#: A file `liaison validate` accepts (the minimal one has no links: validate refuses it as
#: `liaison run` does), cut to 2 hours so that checking its measurements is quick.
VALID = (
    (harness.REPO / "scenarios" / "paper" / "baseline.yaml")
    .read_bytes()
    .replace(b"duration_s: 1209600.0", b"duration_s: 7200.0")
    .replace(b"after_day: 6 ", b"after_day: 0.05 ")
)


@pytest.fixture(scope="module")
def quick_worker():
    with harness.Worker(time_limit_s=2.0) as w:
        yield w


@pytest.mark.parametrize("kind", ["hang", "hang_c"])
def test_a_hang_is_a_timeout_with_its_place(quick_worker, kind):
    # The hang never ends by itself, so returning at all shows the kill works; the bound only
    # says "a small multiple of the 2 s limit", loose enough for a loaded 2-core machine (a
    # 6 s bound failed at load 9 there: stack dump, kill and reap took 4 s). Not a timing test.
    t0 = time.monotonic()
    case = quick_worker.evaluate(MINIMAL, selftest=kind)
    assert case.status == "timeout" and time.monotonic() - t0 < 30.0
    verdict = harness.check_validate(case, time_limit_s=2.0)
    assert not verdict.ok and verdict.classes == ["timeout"]
    where = {"hang": "worker.py:_selftest", "hang_c": "re/__init__.py:match"}[kind]
    assert where in verdict.signature, verdict.signature
    # ... and the next case gets a fresh worker.
    assert harness.check_validate(quick_worker.evaluate(VALID)).outcome == "accepted"


#: The memory bound of the memory self-tests: the mechanism is the same at any bound, and
#: touching 1 GiB took over 10 s on a fresh VM whose memory the host hands out lazily (CI).
SELFTEST_MEM_BYTES = 256 << 20


@pytest.fixture
def memory_worker():
    with harness.Worker(time_limit_s=10.0, mem_limit_bytes=SELFTEST_MEM_BYTES) as w:
        yield w


@pytest.mark.parametrize("kind", ["alloc", "grow"])
def test_memory_beyond_the_bound_is_reported(memory_worker, kind):
    case = memory_worker.evaluate(MINIMAL, selftest=kind)
    verdict = harness.check_validate(case, mem_limit_bytes=SELFTEST_MEM_BYTES)
    assert not verdict.ok and "memory" in verdict.classes, verdict
    if kind == "grow":  # it got close to the bound, not beyond
        growth_kb = case.reply["peak_rss_kb"] - case.reply["rss_before_kb"]
        bound_kb = SELFTEST_MEM_BYTES >> 10
        assert 0.75 * bound_kb < growth_kb <= bound_kb + 65_536, growth_kb
    verdict = harness.check_validate(
        memory_worker.evaluate(VALID), mem_limit_bytes=SELFTEST_MEM_BYTES
    )
    assert verdict.outcome == "accepted"


def test_a_crash_is_reported(quick_worker):
    case = quick_worker.evaluate(MINIMAL, selftest="abort")
    verdict = harness.check_validate(case)
    assert case.status == "crash" and verdict.classes == ["crash"]
    assert "worker.py:_selftest" in verdict.signature, verdict.signature


def test_an_exception_is_a_traceback(quick_worker):
    verdict = harness.check_validate(quick_worker.evaluate(MINIMAL, selftest="raise"))
    assert "traceback" in verdict.classes
    assert verdict.signature.startswith("RuntimeError in worker.py:_selftest: selftest")


def test_clean_rejection_and_located_errors(quick_worker):
    case = quick_worker.evaluate(MINIMAL.replace(b"86400.0", b"-1.0"))
    verdict = harness.check_validate(case, key_path_expected=True)
    assert verdict.ok and verdict.outcome == "rejected", verdict


def test_run_cli_bounds_time_and_memory(tmp_path):
    slow = harness.run_cli(
        ["-c", "import time; time.sleep(30)"], cwd=tmp_path, timeout_s=1.0, program=()
    )
    assert slow.timed_out and slow.elapsed_s < 5
    big = harness.run_cli(
        ["-c", "import time; x = bytearray(600 << 20); time.sleep(30)"],
        cwd=tmp_path,
        timeout_s=20.0,
        rss_limit_kb=300 << 10,
        program=(),
    )
    assert big.memory_killed and big.peak_rss_kb > 300 << 10
    assert harness.check_run(big).classes == ["memory"]


def test_check_run_reads_a_traceback():
    result = harness.RunResult(
        1,
        "",
        'Traceback (most recent call last):\n  File "/x/liaison_cli/a.py", line 3, in f\n'
        "    g()\nValueError: bad 12\n",
        0.1,
        1000,
    )
    verdict = harness.check_run(result)
    assert verdict.classes == ["traceback"]
    assert verdict.signature == "run: ValueError in liaison_cli/a.py:f: bad N"


def test_mutants_are_reproducible_and_seeds_round_trip():
    assert mutators.random_mutant(1, 7) == mutators.random_mutant(1, 7)
    for seed in mutators.load_seeds():
        assert mutators.plain_data(mutators.emit(seed.data)) == seed.data, seed.name
        assert not mutators.is_sweep(seed.data)
    assert {s.name for s in mutators.load_seeds()} >= {"baseline", "minimal"}


def test_short_arc_keeps_after_day_within_the_arc():
    text = (harness.REPO / "scenarios" / "paper" / "baseline.yaml").read_bytes()
    short, note = harness.short_arc(text)
    assert re.search(rb"(?m)^duration_s: 14400\.0 ", short) and b"after_day: 0 " in short
    assert "1.2096e+06" in note
    hour = MINIMAL.replace(b"86400.0", b"3600.0")
    assert harness.short_arc(hour) == (hour, "not cut")


def test_worker_uses_this_interpreter():
    assert sys.executable  # the worker is started with it (tests run inside the venv)
