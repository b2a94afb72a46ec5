"""Limits of an input file (issue 10's reproducers): each pathological file is refused at once
with one located issue, never an uncaught exception, a minute of work or a GB of memory."""

from __future__ import annotations

import resource
import time
from pathlib import Path

import pytest

from liaison_cli.errors import ScenarioError
from liaison_cli.scenario import load_scenario, load_scenario_text
from liaison_cli.scenario.checks import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_ISSUES,
    MAX_KEYS,
    MAX_NODES,
    MAX_NUMBER_CHARS,
    MAX_TEXT_CHARS,
)

REPO = Path(__file__).resolve().parents[3]
BASELINE = (REPO / "scenarios" / "paper" / "baseline.yaml").read_text()


def _refused(text: str, seconds: float = 5.0):
    start = time.perf_counter()
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, source="f.yaml")
    assert time.perf_counter() - start < seconds
    message = str(info.value)
    assert "Traceback" not in message and len(message) < 2_000, message[:300]
    return info.value.issues


def test_nesting_deeper_than_the_limit_is_one_issue_not_a_recursion_error():
    """~450 nested lists used to end in RecursionError inside PyYAML's composer."""
    deep = 5 * MAX_DEPTH
    (issue,) = _refused(f"name: x\nextra: {'[' * deep}{']' * deep}\n")
    assert f"at most {MAX_DEPTH} deep" in issue.expected and issue.line == 2


def test_nesting_at_the_limit_is_read():
    """The limit counts every level, the top mapping and the innermost value included: the top
    mapping, MAX_DEPTH - 2 lists and a number parse (and are then an unknown key, an ordinary
    issue)."""
    depth = MAX_DEPTH - 2
    issues = _refused(BASELINE + f"extra: {'[' * depth}1{']' * depth}\n")
    assert [i.key_path for i in issues] == ["extra"]


@pytest.mark.parametrize("character", ["\x00", "\x07", "\x1b", "\ufffe"])
def test_a_control_character_is_located_by_line_and_code_point(character):
    """yaml.reader.ReaderError is not a MarkedYAMLError and used to escape as a traceback."""
    text = BASELINE.replace("name: paper-baseline", f"name: pa{character}per")
    (issue,) = _refused(text)
    line = BASELINE[: BASELINE.index("name: paper-baseline")].count("\n") + 1
    assert issue.line == line and f"U+{ord(character):04X}" in issue.got


def test_an_integer_of_5000_digits_is_refused_by_its_length():
    """int() refuses more than 4,300 digits (ValueError) and float() more than ~309."""
    text = BASELINE.replace("duration_s: 1209600.0", "duration_s: " + "9" * 5000)
    (issue,) = _refused(text)
    assert issue.key_path == "duration_s" and f"{MAX_NUMBER_CHARS} characters" in issue.expected


def test_billion_laughs_stops_at_the_node_limit_in_little_time_and_memory():
    """Nine levels of nine aliases: 9**9 = 387 million values once expanded, from 800 bytes
    (the issue's 5.9 kB file took 114 s and 1.6 GB)."""
    lines = ["l0: &l0 [x, x, x, x, x, x, x, x, x]"]
    for level in range(1, 10):
        lines.append(f"l{level}: &l{level} [" + ", ".join([f"*l{level - 1}"] * 9) + "]")
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    (issue,) = _refused("\n".join(lines) + "\n", seconds=5.0)
    grown_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert f"{MAX_NODES:,} values" in issue.expected
    assert grown_kb < 200_000  # KiB on Linux: far below the 1.6 GB of the unbounded expansion


def test_twenty_thousand_keys_are_refused_quickly():
    """20,000 unknown keys took over 30 s (each new issue was compared with every earlier one)."""
    text = BASELINE + "".join(f"k{i}: 1\n" for i in range(20_000))
    (issue,) = _refused(text, seconds=5.0)
    assert f"{MAX_KEYS:,} keys" in issue.expected and issue.got == "20,010 keys"


def test_many_problems_are_listed_up_to_the_limit_and_counted_beyond():
    text = BASELINE + "".join(f"k{i}: 1\n" for i in range(MAX_ISSUES + 50))
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, source="f.yaml")
    assert len(info.value.issues) == MAX_ISSUES and info.value.more == 50
    assert "and 50 more problems" in str(info.value)


def test_a_100_kb_string_is_not_echoed():
    text = BASELINE.replace("name: paper-baseline", "name: " + "a" * 100_000)
    (issue,) = _refused(text)
    assert issue.key_path == "name" and f"{MAX_TEXT_CHARS:,} characters" in issue.expected


def test_a_long_bad_string_is_quoted_cut():
    """A bad value below the length limit is quoted in its first characters, with its length."""
    text = BASELINE.replace("system: earth_moon", "system: " + "q" * 5_000)
    issues = _refused(text)
    (issue,) = [i for i in issues if i.key_path == "dynamics.system"]
    assert "(5,000 characters)" in issue.got and len(issue.got) < 200


def test_a_file_larger_than_the_limit_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text(BASELINE + "#" * (MAX_FILE_BYTES + 1) + "\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    (issue,) = info.value.issues
    assert issue.file == str(path) and "bytes" in issue.got


def test_invalid_utf8_names_the_line(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(BASELINE.replace("paper-baseline", "papér").encode("latin-1"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    (issue,) = info.value.issues
    assert issue.line == 5 and "not UTF-8" in issue.got


def test_a_directory_is_not_a_scenario(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    assert info.value.issues[0].got == "a directory"
