"""Fuzz tests of the scenario files (issue 10, item 7): no input gives a traceback.

``test_validate_accepts_or_rejects_cleanly`` draws mutated scenarios (tests/fuzz/mutators.py)
with a fixed hypothesis seed (``derandomize=True``: the same cases on every run, so CI is
reproducible) and checks the property of tests/fuzz/harness.py on each: ``liaison validate``
accepts it (exit 0) or rejects it with clean, located ``error:`` lines (exit 2), with no
traceback or warning, bounded output, in 10 s and 1 GiB.  Each case runs in a worker process
(the module's ``worker`` fixture) that enforces the bounds: a case that hangs or eats memory
costs that worker, not pytest.  No shrinking (``phases``): a failing case is reported as the
mutations that made it (``Mutant.describe``), and a hung case is not re-run dozens of times.

The other tests are the reproducers of the issue's "Why" that concern input files, one each:
``liaison validate`` must reject them with a located error, or (the scenarios ``validate``
accepted and ``run`` crashed on) ``liaison run FILE --runs 2`` must run them cleanly on a
short arc.  These fail until the package is fixed, on purpose (none is xfail).

Environment: ``LIAISON_FUZZ_EXAMPLES`` overrides the number of hypothesis examples;
``LIAISON_FUZZ_COLLECT=FILE`` records every example's verdict as JSON lines in FILE instead of
stopping at the first failure (to measure the test, or to list what fails).
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import time
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings

from fuzz import harness, mutators

REPO = Path(__file__).resolve().parents[2]
BASELINE = (REPO / "scenarios" / "paper" / "baseline.yaml").read_text(encoding="utf-8")
MINIMAL = (REPO / "tests" / "data" / "scenarios" / "minimal.yaml").read_text(encoding="utf-8")
SWEEP = REPO / "scenarios" / "paper" / "bias_sweep.yaml"

# Sized so that the whole file stays under 60 s on a 2-core machine: measured with 300
# examples, 31 s for this test and 47 s for the file (2 cores shared with other jobs); 250
# leave a margin.  A case takes 0.06 s (median) to 1 s (p99) in the worker.
EXAMPLES = int(os.environ.get("LIAISON_FUZZ_EXAMPLES", "250"))
# If validate becomes much slower, the examples past this many seconds are not checked, and a
# warning says how many (so CI stays bounded, and it shows). With the suite on two processes
# (pytest-xdist), the other process shares the cores: 177 of the 250 examples fitted in 40 s
# (Dec 25, cold cache), so all 250 need about 57 s; 75 s leave the margin 40 s left serially.
BUDGET_S = float(os.environ.get("LIAISON_FUZZ_BUDGET_S", "75"))
COLLECT = os.environ.get("LIAISON_FUZZ_COLLECT")
RUN_TIMEOUT_S = 30.0  # a short-arc `liaison run --runs 2`: ~3 s with the kernels cached


@pytest.fixture(scope="module")
def worker():
    with harness.Worker() as w:
        w.start()  # imports and warm-up (a cold numba cache: compiles) outside the time budget
        yield w


@pytest.fixture(scope="module")
def budget():
    state = {"start": None, "checked": 0, "unchecked": 0}
    yield state
    if state["unchecked"]:
        warnings.warn(
            f"fuzz time budget ({BUDGET_S:g} s) reached: {state['checked']} examples checked, "
            f"{state['unchecked']} not (LIAISON_FUZZ_BUDGET_S, LIAISON_FUZZ_EXAMPLES)",
            stacklevel=1,
        )


@pytest.fixture(scope="module")
def short_run_rss_kb(tmp_path_factory) -> int:
    """Peak RSS of a plain short run (which also compiles the kernels if the cache is cold)."""
    folder = tmp_path_factory.mktemp("reference-run")
    data, _ = harness.short_arc(BASELINE.encode())
    (folder / "reference.yaml").write_bytes(data)
    result = harness.run_cli(
        ["run", "reference.yaml", "--runs", "2", "--no-plots", "-o", "r.h5"],
        cwd=folder,
        timeout_s=900.0,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result.peak_rss_kb


# --------------------------------------------------------------------------------------------
# the property over the mutator


@settings(
    max_examples=EXAMPLES,
    derandomize=True,
    database=None,
    deadline=None,  # the worker bounds each case (10 s), not hypothesis
    phases=(Phase.explicit, Phase.generate),  # no shrinking: see the module docstring
    suppress_health_check=list(HealthCheck),
    report_multiple_bugs=False,
)
@given(mutant=mutators.mutants())
def test_validate_accepts_or_rejects_cleanly(worker, budget, mutant):
    budget["start"] = budget["start"] or time.monotonic()
    if time.monotonic() - budget["start"] > BUDGET_S:
        budget["unchecked"] += 1
        return
    budget["checked"] += 1
    case, verdict = harness.check_mutant(worker, mutant)
    if COLLECT:
        r = case.reply or {}
        with open(COLLECT, "a") as f:
            record = {
                "describe": mutant.describe()[:500],
                "outcome": verdict.outcome,
                "classes": verdict.classes,
                "signature": verdict.signature,
                "elapsed_s": case.elapsed_s,
                "peak_growth_mib": (r.get("peak_rss_kb", 0) - r.get("rss_before_kb", 0)) / 1024,
            }
            f.write(json.dumps(record) + "\n")
        return
    if not verdict.ok:
        saved = Path(tempfile.gettempdir()) / "liaison-fuzz-failing-case.yaml"
        saved.write_bytes(mutant.data)
        pytest.fail(f"{mutant.describe()}\n(the file: {saved})\n{verdict}", pytrace=False)


# --------------------------------------------------------------------------------------------
# helpers of the reproducers


def _replace(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _short(text: str) -> str:
    """The scenario on a 4-hour arc (after_day 0)."""
    return harness.short_arc(text.encode())[0].decode()


def _line_of(text: str, prefix: str) -> int:
    """1-based line of the first line starting with ``prefix``."""
    return next(i for i, x in enumerate(text.splitlines(), 1) if x.startswith(prefix))


def _validate(worker, data: bytes | str, **kwargs) -> tuple[harness.CaseResult, harness.Verdict]:
    data = data.encode() if isinstance(data, str) else data
    case = worker.evaluate(data)
    return case, harness.check_validate(case, **kwargs)


def _error_keys(case: harness.CaseResult) -> list[tuple[int | None, str]]:
    """(line, key path) of each ``error:`` line."""
    file = re.escape(case.reply["file"])
    out = []
    for line in case.reply["stderr"].splitlines():
        m = re.match(rf"^error: {file}(?::(\d+))?\s+(\S+)", line)
        if m:
            out.append((int(m[1]) if m[1] else None, m[2]))
    return out


def _assert_rejected(case, verdict, keys: tuple[str, ...] = (), line: int | None = None):
    """A clean rejection, with an error at one of ``keys`` (or below it) and/or ``line``."""
    assert verdict.ok, verdict
    assert case.reply["exit_code"] == 2, f"accepted:\n{case.reply['stdout'][-2000:]}"
    found = _error_keys(case)
    if keys:
        assert any(
            k == key or k.startswith((key + ".", key + "[")) for _, k in found for key in keys
        ), f"no error at {keys}: {found}"
    if line is not None:
        assert any(n == line for n, _ in found), f"no error on line {line}: {found}"


def _validate_or_run(
    worker, tmp_path, text: str, keys: tuple[str, ...], rss_kb: int, *, command: str = "run"
) -> str:
    """Either ``validate`` rejects ``text`` with an error at one of ``keys``, or ``liaison
    run --runs 2`` (or ``command``) runs it cleanly: exit 0 or 1, no traceback, no warning,
    no nan, in 30 s and 1 GiB over a plain short run."""
    case, verdict = _validate(worker, text)
    assert verdict.ok, verdict
    if case.reply["exit_code"] == 2:
        _assert_rejected(case, verdict, keys)
        return "rejected"
    path = tmp_path / "scenario.yaml"
    path.write_text(text, encoding="utf-8")
    args = {
        "run": ["run", path.name, "--runs", "2", "--no-plots", "-o", "r.h5"],
        "linkbudget": ["linkbudget", path.name],
        "observability": ["observability", path.name, "-o", "o.h5"],
    }[command]
    result = harness.run_cli(
        args, cwd=tmp_path, timeout_s=RUN_TIMEOUT_S, rss_limit_kb=rss_kb + (1 << 20)
    )
    run_verdict = harness.check_run(result, timeout_s=RUN_TIMEOUT_S)
    assert run_verdict.ok, (
        f"`liaison validate` accepted it, `liaison {command}` did not run it cleanly "
        f"(exit {result.returncode}, {result.elapsed_s:.1f} s, peak RSS "
        f"{result.peak_rss_kb / 1024:.0f} MiB):\n{run_verdict}"
    )
    return "ran"


# --------------------------------------------------------------------------------------------
# reproducers: uncaught tracebacks in `liaison validate`


@pytest.mark.parametrize(
    ("where", "value"),
    [
        ("duration_s", "[" * 600 + "]" * 600),
        ("duration_s", "{a: " * 1000 + "1" + "}" * 1000),
        ("spacecraft", "[" * 5000 + "]" * 5000),
    ],
    ids=["flow-list-600", "flow-map-1000", "flow-list-5000"],
)
def test_deep_nesting_is_a_located_error(worker, where, value):
    """Issue 10: YAML nesting deeper than ~450 gave a RecursionError."""
    text = re.sub(rf"(?ms)^{where}:.*?(?=^\S|\Z)", f"{where}: {value}\n", MINIMAL, count=1)
    case, verdict = _validate(worker, text)
    _assert_rejected(case, verdict, line=_line_of(text, where + ":"))


def test_deep_block_nesting_under_a_reserved_section(worker):
    """500 levels by indentation, in a section kept raw: accepted or a located error."""
    body = "".join(" " * (i + 1) + "a:\n" for i in range(500)) + " " * 501 + "1\n"
    _case, verdict = _validate(worker, MINIMAL + "measurements:\n" + body)
    assert verdict.ok, verdict


@pytest.mark.parametrize(
    "char", ["\x00", "\x01", "\x1b", "\x7f", "\x9b", "\ufffe"], ids=lambda c: f"U+{ord(c):04X}"
)
@pytest.mark.parametrize("place", ["comment", "value"])
def test_control_character_is_a_located_error(worker, char, place):
    """Issue 10: a NUL or other control character gave yaml.reader.ReaderError (not a
    MarkedYAMLError) as a traceback."""
    lines = MINIMAL.splitlines(keepends=True)
    n = next(i for i, x in enumerate(lines) if x.startswith("duration_s:"))
    if place == "comment":
        lines[n] = lines[n].rstrip("\n") + f"  # a {char} here\n"
    else:
        lines[n] = f"duration_s: 86400{char}.0\n"
    case, verdict = _validate(worker, "".join(lines))
    _assert_rejected(case, verdict, line=n + 1)


def test_invalid_utf8_is_a_located_error(worker):
    lines = MINIMAL.encode().splitlines(keepends=True)
    n = next(i for i, x in enumerate(lines) if x.startswith(b"duration_s:"))
    lines[n] = b"duration_s: 86400.0  # \xff\xfe\n"
    case, verdict = _validate(worker, b"".join(lines))
    assert verdict.ok, verdict
    assert case.reply["exit_code"] == 2


def test_5000_digit_integer_is_a_located_error(worker):
    """Issue 10: ``ValueError: Exceeds the limit (4300 digits)`` as a traceback."""
    digits = "1" + "2" * 4999
    text = _replace(MINIMAL, "duration_s: 86400.0", f"duration_s: {digits}")
    case, verdict = _validate(worker, text, probes=(digits,))
    _assert_rejected(case, verdict, ("duration_s",))


@pytest.mark.parametrize("tag", ["!!int abc", "!!float abc", "!!bool maybe", "!!int 1e3"])
def test_core_tag_with_a_bad_value_is_a_located_error(worker, tag):
    """Found by the fuzzer: a core tag on a value it cannot construct."""
    text = _replace(MINIMAL, "duration_s: 86400.0", f"duration_s: {tag}")
    case, verdict = _validate(worker, text)
    _assert_rejected(case, verdict, ("duration_s",))


# --------------------------------------------------------------------------------------------
# reproducers: resource exhaustion on tiny files


def test_billion_laughs_is_bounded(worker):
    """Issue 10: 5.9 kB of nested aliases was expanded by Reader.plain: accepted after 114 s
    and 1.6 GB.  Under the reserved ``measurements`` section (kept raw): within 10 s and
    1 GiB, accepted or a located error."""
    laughs = mutators.billion_laughs(levels=9, fanout=110)  # 110**9 strings
    assert 5_000 < len(laughs) < 7_000, len(laughs)
    _case, verdict = _validate(worker, BASELINE + laughs)
    assert verdict.ok, verdict


def test_billion_laughs_as_a_checked_value_is_rejected(worker):
    laughs = mutators.billion_laughs(levels=9, fanout=9, key="laughs")
    text = re.sub(r"(?ms)^spacecraft:.*?(?=^\S|\Z)", "", MINIMAL) + laughs + "spacecraft: *l9\n"
    case, verdict = _validate(worker, text)
    _assert_rejected(case, verdict)


def test_20000_unknown_keys_are_bounded(worker):
    """Issue 10: 20,000 unknown keys took over 30 s (superlinear), and printed an error each."""
    text = MINIMAL + "".join(f"k{i}: 0\n" for i in range(20_000))
    case, verdict = _validate(worker, text)
    _assert_rejected(case, verdict)


@pytest.mark.parametrize(
    ("old", "key"),
    [
        ("model: crtbp", "dynamics.model"),
        ("duration_s: 86400.0", "duration_s"),
        ("name: probe", "spacecraft[0].name"),
    ],
)
def test_100kb_string_is_not_echoed(worker, old, key):
    """Issue 10: a 100 kB bad string was echoed whole to stderr."""
    big = "x" * 100_000
    new = old.split(":")[0] + f": '{big}'"
    case, verdict = _validate(worker, _replace(MINIMAL, old, new), probes=(big,))
    _assert_rejected(case, verdict, (key,))
    assert case.reply["stdout_len"] + case.reply["stderr_len"] < 10_000


# --------------------------------------------------------------------------------------------
# reproducers: `validate` accepted, `run` crashed


def test_duration_shorter_than_cadence(worker, tmp_path, short_run_rss_kb):
    """Issue 10: ``zero-size array to reduction operation maximum``."""
    text = _replace(_short(BASELINE), "duration_s: 14400.0", "duration_s: 30.0")
    _validate_or_run(worker, tmp_path, text, ("duration_s", "links[0].cadence_s"), short_run_rss_kb)


def test_cadence_1e300(worker, tmp_path, short_run_rss_kb):
    text = _replace(_short(BASELINE), "cadence_s: 60.0", "cadence_s: 1.0e+300")
    _validate_or_run(worker, tmp_path, text, ("links[0].cadence_s", "duration_s"), short_run_rss_kb)


def test_duration_1e300(worker, tmp_path, short_run_rss_kb):
    """Issue 10: ``Maximum allowed size exceeded``."""
    text = _replace(BASELINE, "duration_s: 1209600.0", "duration_s: 1.0e+300")
    _validate_or_run(worker, tmp_path, text, ("duration_s",), short_run_rss_kb)


def test_cadence_1e_3(worker, tmp_path, short_run_rss_kb):
    """Issue 10: 172 M epochs, MemoryError after 13 s and 5.7 GB (no size check up front).
    On the 4-hour arc: 14.4 M epochs."""
    text = _replace(_short(BASELINE), "cadence_s: 60.0", "cadence_s: 1.0e-3")
    _validate_or_run(worker, tmp_path, text, ("links[0].cadence_s", "duration_s"), short_run_rss_kb)


COINCIDENT = re.sub(
    r"(?ms)(  - name: LPF\n    initial_state:\n).*?(?=\n\nlinks:)",
    r"\1      type: rotating_nd\n      state: [1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]",
    BASELINE,
)


@pytest.mark.parametrize("command", ["run", "linkbudget", "observability"])
def test_coincident_spacecraft(worker, tmp_path, short_run_rss_kb, command):
    """Issue 10: two spacecraft at the same initial state: ``distance_m must be a positive,
    finite number`` in ``run``, ``linkbudget`` and ``observability``."""
    assert COINCIDENT != BASELINE
    text = _short(COINCIDENT)
    if command == "observability":
        text += (
            "observability: {window_s: 7200.0, window_step_s: 3600.0, tracking_budget_s: null}\n"
        )
    _validate_or_run(worker, tmp_path, text, ("spacecraft",), short_run_rss_kb, command=command)


def test_substeps_1e6(worker, tmp_path, short_run_rss_kb):
    """Issue 10: ``filter.substeps: 1000000`` ran silently for minutes."""
    text = _replace(_short(BASELINE), "substeps: 1 ", "substeps: 1000000 ")
    _validate_or_run(worker, tmp_path, text, ("filter.substeps",), short_run_rss_kb)


def test_after_day_beyond_the_arc(worker, tmp_path, short_run_rss_kb):
    """Issue 10: ``RuntimeWarning: Mean of empty slice`` and ``NEES ... nan ... OUTSIDE``."""
    text = _replace(_short(BASELINE), "after_day: 0", "after_day: 6")
    _validate_or_run(worker, tmp_path, text, ("output.after_day",), short_run_rss_kb)


def test_every_run_diverged_exits_1(tmp_path, short_run_rss_kb):
    """Issue 10: a campaign whose every run diverged exited 0."""
    text = _replace(
        _short(BASELINE), "substeps: 1 ", "substeps: 1\n  residual_limit_sigma: 1.0e-6\n "
    )
    (tmp_path / "s.yaml").write_text(text)
    result = harness.run_cli(
        ["run", "s.yaml", "--runs", "2", "--no-plots", "-o", "r.h5"],
        cwd=tmp_path,
        timeout_s=RUN_TIMEOUT_S,
    )
    assert result.returncode == 1, result.stdout[-2000:] + result.stderr[-2000:]
    assert _TRACE not in result.stderr


_TRACE = "Traceback (most recent call last)"


def test_no_measurement_is_not_divergence(worker, tmp_path, short_run_rss_kb):
    """Issue 10: a run with no measurement at all was flagged "diverged" after pure
    prediction.  A tracking window between two measurement epochs: no measurement."""
    text = _replace(
        _short(BASELINE),
        "cadence_s: 60.0",
        "cadence_s: 60.0\n    tracking_windows_s: [[10.0, 20.0]]",
    )
    outcome = _validate_or_run(
        worker, tmp_path, text, ("links[0].tracking_windows_s",), short_run_rss_kb
    )
    if outcome == "ran":
        out = (tmp_path / "run-stdout.txt").read_text() + (tmp_path / "run-stderr.txt").read_text()
        assert "diverged runs: 0" in out, out[-2000:]


def test_sweep_file_is_named_as_one(worker):
    """Issue 10: ``liaison validate`` on a sweep file listed 10 "unknown key" errors instead of
    saying it is a sweep file."""
    case, verdict = _validate(worker, SWEEP.read_bytes())
    assert verdict.ok, verdict
    assert case.reply["exit_code"] == 2
    errors = [x for x in case.reply["stderr"].splitlines() if x.startswith("error:")]
    assert len(errors) <= 2 and "sweep" in case.reply["stderr"], case.reply["stderr"]


# --------------------------------------------------------------------------------------------
# reproducers the fuzzer found (tests/fuzz/reproducers/README.md)

REPRODUCERS = sorted((Path(__file__).parent / "reproducers").glob("*.yaml"))


@pytest.mark.parametrize("path", REPRODUCERS, ids=[p.stem for p in REPRODUCERS])
def test_reproducer(worker, tmp_path, short_run_rss_kb, path):
    text = path.read_text(encoding="utf-8")
    if path.stem.startswith("validate_"):
        _case, verdict = _validate(worker, text, key_path_expected="empty_key" in path.stem)
        assert verdict.ok, verdict
    else:
        _validate_or_run(worker, tmp_path, text, (), short_run_rss_kb)
