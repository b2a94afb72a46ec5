"""Sweep files -> validated cases: a base scenario, fixed overrides (``set``) and axes over
scenario key paths; and, in a worker, a case back into a campaign (:func:`prepare_case`).

Each case is the base scenario's plain data with the ``set`` overrides, then the case's axis
values, then ``name``, ``monte_carlo.runs`` (the sweep's ``runs``, if given) and
``monte_carlo.seed`` (the case seed); that data is checked by the normal scenario reader and
``assemble_campaign``. An issue at or under an overridden key path is reported at the sweep
file's line of that value (with the case), any other at the base file's line. The schema is in
scenarios/README.md, "Sweep files".

A case travels to its worker as its scenario text (a YAML dump of its data, with a header saying
where it came from): :func:`prepare_case` reads it there, and ``liaison run`` on the same text
reproduces the case's numbers exactly.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml

from liaison_cli.campaign.budget import available_memory_bytes, campaign_size
from liaison_cli.campaign.setup import (
    CampaignSetup,
)
from liaison_cli.campaign.sweep import (
    SEED_MODES,
    SWEEP_MODES,
    SweepAxis,
    SweepCase,
    expand_sweep,
)
from liaison_cli.errors import Issue, LiaisonError, ScenarioError
from liaison_cli.scenario.assemble import assemble_campaign, campaign_parameters
from liaison_cli.scenario.checks import NAME_TEXT, Reader, describe, join_path, listing
from liaison_cli.scenario.yaml_reader import (
    load_scenario_text,
    parse_yaml,
    read_input_text,
    read_scenario_data,
)

_TOP_REQUIRED = ("name", "base", "axes")
_TOP_OPTIONAL = ("mode", "seed", "seeds", "runs", "set", "names")
_KEY = r"[A-Za-z_][A-Za-z0-9_]*"
#: A scenario key path: ``name(.name|[index])*``, e.g. ``links[0].ranging.method``.
KEY_PATH = re.compile(rf"{_KEY}(\[[0-9]+\])*(\.{_KEY}(\[[0-9]+\])*)*")
_TOKEN = re.compile(rf"({_KEY})|\[([0-9]+)\]")
#: Case names: letters, digits and ``_ . , = + -``, not starting with ``-`` (a CLI option).
CASE_NAME = re.compile(r"[A-Za-z0-9_.,=+][A-Za-z0-9_.,=+-]*")
#: Key paths a sweep sets itself: the case seed, and runs when the sweep gives them.
_SEED_PATH = "monte_carlo.seed"
_RUNS_PATH = "monte_carlo.runs"


@dataclass(frozen=True, slots=True, kw_only=True)
class Sweep:
    """A validated sweep file.

    Attributes
    ----------
    name : str
        The sweep's name (the default results file is ``<name>.h5``).
    path : Path
        The sweep file.
    text : str
        The sweep file's text.
    base_path : Path
        The base scenario file (``base``, relative to the sweep file).
    base_text : str
        Its text.
    mode : str
        ``product`` or ``zip``.
    seed : int
        The sweep seed (default: the base scenario's ``monte_carlo.seed``).
    seeds : str
        ``derived`` or ``common`` (campaign/sweep.py).
    runs : int | None
        Monte Carlo runs per case, when the sweep (or ``--runs``) sets them.
    fixed : tuple[tuple[str, Any], ...]
        The ``set`` overrides, applied to every case before its axis values.
    axes : tuple[SweepAxis, ...]
    cases : tuple[SweepCase, ...]
        In sweep order.
    case_texts : Mapping[str, str]
        Case name -> the case's scenario YAML (self-contained: ``liaison run`` reproduces it).
    case_runs : Mapping[str, int]
        Case name -> its Monte Carlo runs.
    case_memory_bytes : Mapping[str, int]
        Case name -> the estimated peak memory of its campaign, bytes (campaign/budget.py).
    """

    name: str
    path: Path
    text: str
    base_path: Path
    base_text: str
    mode: str
    seed: int
    seeds: str
    runs: int | None
    fixed: tuple[tuple[str, Any], ...]
    axes: tuple[SweepAxis, ...]
    cases: tuple[SweepCase, ...]
    case_texts: Mapping[str, str] = field(repr=False)
    case_runs: Mapping[str, int]
    case_memory_bytes: Mapping[str, int] = field(default_factory=dict, repr=False)

    def case(self, name: str) -> SweepCase:
        """Return the case called ``name``; KeyError if there is none."""
        for case in self.cases:
            if case.name == name:
                return case
        raise KeyError(name)

    def check_memory(self, names: Sequence[str], workers: int) -> None:
        """Raise ScenarioError when ``workers`` of the cases ``names`` at once (the largest
        ones) need more memory than this machine has available.

        With more than one worker the campaigns come back to this process as data
        (campaign/executors.py) and it holds each while it writes it: one more campaign, the
        largest, is counted for that."""
        sizes = sorted((self.case_memory_bytes.get(n, 0) for n in names), reverse=True)
        needed = sum(sizes[: max(1, workers)])
        returned = workers > 1 and len(sizes) > 1
        if returned:
            needed += sizes[0]  # the result the sweep process receives and writes
        available = available_memory_bytes()
        if available is None or needed <= available:
            return
        raise ScenarioError(
            [
                Issue(
                    "runs",
                    f"cases that fit in the memory available ({available / 2**30:.1f} GiB) "
                    f"{min(workers, len(sizes))} at a time"
                    + (", plus the largest result as it is written" if returned else ""),
                    f"about {needed / 2**30:.3g} GiB",
                    None,
                    str(self.path),
                    "run fewer cases at once (--workers), fewer runs (--runs), or shorten the "
                    "arc or lengthen the cadence of the largest cases",
                )
            ]
        )

    def fingerprint(self, name: str) -> str:
        """Return the SHA-256 of a case's scenario text (which holds its seed and runs).

        Two cases with the same fingerprint compute the same numbers: a results file keeps it
        per case, and a rerun skips a case whose stored fingerprint matches.
        """
        return case_fingerprint(self.case_texts[name])

    def select(self, names: Sequence[str]) -> tuple[SweepCase, ...]:
        """Return the cases named (all when ``names`` is empty), in sweep order.

        Raises
        ------
        ScenarioError
            For a name that is not a case of the sweep (with a did-you-mean).
        """
        known = [case.name for case in self.cases]
        issues = []
        for name in names:
            if name not in known:
                close = difflib.get_close_matches(name, known, n=1)
                issues.append(
                    Issue(
                        "--case",
                        f"a case of sweep '{self.name}': {listing(tuple(known))}",
                        repr(name),
                        file=str(self.path),
                        hint=f"did you mean '{close[0]}'?" if close else None,
                    )
                )
        if issues:
            raise ScenarioError(issues)
        wanted = set(names)
        return tuple(case for case in self.cases if not wanted or case.name in wanted)


def is_sweep_file(path: str | Path) -> bool:
    """Return True if ``path`` reads as a sweep file (top-level ``base`` and ``axes``, no
    ``spacecraft``), False otherwise, unreadable or invalid YAML included (the scenario reader
    then reports what is wrong)."""
    try:
        data, _ = parse_yaml(read_input_text(Path(path), "sweep"), str(path), "sweep")
    except ScenarioError:
        return False
    return isinstance(data, dict) and {"base", "axes"} <= set(data) and "spacecraft" not in data


def load_sweep(path: str | Path, *, runs: int | None = None, seed: int | None = None) -> Sweep:
    """Read a sweep file, expand its cases and validate each; raise one ScenarioError.

    Parameters
    ----------
    path : str | Path
        The sweep YAML file.
    runs : int, optional
        Monte Carlo runs per case, replacing the sweep's ``runs`` (``--runs``).
    seed : int, optional
        The sweep seed, replacing the sweep's ``seed`` (``--seed``).

    Returns
    -------
    Sweep

    Raises
    ------
    ScenarioError
        Listing every problem: in the sweep file (file, line, key path), or in a case (at the
        sweep file's line of the overriding value, or the base file's line otherwise).
    """
    path = Path(path)
    file = str(path)
    text = _read_text(path, "sweep")
    data, lines = parse_yaml(text, file, "sweep")
    r = Reader(file)
    r.lines.update(lines)
    top = r.mapping(data, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    if top is None:
        raise ScenarioError(r.issues, more=r.more_issues)
    name = r.text(top, "", "name", "a name of letters, digits, '_', '-' or '.'", NAME_TEXT)
    mode = r.choice(top, "", "mode", SWEEP_MODES) if "mode" in top else "product"
    seeds = r.choice(top, "", "seeds", SEED_MODES) if "seeds" in top else "derived"
    sweep_seed = _integer(r, top, "seed", "an integer >= 0 (the sweep seed)", 0)
    sweep_runs = _integer(r, top, "runs", "an integer >= 1 (Monte Carlo runs per case)", 1)
    base_path = _read_base(r, top, path)
    fixed = _read_fixed(r, top.get("set"))
    axes = _read_axes(r, top.get("axes"))
    names = _read_names(r, top.get("names"))
    if runs is not None:
        sweep_runs = runs
    if seed is not None:
        sweep_seed = seed
    for key_path, _ in fixed:
        _check_reserved(r, join_path("set", key_path), key_path, sweep_runs)
    for axis in axes or ():
        _check_reserved(r, join_path("axes", axis.key_path), axis.key_path, sweep_runs)
    if r.issues or None in (name, mode, seeds, base_path, fixed, axes):
        raise ScenarioError(sorted(r.issues, key=lambda issue: issue.line or 0), more=r.more_issues)

    base_file = str(base_path)
    base_text = _read_text(base_path, "base scenario")
    base_data, base_lines = parse_yaml(base_text, base_file)
    if not isinstance(base_data, dict):
        raise ScenarioError(
            [Issue("", "a mapping of scenario keys", describe(base_data), 1, base_file)]
        )
    if sweep_seed is None:
        base_mc = base_data.get("monte_carlo")
        base_seed = base_mc.get("seed", 0) if isinstance(base_mc, dict) else 0
        sweep_seed = base_seed if isinstance(base_seed, int) and base_seed >= 0 else 0
    try:
        cases = expand_sweep(axes, mode=mode, sweep_seed=sweep_seed, seeds=seeds, names=names)
    except ValueError as exc:
        where = "names" if names is not None and "names" in str(exc) else "axes"
        raise ScenarioError(
            [Issue(where, "cases with unique names", str(exc), r.lines.get(where), file)]
        ) from None
    for case in cases:
        if not CASE_NAME.fullmatch(case.name):
            r.add(
                "names" if names is not None else "axes",
                "case names of letters, digits and '_ . , = + -' (not starting with '-')",
                repr(case.name),
                "give `names:`, or label the values: `key.path: {label: value, ...}`",
            )
    if r.issues:
        raise ScenarioError(r.issues, more=r.more_issues)

    texts: dict[str, str] = {}
    case_runs: dict[str, int] = {}
    case_memory: dict[str, int] = {}
    issues: list[Issue] = []
    for case in cases:
        where = _override_lines(r, fixed, axes, case, sweep_runs)
        case_data = copy.deepcopy(base_data)
        bad = False
        for key_path, value in (*fixed, *case.overrides):
            problem = _apply(case_data, key_path, value)
            if problem is not None:
                expected, got, hint = problem
                line = where[key_path][0]
                r.add(
                    join_path("axes" if where[key_path][1] else "set", key_path),
                    expected,
                    got,
                    hint,
                    line,
                )
                bad = True
        if bad:
            continue
        if "name" not in dict((*fixed, *case.overrides)):
            case_data["name"] = f"{name}:{case.name}"
        monte_carlo = case_data.setdefault("monte_carlo", {})
        if isinstance(monte_carlo, dict):  # else the reader reports it
            if sweep_runs is not None:
                monte_carlo["runs"] = sweep_runs
            monte_carlo["seed"] = case.seed
        case_text = _case_text(name, case, base_path.name, fixed, sweep_runs, case_data)
        try:
            scenario = read_scenario_data(
                case_data, text=case_text, file=base_file, lines=base_lines
            )
            setup, _ = assemble_campaign(scenario)
        except ScenarioError as exc:
            issues.extend(_remap(exc.issues, case.name, where, file))
            continue
        if parse_yaml(case_text, file)[0] != case_data:  # what the worker will read
            raise LiaisonError(
                f"case {case.name!r} of {file}: its scenario does not survive a YAML round trip; "
                "please report this"
            )
        texts[case.name] = case_text
        case_runs[case.name] = setup.monte_carlo.n_runs
        case_memory[case.name] = campaign_size(setup).memory_bytes
    issues = list(r.issues) + _unique(issues)
    if issues:
        raise ScenarioError(sorted(issues, key=lambda i: (i.file != file, i.line or 0)))
    return Sweep(
        name=name,
        path=path,
        text=text,
        base_path=base_path,
        base_text=base_text,
        mode=mode,
        seed=int(sweep_seed),
        seeds=seeds,
        runs=sweep_runs,
        fixed=fixed,
        axes=axes,
        cases=cases,
        case_texts=MappingProxyType(texts),
        case_runs=MappingProxyType(case_runs),
        case_memory_bytes=MappingProxyType(case_memory),
    )


def prepare_case(payload: tuple[str, str]) -> tuple[CampaignSetup, dict[str, Any]]:
    """Return the campaign of one case and what its results file needs (runs in a worker).

    Parameters
    ----------
    payload : tuple[str, str]
        ``(case scenario text, source name for messages)``: ``Sweep.case_texts[name]``.

    Returns
    -------
    setup : CampaignSetup
    extra : dict
        ``store_every_s`` (s), ``resolved_parameters`` (JSON-ready), ``scenario_text``,
        ``fingerprint`` (:meth:`Sweep.fingerprint` of the text) and ``scenario_fingerprint``
        (``Scenario.fingerprint``, as ``liaison run`` stores it).
    """
    text, source = payload
    scenario = load_scenario_text(text, source)
    setup, store_every_s = assemble_campaign(scenario)
    return setup, {
        "fingerprint": case_fingerprint(text),
        "store_every_s": store_every_s,
        "resolved_parameters": campaign_parameters(scenario, setup),
        "scenario_text": text,
        "scenario_fingerprint": scenario.fingerprint,
    }


def case_fingerprint(text: str) -> str:
    """Return the SHA-256 (hex) of a case's scenario text."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def parse_key_path(text: str) -> tuple[str | int, ...] | None:
    """Return the parts of a key path (``"links[0].cadence_s"`` -> ``("links", 0,
    "cadence_s")``), or None if ``text`` is not one."""
    if not isinstance(text, str) or not KEY_PATH.fullmatch(text):
        return None
    return tuple(name if name else int(index) for name, index in _TOKEN.findall(text))


def value_label(key_path: str, value: Any) -> str:
    """Return the default label of an axis value: ``<last key>=<value>``, e.g.
    ``measurements=range_rate``, ``cadence_s=600``."""
    key = re.sub(r"\[[0-9]+\]", "", key_path).rsplit(".", 1)[-1]
    return f"{key}={_value_text(value)}"


# --------------------------------------------------------------------------- helpers


def _read_text(path: Path, what: str) -> str:
    return read_input_text(path, what)


def _integer(r: Reader, m: dict, key: str, expected: str, low: int) -> int | None:
    if key not in m:
        return None
    value = m[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        r.add(key, expected, describe(value))
    elif value != int(value) or value < low:
        r.add(key, expected, repr(value))
    else:
        return int(value)
    return None


def _read_base(r: Reader, top: dict, sweep_path: Path) -> Path | None:
    value = top.get("base")
    if not isinstance(value, str) or not value.strip():
        if "base" in top:
            r.add("base", "a scenario file path, relative to the sweep file", describe(value))
        return None
    base = (sweep_path.parent / value).resolve() if not Path(value).is_absolute() else Path(value)
    if not base.is_file():
        r.add(
            "base",
            "an existing scenario file (relative to the sweep file)",
            f"{value!r}: no file {base}",
        )
        return None
    return base


def _read_fixed(r: Reader, value: Any) -> tuple[tuple[str, Any], ...] | None:
    if value is None:
        return ()
    if not isinstance(value, dict) or not value:
        r.add("set", "a mapping of scenario key paths to values", describe(value))
        return None
    out = []
    for key_path, item in value.items():
        if parse_key_path(key_path) is None:
            r.add(
                join_path("set", key_path),
                "a scenario key path, e.g. links[0].cadence_s",
                repr(key_path),
            )
            continue
        out.append((key_path, item))
    return tuple(out) if len(out) == len(value) else None


def _read_axes(r: Reader, value: Any) -> tuple[SweepAxis, ...] | None:
    example = "e.g. `bias.strategy: [neglected, estimated]`"
    if not isinstance(value, dict) or not value:
        r.add(
            "axes",
            f"a non-empty mapping of scenario key paths to lists of values ({example})",
            describe(value),
        )
        return None
    axes = []
    for key_path, values in value.items():
        where = join_path("axes", key_path)
        if parse_key_path(key_path) is None:
            r.add(where, "a scenario key path, e.g. links[0].cadence_s", repr(key_path))
            continue
        if isinstance(values, list) and values:
            labels = tuple(value_label(key_path, v) for v in values)
            axes.append(SweepAxis(key_path=key_path, values=tuple(values), labels=labels))
        elif isinstance(values, dict) and values:
            axes.append(
                SweepAxis(
                    key_path=key_path,
                    values=tuple(values.values()),
                    labels=tuple(str(label) for label in values),
                )
            )
        else:
            r.add(
                where,
                f"a non-empty list of values, or a mapping label -> value ({example})",
                describe(values),
            )
    return tuple(axes) if len(axes) == len(value) else None


def _read_names(r: Reader, value: Any) -> tuple[str, ...] | None:
    if value is None:
        return None
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        r.add("names", "a list of case names, one per case in sweep order", describe(value))
        return None
    return tuple(value)


def _check_reserved(r: Reader, where: str, key_path: str, sweep_runs: int | None) -> None:
    if key_path == _SEED_PATH or key_path.startswith(("monte_carlo.seed", "monte_carlo[")):
        r.add(
            where,
            "a key path the sweep does not set itself",
            repr(key_path),
            "the case seeds come from the sweep's `seed:` (and `seeds:`)",
        )
    elif key_path == "monte_carlo" or (key_path == _RUNS_PATH and sweep_runs is not None):
        r.add(
            where,
            "a key path the sweep does not set itself",
            repr(key_path),
            "the sweep's `runs:` (or --runs) sets monte_carlo.runs of every case",
        )


def _override_lines(
    r: Reader,
    fixed: tuple[tuple[str, Any], ...],
    axes: tuple[SweepAxis, ...],
    case: SweepCase,
    sweep_runs: int | None,
) -> dict[str, tuple[int | None, bool]]:
    """Return overridden key path -> (line of its value in the sweep file, is an axis)."""
    out: dict[str, tuple[int | None, bool]] = {}
    for key_path, _ in fixed:
        out[key_path] = (r.lines.get(join_path("set", key_path)), False)
    for axis, index in zip(axes, case.value_indices, strict=True):
        key_path = axis.key_path
        where = join_path("axes", key_path)
        item = join_path(where, index) if join_path(where, index) in r.lines else None
        if item is None:  # the labelled form: axes.<path>.<label>
            item = f"{where}.{axis.labels[index]}"
        out[key_path] = (r.lines.get(item, r.lines.get(where)), True)
    out[_SEED_PATH] = (r.lines.get("seed"), False)
    if sweep_runs is not None:
        out[_RUNS_PATH] = (r.lines.get("runs"), False)
    return out


def _apply(data: dict, key_path: str, value: Any) -> tuple[str, str, str | None] | None:
    """Set ``key_path`` in ``data`` to a copy of ``value``; return (expected, got, hint) if the
    path cannot be followed in the base scenario.

    A missing mapping key is created (the scenario reader then checks it, with a did-you-mean
    for an unknown key); a list index must exist.
    """
    parts = parse_key_path(key_path)
    node: Any = data
    walked = ""
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(part, int):
            if not isinstance(node, list):
                return (
                    f"{walked} to be a list (the base scenario has {describe(node)})",
                    f"an index [{part}]",
                    None,
                )
            if part >= len(node):
                return (
                    f"an index below {len(node)} ({walked} has {len(node)} items)",
                    f"[{part}]",
                    None,
                )
        else:
            if not isinstance(node, dict):
                return (
                    f"{walked or 'the scenario'} to be a mapping (the base scenario has "
                    f"{describe(node)})",
                    f"the key '{part}'",
                    None,
                )
            if part not in node and not last:
                if isinstance(parts[depth + 1], int):
                    close = difflib.get_close_matches(part, list(node), n=1)
                    return (
                        f"a list '{part}' in the base scenario to index",
                        "no such key",
                        f"did you mean '{close[0]}'?" if close else None,
                    )
                node[part] = {}
        if last:
            node[part] = copy.deepcopy(value)
            return None
        node = node[part]
        walked = join_path(walked, part)
    return None


def _remap(
    issues: Sequence[Issue], case_name: str, where: dict[str, tuple[int | None, bool]], file: str
) -> list[Issue]:
    """Move each case issue at or under an overridden key path to the sweep file's line."""
    out = []
    for issue in issues:
        path = issue.key_path
        owner = max(
            (k for k in where if path == k or path.startswith((k + ".", k + "["))),
            key=len,
            default=None,
        )
        hint = f"sweep case '{case_name}'"
        below = [k for k in where if not path or k.startswith((path + ".", path + "["))]
        if owner is not None:
            line = where[owner][0]
            out.append(Issue(path, issue.expected, issue.got, line, file, _join(issue.hint, hint)))
        elif below:  # e.g. a link's mapping-level issue where the sweep changed one key
            out.append(
                Issue(
                    path,
                    issue.expected,
                    issue.got,
                    issue.line,
                    issue.file,
                    _join(issue.hint, f"{hint} of {file} sets {below[0]}"),
                )
            )
        else:
            out.append(issue)  # a problem of the base scenario itself: the same in every case
    return out


def _join(*hints: str | None) -> str:
    return "; ".join(h for h in hints if h)


def _unique(issues: list[Issue]) -> list[Issue]:
    """Drop repeats: a base-scenario issue appears once, not once per case."""
    seen = set()
    out = []
    for issue in issues:
        key = (issue.key_path, issue.expected, issue.got, issue.file, issue.line)
        if key not in seen:
            seen.add(key)
            out.append(issue)
    return out


def _value_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list):
        return "+".join(_value_text(v) for v in value)
    if isinstance(value, dict):
        return "+".join(f"{k}={_value_text(v)}" for k, v in value.items())
    if value is None:
        return "null"
    return str(value)


def _case_text(
    sweep_name: str,
    case: SweepCase,
    base_name: str,
    fixed: tuple[tuple[str, Any], ...],
    runs: int | None,
    data: dict,
) -> str:
    """Return the self-contained scenario YAML of a case: a header, then its data."""

    def show(value: Any) -> str:
        return (
            yaml.safe_dump(value, default_flow_style=True, width=10_000)
            .strip()
            .removesuffix("\n...")
        )

    header = [
        f"# Case '{case.name}' of sweep '{sweep_name}': the base scenario {base_name} with",
        *(f"#   {key_path} = {show(value)}" for key_path, value in (*fixed, *case.overrides)),
        f"#   monte_carlo.seed = {case.seed} (the case seed)"
        + (f", monte_carlo.runs = {runs}" if runs is not None else ""),
        "# `liaison run` on this file reproduces the case's numbers.",
    ]
    body = yaml.safe_dump(
        data, sort_keys=False, default_flow_style=None, allow_unicode=True, width=100
    )
    return "\n".join(header) + "\n" + body


__all__ = [
    "CASE_NAME",
    "KEY_PATH",
    "Sweep",
    "case_fingerprint",
    "load_sweep",
    "parse_key_path",
    "prepare_case",
    "value_label",
]
