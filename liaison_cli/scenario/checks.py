"""The checking toolkit shared by the scenario readers: key paths, lines and issue collection.

:class:`Reader` turns a ``yaml.compose`` node tree into plain data with a line per key path
(guarding PyYAML's quirks), then checks values against a schema, collecting every problem as
an :class:`~liaison_cli.errors.Issue`.  ``yaml_reader.py`` (the top level, spacecraft) and
``links_reader.py`` (the ``links:`` section) both use it.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable
from typing import Any

import yaml

from liaison_cli.errors import Issue
from liaison_cli.scenario.model import nearest_line

# YAML 1.1 wants a dot and a signed exponent in a float; `1e-3` and `5737.4e3` resolve as
# strings (yaml/pyyaml#173).  A plain (unquoted) scalar of this shape is read as a float.
_FLOAT_TEXT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")
_CORE_TAG = "tag:yaml.org,2002:"

#: Names of spacecraft and links: letters, digits, '_', '-' and '.'.
NAME_TEXT = re.compile(r"[A-Za-z0-9_.-]+")

#: Sentinel for an absent key (``None`` is a value: YAML's null).
MISSING = object()

# Limits of one input file (issue 10): far above any real scenario (the paper baseline is 5 kB,
# depth 6, about 300 nodes), far below what exhausts time or memory. docs/design/inputs.md.
#: Largest file read, bytes.
MAX_FILE_BYTES = 256_000
#: Deepest nesting of mappings and lists.
MAX_DEPTH = 64
#: Most nodes (values, keys, collections) once aliases are expanded ("billion laughs").
MAX_NODES = 100_000
#: Most keys in one mapping (a scenario section has at most a few dozen).
MAX_KEYS = 1_000
#: Longest string value or key, characters.
MAX_TEXT_CHARS = 10_000
#: Most problems collected from one file; the rest are counted (Reader.more_issues).
MAX_ISSUES = 100
#: Longest number written in the file, characters (Python refuses int() beyond 4,300 digits,
#: and float() of an integer beyond about 309 digits).
MAX_NUMBER_CHARS = 100
# A plain scalar that starts like a number: it must fit MAX_NUMBER_CHARS.
_NUMBER_START = re.compile(r"[-+]?(\.?[0-9])")


# Ranges of the quantities a navigation scenario describes (issue 10's fuzz: 1e300 m initial
# errors, 1 s/s clock drifts and 1e-300 m reference distances were accepted and ended in NaN).
# Far beyond any mission, inside what the filter's float64 arithmetic can carry.
#: Largest position error, sigma or bias, m: 100,000 km, a quarter of the Earth-Moon distance.
MAX_POSITION_M = 1.0e8
#: Largest velocity error, sigma or bias, m/s.
MAX_VELOCITY_M_S = 1.0e3
#: Largest clock offset or its sigma, s (c x 1 s is 300,000 km).
MAX_CLOCK_OFFSET_S = 1.0
#: Largest clock drift or its sigma, s/s.
MAX_CLOCK_DRIFT = 1.0e-3
#: Smallest reference distance of a link-budget quantity, m.
MIN_REFERENCE_DISTANCE_M = 1.0


def within(low: float, high: float, *, low_open: bool = False) -> Callable[[float], bool]:
    """A check ``low <= x <= high`` (``low < x`` with ``low_open``) for :meth:`Reader.number`."""
    if low_open:
        return lambda x: low < x <= high
    return lambda x: low <= x <= high


class LimitExceeded(Exception):
    """A file goes beyond one of the limits above; reading it stops at once (the reader turns
    this into the single issue it carries)."""

    def __init__(self, issue: Issue):
        super().__init__(issue.format())
        self.issue = issue


def join_path(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    if key == "":  # an empty key (`"": x`) is shown as such, not as its parent
        key = '""'
    return f"{path}.{key}" if path else key


#: Characters of a value quoted in a message; a longer one is cut (issue 10: a 100 kB string
#: used to be echoed whole).
QUOTE_CHARS = 60


def quote(text: str) -> str:
    """Return ``repr(text)``, cut to about QUOTE_CHARS characters with its length stated."""
    if len(text) <= QUOTE_CHARS:
        return repr(text)
    return f"{text[:QUOTE_CHARS]!r}... ({len(text):,} characters)"


def describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"{value} (a boolean)"
    if isinstance(value, str):
        return f"{quote(value)} (a string)"
    if isinstance(value, dict):
        keys = list(value)
        shown = ", ".join(quote(str(k)) for k in keys[:8]) or "(none)"
        more = f" and {len(keys) - 8:,} more" if len(keys) > 8 else ""
        return f"a mapping with keys {shown}{more}"
    if isinstance(value, list):
        return f"a list of {len(value)} item{'s' if len(value) != 1 else ''}"
    return repr(value)


def listing(options: tuple[str, ...]) -> str:
    return ", ".join(f"'{o}'" for o in options)


class Reader:
    """Collects issues for one file; knows the line of every key path."""

    def __init__(self, file: str):
        self.file = file
        self.lines: dict[str, int] = {}
        self.issues: list[Issue] = []
        self._places: set[str] = set()
        self._nodes = 0
        #: Problems found beyond MAX_ISSUES, counted and not kept.
        self.more_issues = 0

    def add(
        self, path: str, expected: str, got: str, hint: str | None = None, line: int | None = None
    ) -> None:
        if path in self._places:
            return  # one issue per place: the first found (a refused value reads as null later)
        self._places.add(path)
        if len(self.issues) >= MAX_ISSUES:
            self.more_issues += 1
            return
        line = nearest_line(self.lines, path) if line is None else line
        self.issues.append(Issue(path, expected, got, line, self.file, hint))

    def _limit(self, path: str, expected: str, got: str, line: int) -> LimitExceeded:
        return LimitExceeded(Issue(path, expected, got, line, self.file))

    def plain(
        self, node: yaml.Node, path: str, loader: yaml.SafeLoader, active: frozenset[int]
    ) -> Any:
        """Return a node as plain data, recording lines and refusing what YAML lets slip.

        Raises
        ------
        LimitExceeded
            Beyond MAX_NODES nodes once aliases are expanded, or for a string longer than
            MAX_TEXT_CHARS or a number longer than MAX_NUMBER_CHARS.
        """
        line = node.start_mark.line + 1
        self._nodes += 1
        if self._nodes > MAX_NODES:
            raise self._limit(
                "",
                f"at most {MAX_NODES:,} values once YAML aliases are expanded",
                "more (nested aliases expand exponentially: write the values out, or use fewer "
                "aliases)",
                line,
            )
        if isinstance(node, yaml.ScalarNode):
            if len(node.value) > MAX_TEXT_CHARS:
                raise self._limit(
                    path,
                    f"a value of at most {MAX_TEXT_CHARS:,} characters",
                    f"{len(node.value):,} characters",
                    line,
                )
            if (
                node.style is None
                and len(node.value) > MAX_NUMBER_CHARS
                and _NUMBER_START.match(node.value)
            ):
                raise self._limit(
                    path,
                    f"a number of at most {MAX_NUMBER_CHARS} characters (write 1e300, not its "
                    "digits)",
                    f"{quote(node.value)}",
                    line,
                )
        self.lines.setdefault(path, line)
        if id(node) in active:
            self.add(path, "data without self-referencing aliases", "an alias to its own parent")
            return None
        active = active | {id(node)}
        if isinstance(node, yaml.SequenceNode):
            items = enumerate(node.value)
            return [self.plain(item, join_path(path, i), loader, active) for i, item in items]
        if isinstance(node, yaml.MappingNode):
            if len(node.value) > MAX_KEYS:
                raise self._limit(
                    path,
                    f"a mapping of at most {MAX_KEYS:,} keys",
                    f"{len(node.value):,} keys",
                    line,
                )
            out: dict[str, Any] = {}
            for key_node, value_node in node.value:
                line = key_node.start_mark.line + 1
                if not isinstance(key_node, yaml.ScalarNode):
                    self.add(path, "plain text keys", "a list or mapping used as a key", line=line)
                    continue
                key = key_node.value  # the key as written: `no:` is the key 'no', not False
                if key in out:  # PyYAML keeps the last silently (yaml/pyyaml#165)
                    hint = f"first given on line {self.lines[join_path(path, key)]}"
                    self.add(join_path(path, key), "each key once", f"'{key}' again", hint, line)
                    continue
                self.lines[join_path(path, key)] = line
                out[key] = self.plain(value_node, join_path(path, key), loader, active)
            return out
        tag = node.tag.removeprefix(_CORE_TAG)
        if tag == "str" and node.style is None and _FLOAT_TEXT.fullmatch(node.value):
            return float(node.value)
        if tag == "timestamp":
            return node.value  # kept as written, e.g. epoch_tdb, and checked by its reader
        if node.tag.startswith(_CORE_TAG) and tag in ("null", "bool", "int", "float", "str"):
            try:
                return loader.construct_object(node)
            except (ValueError, KeyError, TypeError, yaml.YAMLError):  # `!!int abc`
                self.add(path, f"a valid {tag} for the tag !!{tag}", quote(node.value))
                return None
        self.add(path, "a plain YAML value", f"the tag {node.tag}")
        return None

    def mapping(
        self,
        value: Any,
        path: str,
        required: tuple[str, ...],
        optional: tuple[str, ...] = (),
        missing_expected: str = "a value (the key is required)",
    ) -> dict | None:
        """Check a mapping's keys: unknown keys get a did-you-mean, missing ones are reported."""
        valid = required + optional
        if not isinstance(value, dict):
            self.add(path, f"a mapping with the keys {listing(valid)}", describe(value))
            return None
        missing = [key for key in required if key not in value]
        for key in value:
            if key in valid:
                continue
            close = difflib.get_close_matches(key, valid, n=1)
            if close and close[0] in missing:
                missing.remove(close[0])  # one issue for a misspelling, not two
            hint = f"did you mean '{close[0]}'?" if close else None
            expected = f"one of the keys {listing(valid)}"
            self.add(join_path(path, key), expected, f"unknown key {quote(key)}", hint)
        for key in missing:
            self.add(join_path(path, key), missing_expected, "missing")
        return value

    def number(
        self,
        container: dict | list,
        path: str,
        key: str | int,
        expected: str,
        ok: Callable[[float], bool] = math.isfinite,
    ) -> float | None:
        """Return ``container[key]`` as a float if it is a finite number passing ``ok``."""
        value = container.get(key, MISSING) if isinstance(container, dict) else container[key]
        if value is MISSING:
            return None
        where = join_path(path, key)
        if isinstance(value, bool):  # isinstance(True, int) is true
            hint = "YAML reads true/false/yes/no/on/off as booleans"
            self.add(where, expected, describe(value), hint)
        elif not isinstance(value, int | float):
            hint = (
                "write a bare number in the unit the key names" if isinstance(value, str) else None
            )
            self.add(where, expected, describe(value), hint)
        elif not (math.isfinite(value) and ok(float(value))):
            self.add(where, expected, repr(value))
        else:
            return float(value)
        return None

    def choice(
        self,
        container: dict | list,
        path: str,
        key: str | int,
        options: tuple[str, ...],
        expected: str | None = None,
    ) -> str | None:
        """Return ``container[key]`` if it is one of ``options`` (exact spelling).

        ``expected`` replaces the default "one of 'a', 'b'" description of the issue.
        """
        value = container.get(key, MISSING) if isinstance(container, dict) else container[key]
        if value is MISSING:
            return None
        if isinstance(value, str) and value in options:
            return value
        lowered = {o.lower(): o for o in options}
        close = difflib.get_close_matches(str(value).lower(), lowered, n=1)
        hint = f"did you mean '{lowered[close[0]]}'?" if close else None
        expected = expected or f"one of {listing(options)}"
        self.add(join_path(path, key), expected, describe(value), hint)
        return None

    def boolean(self, m: dict, path: str, key: str) -> bool | None:
        """Return ``m[key]`` if it is a boolean (YAML ``true``/``false``); None if absent."""
        value = m.get(key, MISSING)
        if value is MISSING:
            return None
        if isinstance(value, bool):
            return value
        self.add(join_path(path, key), "true or false", describe(value))
        return None

    def text(self, m: dict, path: str, key: str, expected: str, pattern: re.Pattern) -> str | None:
        """Return ``m[key]`` if it is a string matching ``pattern``."""
        value = m.get(key, MISSING)
        if value is MISSING:
            return None
        if isinstance(value, str) and pattern.fullmatch(value):
            return value
        self.add(join_path(path, key), expected, describe(value))
        return None
