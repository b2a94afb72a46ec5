"""YAML -> Scenario: line marks, key paths, unit-suffixed keys, and every problem at once.

Two passes.  :meth:`Reader.plain` converts the node tree of ``yaml.compose`` (SafeLoader)
into plain Python data and a map from key path to line, guarding PyYAML's quirks; the
``_read_*`` functions then check that data against the schema (scenarios/README.md).  Every
problem becomes an :class:`~liaison_cli.errors.Issue`; one
:class:`~liaison_cli.errors.ScenarioError` carries them all.
"""

from __future__ import annotations

import importlib.resources
import math
import os
import re
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml

from liaison_cli import constants
from liaison_cli.errors import Issue, ScenarioError
from liaison_cli.frames import Primary
from liaison_cli.scenario.assemble import DYNAMICS_BUILDERS, SYSTEM_PRESETS
from liaison_cli.scenario.campaign_reader import CAMPAIGN_SECTIONS, read_campaign_sections
from liaison_cli.scenario.checks import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    NAME_TEXT,
    LimitExceeded,
    Reader,
    describe,
    join_path,
    listing,
)
from liaison_cli.scenario.ephemeris_reader import (
    SURFACE_KEYS,
    ephemeris_scenario_issues,
    read_cartesian,
    read_ephemeris_dynamics,
    read_surface,
)
from liaison_cli.scenario.links_reader import read_links
from liaison_cli.scenario.model import (
    CrtbpSettings,
    DynamicsSettings,
    HaloState,
    InitialState,
    KeplerianState,
    ObservabilitySectionSettings,
    OemTrajectory,
    RawSection,
    RotatingState,
    Scenario,
    SpacecraftSettings,
    scenario_fingerprint,
)
from liaison_cli.scenario.observability_reader import read_observability
from liaison_cli.time import Epoch, EpochError

#: Longest arc, s: 100 Julian years. The CRTBP has no date, but no mission analysis needs more,
#: and every grid over the arc is sized from it.
MAX_DURATION_S = 100 * 365.25 * 86400.0

#: Largest components of a rotating nondimensional state: 10 primaries' distances (3.8 million
#: km for the Earth-Moon system) and 100 velocity units (102 km/s): beyond, not a state of the
#: three-body system.
_MAX_ROTATING_POSITION_ND = 10.0
_MAX_ROTATING_VELOCITY_ND = 100.0

#: Most spacecraft of one scenario: the filter's state is 6 per spacecraft and its work grows
#: as the cube (a LiAISON network is a few spacecraft; 64 is a 384-state filter).
MAX_SPACECRAFT = 64

#: Top-level sections accepted and kept raw for the issues that will own them.
RESERVED_SECTIONS = ("measurements",)
_TOP_REQUIRED = ("name", "duration_s", "dynamics", "spacecraft")
_ANGLES = ("inclination", "raan", "argument_of_periapsis", "true_anomaly")
_ELEMENTS = ("semi_major_axis_m", "eccentricity", *(angle + "_deg" for angle in _ANGLES))
_STATE_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {  # type -> required, optional
    "rotating_nd": (("type", "state"), ()),
    "keplerian": (("type", "central_body", *_ELEMENTS), ("gm_m3_s2",)),
    "halo": (("type", "point", "family"), ("jacobi", "z_amplitude_m")),
    "cartesian": (("type", "central_body", "state"), ("frame",)),
}
#: Central body -> (default GM for elements -> Cartesian, m^3/s^2; mean radius, m).
_BODIES = {
    Primary.MOON: (constants.GM_MOON_M3_S2, constants.RADIUS_MOON_M),
    Primary.EARTH: (constants.GM_EARTH_M3_S2, constants.RADIUS_EARTH_M),
}


def default_scenario_path() -> Path:
    """Return the path of the built-in scenario (the paper baseline, scenarios/paper/)."""
    return Path(
        str(importlib.resources.files("liaison_cli.scenario") / "builtin" / "baseline.yaml")
    )


def load_default_scenario() -> Scenario:
    """Return the built-in scenario, validated."""
    return load_scenario(default_scenario_path())


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and validate a scenario file; raise one ScenarioError listing every problem."""
    text = read_input_text(Path(path), "scenario")
    return _load(text, str(path), Path(path))


def read_input_text(path: Path, what: str) -> str:
    """Return the text of an input file (a scenario or a sweep), UTF-8, at most MAX_FILE_BYTES.

    Raises
    ------
    ScenarioError
        Naming the file: missing, a directory, unreadable, too large, or not UTF-8 (with the
        line of the first bad byte).
    """
    file = str(path)
    expected = f"a readable UTF-8 {what} file"
    try:
        size = path.stat().st_size
        if path.is_dir():
            raise IsADirectoryError(file)
        if size > MAX_FILE_BYTES:
            got = f"{size:,} bytes (a {what} file is a few kB; the limit is {MAX_FILE_BYTES:,})"
            raise ScenarioError([Issue("", expected, got, file=file)])
        data = path.read_bytes()
    except OSError as exc:
        got = {FileNotFoundError: "no such file", IsADirectoryError: "a directory"}.get(
            type(exc), f"{type(exc).__name__}: {exc.strerror or exc}"
        )
        raise ScenarioError([Issue("", expected, got, file=file)]) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        got = f"the byte {data[exc.start : exc.start + 1]!r}, not UTF-8"
        raise ScenarioError([Issue("", expected, got, line, file)]) from None


def load_scenario_text(text: str, source: str = "<string>") -> Scenario:
    """Validate scenario YAML given as text; ``source`` names it in error messages."""
    return _load(text, source, None)


def _load(text: str, file: str, source_path: Path | None) -> Scenario:
    reader, data = _parse(text, file, "scenario")
    scenario = _read_scenario(reader, data, text, source_path)  # with the parser's issues
    if reader.issues or scenario is None:
        raise ScenarioError(
            sorted(reader.issues, key=lambda issue: issue.line or 0), more=reader.more_issues
        )
    return scenario


def parse_yaml(text: str, file: str, what: str = "scenario") -> tuple[Any, dict[str, int]]:
    """Return YAML text as plain data and the 1-based line of every key path in it.

    Parameters
    ----------
    text : str
        The YAML document.
    file : str
        Its name in error messages.
    what : str
        What the document holds, for the empty-file message (``"scenario"``, ``"sweep"``).

    Raises
    ------
    ScenarioError
        For invalid YAML, an empty document, or what :meth:`Reader.plain` refuses (duplicate
        keys, non-core tags, self-referencing aliases).
    """
    reader, data = _parse(text, file, what)
    if reader.issues:
        raise ScenarioError(
            sorted(reader.issues, key=lambda issue: issue.line or 0), more=reader.more_issues
        )
    return data, reader.lines


class _DepthLimitedLoader(yaml.SafeLoader):
    """PyYAML's safe loader composing at most MAX_DEPTH levels of nesting: its composer
    recurses once per level, so a file of 500 nested lists used to end in RecursionError."""

    def __init__(self, stream: str):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _TooDeep(mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


class _TooDeep(Exception):
    def __init__(self, line: int):
        super().__init__(line)
        self.line = line


def _parse(text: str, file: str, what: str) -> tuple[Reader, Any]:
    """Return a Reader holding the line marks (and any refusals) and the plain data.

    Refuses (one ScenarioError) invalid YAML, characters YAML does not allow (NUL and other
    control characters), nesting deeper than MAX_DEPTH, more than MAX_NODES values once aliases
    are expanded, and over-long strings and numbers (checks.py gives the limits).
    """
    if len(text) > MAX_FILE_BYTES:
        got = f"{len(text):,} characters (the limit is {MAX_FILE_BYTES:,})"
        raise ScenarioError([Issue("", f"a {what} of a few kB", got, None, file)])
    reader = Reader(file)
    try:
        loader = _DepthLimitedLoader(text)
    except yaml.reader.ReaderError as exc:  # a character YAML forbids (NUL, most controls)
        raise ScenarioError([_reader_issue(exc, text, file)]) from None
    try:
        root = loader.get_single_node()
    except yaml.reader.ReaderError as exc:
        raise ScenarioError([_reader_issue(exc, text, file)]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark  # 0-based
        line = mark.line + 1 if mark else None
        got = " ".join(text for text in (exc.context, exc.problem) if text)
        raise ScenarioError([Issue("", "valid YAML", got, line, file)]) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(
            [Issue("", "valid YAML", str(exc).splitlines()[0], None, file)]
        ) from None
    except _TooDeep as exc:
        expected = f"mappings and lists nested at most {MAX_DEPTH} deep"
        raise ScenarioError([Issue("", expected, "deeper nesting", exc.line, file)]) from None
    finally:
        loader.dispose()
    if root is None:
        raise ScenarioError([Issue("", f"a mapping of {what} keys", "an empty file", 1, file)])
    try:
        return reader, reader.plain(root, "", loader, frozenset())
    except LimitExceeded as exc:
        raise ScenarioError([exc.issue]) from None


def _reader_issue(exc: yaml.reader.ReaderError, text: str, file: str) -> Issue:
    """The issue of a character YAML does not accept, with its line and code point."""
    line = text.count("\n", 0, exc.position) + 1 if isinstance(exc.position, int) else None
    character = exc.character  # PyYAML gives the code point (an int) or the character
    if isinstance(character, str) and len(character) == 1:
        character = ord(character)
    code = f"U+{character:04X}" if isinstance(character, int) else repr(character)
    return Issue(
        "",
        "printable characters only (YAML allows no NUL or other control characters but tab "
        "and line breaks)",
        f"the character {code}",
        line,
        file,
    )


def read_scenario_data(
    data: Any,
    *,
    text: str,
    file: str,
    lines: dict[str, int],
    source_path: Path | None = None,
) -> Scenario:
    """Validate a scenario given as plain data (what :func:`parse_yaml` returns).

    Parameters
    ----------
    data : Any
        The plain data (mappings, lists, scalars), e.g. a base scenario with sweep overrides.
    text : str
        The scenario text to keep as ``Scenario.source_text``.
    file : str
        The file named in issues.
    lines : dict[str, int]
        Line of each key path, for the issues (the nearest ancestor's line is used for a path
        absent from it).
    source_path : Path | None
        The file's path, when it is one.

    Raises
    ------
    ScenarioError
        Listing every problem found.
    """
    reader = Reader(file)
    reader.lines.update(lines)
    scenario = _read_scenario(reader, data, text, source_path)
    if reader.issues or scenario is None:
        raise ScenarioError(
            sorted(reader.issues, key=lambda issue: issue.line or 0), more=reader.more_issues
        )
    return scenario


def _read_scenario(r: Reader, data: Any, text: str, source_path: Path | None) -> Scenario | None:
    top = r.mapping(
        data,
        "",
        _TOP_REQUIRED,
        (
            "epoch_utc",
            "epoch_tdb",
            "links",
            *CAMPAIGN_SECTIONS,
            "observability",
            *RESERVED_SECTIONS,
        ),
    )
    if top is None:
        return None
    name = r.text(top, "", "name", "a non-empty name", re.compile(r".*\S.*", re.DOTALL))
    epoch_utc, epoch_tdb, epoch = _read_epoch(r, top)
    duration_s = r.number(
        top,
        "",
        "duration_s",
        f"a positive duration of at most {MAX_DURATION_S:.4g} s (100 years)",
        lambda x: 0 < x <= MAX_DURATION_S,
    )
    dynamics = _read_dynamics(r, top["dynamics"]) if "dynamics" in top else None
    spacecraft = _read_spacecraft(r, top["spacecraft"]) if "spacecraft" in top else None
    ephemeris_scenario_issues(r, top, dynamics, spacecraft, epoch is not None)
    links = ()
    if "links" in top:
        names = _spacecraft_names(top.get("spacecraft"))
        links = read_links(r, top["links"], spacecraft_names=names, duration_s=duration_s)
    campaign = read_campaign_sections(r, top, _spacecraft_names(top.get("spacecraft")))
    observability = ObservabilitySectionSettings()
    if "observability" in top:
        observability = read_observability(r, top["observability"], duration_s)
    sections = {
        key: RawSection(
            name=key,
            value=top[key],
            lines=MappingProxyType(_section_lines(r.lines, key)),
            file=r.file,
        )
        for key in RESERVED_SECTIONS
        if key in top
    }
    if name is None or duration_s is None or dynamics is None or spacecraft is None:
        return None
    if links is None or campaign is None or observability is None:
        return None
    return Scenario(
        name=name,
        source=r.file,
        source_path=source_path,
        source_text=text,
        epoch_tdb=epoch_tdb,
        epoch_utc=epoch_utc,
        epoch=epoch,
        duration_s=duration_s,
        dynamics=dynamics,
        spacecraft=spacecraft,
        links=links,
        campaign=campaign,
        observability=observability,
        sections=MappingProxyType(sections),
        lines=MappingProxyType(dict(r.lines)),
        fingerprint=scenario_fingerprint(data),
    )


def _spacecraft_names(value: Any) -> tuple[str, ...] | None:
    """Return the names the spacecraft list gives (valid or not), or None if it is no list."""
    if not isinstance(value, list):
        return None
    items = (item.get("name") for item in value if isinstance(item, dict))
    return tuple(dict.fromkeys(name for name in items if isinstance(name, str)))


def _section_lines(lines: dict[str, int], key: str) -> dict[str, int]:
    return {p: n for p, n in lines.items() if p == key or p.startswith((key + ".", key + "["))}


#: The epoch keys and how each is read (liaison_cli/time.py): the key names the time scale.
_EPOCH_KEYS = {"epoch_utc": ("UTC", Epoch.from_utc), "epoch_tdb": ("TDB", Epoch.from_tdb)}


def _read_epoch(r: Reader, top: dict) -> tuple[str | None, str | None, Epoch | None]:
    """Return ``epoch_utc`` and ``epoch_tdb`` as written and the epoch they give (at most one
    of the two keys); each problem is an issue at its key."""
    given = [key for key in _EPOCH_KEYS if key in top]
    if len(given) > 1:
        r.add(
            "epoch_tdb",
            "one epoch: epoch_utc or epoch_tdb, not both",
            "both",
            "keep epoch_utc (the paper's 2024-04-18T21:00:00) and drop epoch_tdb",
        )
        return None, None, None
    if not given:
        return None, None, None
    key = given[0]
    scale, parse = _EPOCH_KEYS[key]
    value = top[key]
    example = "2024-04-18T21:00:00" if scale == "UTC" else "2024-04-18T21:01:09.186"
    expected = f"an ISO 8601 date-time in {scale}, e.g. {example}"
    if not isinstance(value, str):
        r.add(key, expected, describe(value))
        return None, None, None
    try:
        epoch = parse(value)
    except EpochError as exc:
        reason = str(exc).split(f"got {value!r}", 1)[-1].strip(" :;()")
        hint = None
        if "time-zone" in reason:
            hint, reason = "drop the time-zone suffix: the key names the time scale", ""
        got = describe(value) + (f" ({reason})" if reason else "")
        r.add(key, expected, got, hint)
        return None, None, None
    return (value, None, epoch) if key == "epoch_utc" else (None, value, epoch)


def _read_dynamics(r: Reader, value: Any) -> DynamicsSettings | None:
    """The ``dynamics`` tagged union: ``model`` first (one of ``DYNAMICS_BUILDERS``), then that
    model's own keys (:data:`_DYNAMICS_READERS`)."""
    models = tuple(DYNAMICS_BUILDERS)
    if not isinstance(value, dict) or "model" not in value:
        r.mapping(
            value,
            "dynamics",
            ("model",),
            tuple(k for k in value if k != "model") if isinstance(value, dict) else (),
            f"a dynamics model, one of {listing(models)} (each has its own keys)",
        )
        return None
    model = r.choice(
        value,
        "dynamics",
        "model",
        models,
        f"a dynamics model, one of {listing(models)} (each has its own keys)",
    )
    if model is None:
        return None
    return _DYNAMICS_READERS[model](r, value)


def _read_crtbp(r: Reader, value: dict) -> CrtbpSettings | None:
    """``dynamics: {model: crtbp, system: earth_moon}`` and the explicit constants."""
    checks = {
        "mass_ratio": (
            "a mass ratio m2 / (m1 + m2) from 1e-10 to 0.5 (Sun-Earth 3.0e-6, Earth-Moon 0.0122)",
            lambda x: 1e-10 <= x <= 0.5,
        ),
        "length_unit_m": (
            "a length unit from 1e6 to 1e13 m (the primaries' distance: Mars-Phobos 9.4e6, "
            "Earth-Moon 3.8e8, Sun-Earth 1.5e11)",
            lambda x: 1e6 <= x <= 1e13,
        ),
        "time_unit_s": (
            "a time unit from 1e2 to 1e10 s (1 / the primaries' angular rate: Earth-Moon 3.75e5)",
            lambda x: 1e2 <= x <= 1e10,
        ),
    }
    m = r.mapping(value, "dynamics", ("model",), ("system", *checks))
    if m is None:
        return None
    system = r.choice(m, "dynamics", "system", tuple(SYSTEM_PRESETS))
    preset_values: dict[str, float] = {}
    if system is not None:
        preset = SYSTEM_PRESETS[system]()
        preset_values = {
            "mass_ratio": preset.mass_ratio,
            "length_unit_m": preset.units.length_m,
            "time_unit_s": preset.units.time_s,
        }
    elif "system" not in m:
        hint = f"presets: {listing(tuple(SYSTEM_PRESETS))}"
        for key in (k for k in checks if k not in m):
            r.add(join_path("dynamics", key), "this key, or a 'system' preset", "missing", hint)
    # An explicit key overrides the preset's value.
    values = {
        key: r.number(m, "dynamics", key, *checks[key]) if key in m else preset_values.get(key)
        for key in checks
    }
    if None in values.values():
        return None
    return CrtbpSettings(model="crtbp", system=system, **values)


#: ``dynamics.model`` -> the reader of that model's keys (the same names as
#: ``assemble.DYNAMICS_BUILDERS``, tests/unit/scenario/test_dynamics_union.py checks it).
_DYNAMICS_READERS = {"crtbp": _read_crtbp, "ephemeris": read_ephemeris_dynamics}


def _read_spacecraft(r: Reader, value: Any) -> tuple[SpacecraftSettings, ...] | None:
    if not isinstance(value, list) or not value:
        expected = "a non-empty list of spacecraft, each with 'name' and 'initial_state'"
        r.add("spacecraft", expected, describe(value))
        return None
    if len(value) > MAX_SPACECRAFT:
        r.add("spacecraft", f"at most {MAX_SPACECRAFT} spacecraft", f"{len(value):,}")
        return None
    out: list[SpacecraftSettings | None] = []
    first_index: dict[str, int] = {}
    for i, item in enumerate(value):
        path = join_path("spacecraft", i)
        m = r.mapping(item, path, ("name",), ("initial_state", "trajectory", *SURFACE_KEYS))
        if m is None:
            out.append(None)
            continue
        name = r.text(m, path, "name", "a name of letters, digits, '_', '-' or '.'", NAME_TEXT)
        if name is not None and name in first_index:
            hint = f"spacecraft[{first_index[name]}] is already named {name!r}"
            r.add(join_path(path, "name"), "a name no other spacecraft has", repr(name), hint)
            name = None
        elif name is not None:
            first_index[name] = i
        state_path = join_path(path, "initial_state")
        state = _read_state(r, m["initial_state"], state_path) if "initial_state" in m else None
        state = _read_trajectory(r, m, path, state)  # `trajectory:` (scenario/oem_truth.py)
        surface = read_surface(r, m, path)
        if any(key in m for key in SURFACE_KEYS) and surface is None:
            state = None
        out.append(
            SpacecraftSettings(name=name, initial_state=state, surface=surface)
            if name and state
            else None
        )
    return tuple(out) if all(out) else None


def _read_trajectory(r: Reader, m: dict, path: str, state: InitialState | None):
    """``trajectory: {oem: FILE, object: NAME}``, instead of ``initial_state``."""
    if ("trajectory" in m) == ("initial_state" in m):
        both = "both" if "trajectory" in m else "neither"
        r.add(join_path(path, "initial_state"), "'initial_state' or 'trajectory'", both)
        return None
    if "trajectory" not in m:
        return state
    p = join_path(path, "trajectory")
    t = r.mapping(m["trajectory"], p, ("oem", "object"))
    if t is None:
        return None
    oem = r.text(t, p, "oem", "an OEM file (relative to the scenario)", re.compile(r".+"))
    name = r.text(t, p, "object", "the OBJECT_NAME of an OEM segment", re.compile(r".+"))
    return OemTrajectory(oem=oem, object_name=name) if oem and name else None


def _read_state(r: Reader, value: Any, path: str) -> InitialState | None:
    kinds = tuple(_STATE_KEYS)
    expected_type = f"a 'type' key, one of {listing(kinds)}"
    if not isinstance(value, dict):
        r.add(path, f"a mapping with {expected_type}", describe(value))
        return None
    if "type" not in value:  # report a misspelt 'type' with its did-you-mean, else 'missing'
        others = {k: None for req, opt in _STATE_KEYS.values() for k in req + opt if k != "type"}
        r.mapping(value, path, ("type",), tuple(others), missing_expected=expected_type)
        return None
    kind = r.choice(value, path, "type", kinds)
    if kind is None or r.mapping(value, path, *_STATE_KEYS[kind]) is None:
        return None
    read = {
        "rotating_nd": _read_rotating,
        "keplerian": _read_keplerian,
        "halo": _read_halo,
        "cartesian": read_cartesian,
    }[kind]
    return read(r, value, path)


def _read_rotating(r: Reader, m: dict, path: str) -> RotatingState | None:
    state, state_path = m.get("state"), join_path(path, "state")
    if not isinstance(state, list) or len(state) != 6:
        if "state" in m:
            expected = "a list of 6 numbers [x, y, z, vx, vy, vz] (rotating frame, nondimensional)"
            r.add(state_path, expected, describe(state))
        return None
    bounds = [_MAX_ROTATING_POSITION_ND] * 3 + [_MAX_ROTATING_VELOCITY_ND] * 3
    values = [
        r.number(
            state,
            state_path,
            i,
            f"a number within +-{bound:g} (nondimensional, in "
            f"{'length' if i < 3 else 'velocity'} units)",
            lambda x, b=bound: -b <= x <= b,
        )
        for i, bound in enumerate(bounds)
    ]
    if None in values:
        return None
    return RotatingState(state_rot_nd=tuple(values))


def _read_keplerian(r: Reader, m: dict, path: str) -> KeplerianState | None:
    body_name = r.choice(m, path, "central_body", tuple(body.value for body in _BODIES))
    a = r.number(
        m,
        path,
        "semi_major_axis_m",
        "a positive semi-major axis up to 1e10 m (26 Earth-Moon distances)",
        lambda x: 0 < x <= 1e10,
    )
    e = r.number(
        m, path, "eccentricity", "an eccentricity in [0, 1) (ellipses only)", lambda x: 0 <= x < 1
    )
    angles_deg = {
        angle: r.number(m, path, angle + "_deg", "a finite angle (deg)")
        for angle in _ANGLES
        if angle != "inclination"
    }
    angles_deg["inclination"] = r.number(
        m, path, "inclination_deg", "an inclination in [0, 180] (deg)", lambda x: 0 <= x <= 180
    )
    gm_m3_s2, radius_m = _BODIES[Primary(body_name)] if body_name else (None, None)
    if "gm_m3_s2" in m:
        gm_m3_s2 = r.number(
            m,
            path,
            "gm_m3_s2",
            "a GM from 1e3 to 1e21 m^3/s^2 (the Moon 4.9e12, the Sun 1.3e20)",
            lambda x: 1e3 <= x <= 1e21,
        )
    if radius_m is not None and a is not None and e is not None and a * (1 - e) <= radius_m:
        # Catches elements typed in km: 5737.4 "m" has its periapsis deep inside the Moon.
        r.add(
            join_path(path, "semi_major_axis_m"),
            f"a periapsis a(1 - e) above the {body_name}'s mean radius ({radius_m:g} m)",
            f"a = {a:g} m, e = {e:g}: periapsis at {a * (1 - e):g} m",
            "semi_major_axis_m is in metres, e.g. 5737.4e3",
        )
        return None
    if None in (body_name, a, e, gm_m3_s2, *angles_deg.values()):
        return None
    return KeplerianState(
        central_body=Primary(body_name),
        semi_major_axis_m=a,
        eccentricity=e,
        gm_m3_s2=gm_m3_s2,
        **{f"{angle}_rad": math.radians(deg) for angle, deg in angles_deg.items()},
    )


def _read_halo(r: Reader, m: dict, path: str) -> HaloState | None:
    point = r.choice(m, path, "point", ("L1", "L2"))
    family = r.choice(m, path, "family", ("north", "south"))
    given = [key for key in ("jacobi", "z_amplitude_m") if key in m]
    if len(given) != 1:
        got = "both" if given else "neither"
        r.add(path, "exactly one of the keys 'jacobi' and 'z_amplitude_m'", got)
        return None
    jacobi = r.number(m, path, "jacobi", "a finite Jacobi constant (nondimensional)")
    z_amplitude_m = r.number(m, path, "z_amplitude_m", "a positive amplitude (m)", lambda x: x > 0)
    if point is None or family is None or (jacobi is None and z_amplitude_m is None):
        return None
    return HaloState(point=point, family=family, jacobi=jacobi, z_amplitude_m=z_amplitude_m)
