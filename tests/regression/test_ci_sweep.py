"""The CI batch sweep (scenarios/ci/ci_sweep.yaml) against its committed expectation.

Four 12-hour cases of the paper baseline, 6 runs each, on 2 worker processes (about 6 s). Their
``liaison sweep --json`` summaries (every number but the wall times) must match
scenarios/ci/ci_sweep.expected.json:

* floats within a relative tolerance of 1e-6 (or 1e-9 absolute, for values near 0): the
  numbers are deterministic given the seeds, and bit-identical on one platform whatever the
  worker or thread count (tests/cli/test_sweep.py checks that), while any change of the
  science (a model, a default, a seed derivation) moves them by 1e-4 or more. Rounding alone
  moves them far less, but not equally: dropping the filter's one fused multiply-add flag
  (issue 10: a compiled and a cached kernel differed) moved the RMS errors by ~3e-8 and the
  NEES means by up to 2.2e-6 (a quadratic form in P^-1, whose condition number is ~1e12), the
  one change of rounding that has crossed the tolerance; no kernel uses fastmath flags now;
* integers, booleans, strings and the set of keys exactly.

A failure lists every number that moved, with its path, the expected and the actual value.
After an intended change, regenerate the expectation (and say why in the commit):

    PYTHONPATH=. python tests/regression/test_ci_sweep.py --regenerate
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

from typer.testing import CliRunner

from liaison_cli.cli import app

REPO = Path(__file__).resolve().parents[2]
SWEEP = REPO / "scenarios" / "ci" / "ci_sweep.yaml"
EXPECTED = REPO / "scenarios" / "ci" / "ci_sweep.expected.json"
RELATIVE = 1e-6
ABSOLUTE = 1e-9
#: Keys whose values are wall times: never compared.
VOLATILE = {"elapsed_s"}


def run_ci_sweep(output: Path, workers: int = 2) -> dict[str, Any]:
    """Return ``{"cases": ...}`` of the CI sweep, wall times removed."""
    result = CliRunner().invoke(
        app, ["sweep", str(SWEEP), "-o", str(output), "--workers", str(workers), "--json"]
    )
    if result.exit_code != 0:
        raise AssertionError(f"liaison sweep failed ({result.exit_code}):\n{result.output}")
    return _strip(json.loads(result.stdout))


def differences(expected: Any, actual: Any, path: str = "") -> list[str]:
    """Return one readable line per value of ``actual`` that differs from ``expected``."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        out = []
        for key in expected.keys() | actual.keys():
            where = f"{path}.{key}" if path else key
            if key not in actual:
                out.append(f"{where}: missing (expected {expected[key]!r})")
            elif key not in expected:
                out.append(f"{where}: unexpected key (value {actual[key]!r})")
            else:
                out += differences(expected[key], actual[key], where)
        return sorted(out)
    if isinstance(expected, list) and isinstance(actual, list) and len(expected) == len(actual):
        return [
            line
            for i, (e, a) in enumerate(zip(expected, actual, strict=True))
            for line in differences(e, a, f"{path}[{i}]")
        ]
    if _is_float(expected) and _is_float(actual):
        if math.isclose(expected, actual, rel_tol=RELATIVE, abs_tol=ABSOLUTE):
            return []
        rel = abs(actual - expected) / max(abs(expected), ABSOLUTE)
        return [f"{path}: expected {expected!r}, got {actual!r} (relative difference {rel:.2e})"]
    if expected != actual or type(expected) is not type(actual):
        return [f"{path}: expected {expected!r}, got {actual!r}"]
    return []


def test_ci_sweep_matches_its_expectation(tmp_path):
    expected = json.loads(EXPECTED.read_text())
    actual = run_ci_sweep(tmp_path / "ci.h5")
    diff = differences(expected["cases"], actual["cases"])
    assert not diff, (
        f"the CI sweep moved ({len(diff)} value(s) beyond rel {RELATIVE:g} / abs {ABSOLUTE:g}):\n"
        + "\n".join(diff)
        + "\nif the change is intended: PYTHONPATH=. python tests/regression/test_ci_sweep.py "
        "--regenerate"
    )


def test_differences_are_readable():
    expected = {"a": {"x": 1.0, "n": 2, "ok": True}, "b": [1.0, 2.0]}
    actual = {"a": {"x": 1.0 + 1e-9, "n": 3, "ok": True, "new": 0}, "b": [1.0, 2.1]}
    assert differences(expected, actual) == [
        "a.n: expected 2, got 3",
        "a.new: unexpected key (value 0)",
    ] + ["b[1]: expected 2.0, got 2.1 (relative difference 5.00e-02)"]


def _strip(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in VOLATILE}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def _is_float(value: Any) -> bool:
    return isinstance(value, float)  # JSON keeps 2.0 a float; integers compare exactly


def _regenerate() -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        actual = run_ci_sweep(Path(tmp) / "ci.h5")
    document = {
        "about": (
            "Expected `liaison sweep scenarios/ci/ci_sweep.yaml --json` (wall times removed); "
            "compared by tests/regression/test_ci_sweep.py within the tolerances below. "
            "Regenerate: PYTHONPATH=. python tests/regression/test_ci_sweep.py --regenerate"
        ),
        "tolerance": {"relative": RELATIVE, "absolute": ABSOLUTE},
        "cases": actual["cases"],
    }
    EXPECTED.write_text(json.dumps(document, indent=2) + "\n")
    print(f"wrote {EXPECTED}")


if __name__ == "__main__":
    if "--regenerate" not in sys.argv[1:]:
        sys.exit("usage: python tests/regression/test_ci_sweep.py --regenerate")
    _regenerate()
