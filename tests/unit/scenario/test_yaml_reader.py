"""The YAML reader: schema, units at the boundary, PyYAML quirks, and issues with their places."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from paper_values import FOURTEEN_DAYS_S, LPF_ELEMENTS, LUMIO_STATE_ROT_ND

from liaison_cli import constants
from liaison_cli.errors import ScenarioError
from liaison_cli.frames import Primary
from liaison_cli.scenario import (
    RESERVED_SECTIONS,
    HaloState,
    KeplerianState,
    RotatingState,
    default_scenario_path,
    load_default_scenario,
    load_scenario,
    load_scenario_text,
)
from liaison_cli.scenario.model import OemTrajectory
from liaison_cli.scenario.yaml_reader import MAX_DURATION_S
from liaison_cli.time import Epoch

REPO = Path(__file__).resolve().parents[3]
DATA = REPO / "tests" / "data" / "scenarios"
BAD = DATA / "bad"

HEAD = """\
name: test
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon}
"""
LUMIO = "  - {name: LUMIO, initial_state: {type: rotating_nd, state: [1.1, 0, -0.1, 0, -0.2, 0]}}\n"


def _one_spacecraft(initial_state: str) -> str:
    """A scenario text with one spacecraft whose initial state is the flow mapping given."""
    return HEAD + f"spacecraft:\n  - name: a\n    initial_state: {initial_state}\n"


def _keplerian(**override: str) -> str:
    """A scenario text with one Keplerian spacecraft; ``override`` replaces element lines."""
    fields = {
        "central_body": "moon",
        "semi_major_axis_m": "5737.4e3",
        "eccentricity": "0.61",
        "inclination_deg": "57.83",
        "raan_deg": "61.55",
        "argument_of_periapsis_deg": "90.0",
        "true_anomaly_deg": "0.0",
        **override,
    }
    body = "".join(f"      {key}: {value}\n" for key, value in fields.items())
    return HEAD + "spacecraft:\n  - name: LPF\n    initial_state:\n      type: keplerian\n" + body


def _issues(text: str) -> tuple:
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, source="test.yaml")
    return info.value.issues


def _one_issue(text: str):
    issues = _issues(text)
    assert len(issues) == 1, [issue.format() for issue in issues]
    return issues[0]


# -- good scenarios -------------------------------------------------------------------------


def test_paper_baseline_reads_tables_lpf_and_ictable_in_si_and_radians():
    """scenarios/paper/baseline.yaml: paper Table LPF (elements), Table ICTable (LUMIO), 14 days."""
    scenario = load_scenario(REPO / "scenarios" / "paper" / "baseline.yaml")
    assert scenario.name == "paper-baseline"
    assert scenario.duration_s == FOURTEEN_DAYS_S
    assert scenario.epoch_utc == "2024-04-18T21:00:00"  # kept as written, a string (issue 13)
    assert scenario.epoch_tdb is None
    assert scenario.epoch == Epoch.from_utc("2024-04-18T21:00:00")
    assert scenario.dynamics.system == "earth_moon"
    assert scenario.dynamics.mass_ratio == constants.EARTH_MOON_MASS_RATIO
    assert scenario.dynamics.length_unit_m == constants.EARTH_MOON_LENGTH_UNIT_M
    assert scenario.dynamics.time_unit_s == constants.EARTH_MOON_TIME_UNIT_S
    lumio, lpf = scenario.spacecraft
    assert lumio.name == "LUMIO" and isinstance(lumio.initial_state, RotatingState)
    assert lumio.initial_state.state_rot_nd == tuple(LUMIO_STATE_ROT_ND)
    state = lpf.initial_state
    assert isinstance(state, KeplerianState) and state.central_body is Primary.MOON
    assert state.semi_major_axis_m == LPF_ELEMENTS["semi_major_axis_m"]
    assert state.eccentricity == LPF_ELEMENTS["eccentricity"]
    assert state.inclination_rad == pytest.approx(math.radians(LPF_ELEMENTS["inclination_deg"]))
    assert state.raan_rad == pytest.approx(math.radians(LPF_ELEMENTS["raan_deg"]))
    assert state.argument_of_periapsis_rad == pytest.approx(math.pi / 2)
    assert state.true_anomaly_rad == 0.0
    assert state.gm_m3_s2 == constants.GM_MOON_M3_S2  # the DE405 default
    assert scenario.source_path == REPO / "scenarios" / "paper" / "baseline.yaml"
    assert scenario.source_text.startswith("# The founding paper's baseline")
    assert scenario.sections == {}


def test_builtin_default_is_byte_identical_to_the_paper_baseline():
    assert (
        default_scenario_path().read_bytes()
        == (REPO / "scenarios" / "paper" / "baseline.yaml").read_bytes()
    )
    assert load_default_scenario().name == "paper-baseline"


def test_minimal_scenario_loads():
    scenario = load_scenario(DATA / "minimal.yaml")
    assert scenario.name == "minimal" and scenario.epoch_tdb is None
    assert scenario.duration_s == 86400.0
    assert [sc.name for sc in scenario.spacecraft] == ["probe"]


def test_scenario_is_frozen():
    scenario = load_scenario(DATA / "minimal.yaml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        scenario.duration_s = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        scenario.sections["links"] = None  # type: ignore[index]


def test_explicit_constants_override_the_preset_and_stand_alone():
    text = HEAD.replace("system: earth_moon", "system: earth_moon, mass_ratio: 0.0121505856")
    dynamics = load_scenario_text(text + "spacecraft:\n" + LUMIO).dynamics
    assert dynamics.mass_ratio == 0.0121505856
    assert dynamics.length_unit_m == constants.EARTH_MOON_LENGTH_UNIT_M
    text = HEAD.replace(
        "{model: crtbp, system: earth_moon}",
        "{model: crtbp, mass_ratio: 0.0121505856, length_unit_m: 384400e3, time_unit_s: 375190.0}",
    )
    dynamics = load_scenario_text(text + "spacecraft:\n" + LUMIO).dynamics
    assert (dynamics.system, dynamics.length_unit_m, dynamics.time_unit_s) == (
        None,
        384400e3,
        375190.0,
    )


def test_gm_override_is_used():
    state = load_scenario_text(_keplerian(gm_m3_s2="4.9028e12")).spacecraft[0].initial_state
    assert state.gm_m3_s2 == 4.9028e12


def test_halo_state_with_jacobi_or_amplitude():
    text = _one_spacecraft("{type: halo, point: L2, family: south, %s}")
    state = load_scenario_text(text % "jacobi: 3.09").spacecraft[0].initial_state
    assert state == HaloState(point="L2", family="south", jacobi=3.09)
    state = load_scenario_text(text % "z_amplitude_m: 58.26e6").spacecraft[0].initial_state
    assert state == HaloState(point="L2", family="south", z_amplitude_m=58.26e6)


def test_reserved_section_is_kept_raw_with_its_lines():
    section_text = """\
measurements:
  window_s: 86400.0
  normalisation:
    kind: noise_weighted
    enabled: true
"""
    text = HEAD + "spacecraft:\n" + LUMIO + section_text
    section = load_scenario_text(text, source="s.yaml").sections["measurements"]
    assert section.value == {
        "window_s": 86400.0,
        "normalisation": {"kind": "noise_weighted", "enabled": True},
    }
    assert section.lines["measurements"] == 6
    assert section.lines["measurements.normalisation.kind"] == 9
    assert section.line("measurements.normalisation.kind.x") == 9  # falls back to the parent
    assert section.file == "s.yaml"
    assert "spacecraft" not in section.lines


def test_links_and_campaign_sections_are_no_longer_raw_sections():
    for key in ("links", "filter", "bias", "monte_carlo", "output", "observability"):
        assert key not in RESERVED_SECTIONS
    assert "links" not in load_default_scenario().sections
    assert len(load_default_scenario().links) == 1


# -- bad scenario files: exactly one issue each, with its place -----------------------------


def _file_issue(name: str):
    with pytest.raises(ScenarioError) as info:
        load_scenario(BAD / name)
    assert len(info.value.issues) == 1, info.value
    issue = info.value.issues[0]
    assert issue.file == str(BAD / name)
    return issue


def test_misspelt_key_gets_one_issue_with_did_you_mean():
    issue = _file_issue("misspelt_key.yaml")
    assert issue.key_path == "spacecraft[1].initial_state.eccentricty"
    assert issue.line == 15
    assert issue.got == "unknown key 'eccentricty'"
    assert issue.hint == "did you mean 'eccentricity'?"
    assert "'semi_major_axis_m'" in issue.expected  # the list of valid keys


def test_negative_semi_major_axis():
    issue = _file_issue("negative_semi_major_axis.yaml")
    assert issue.key_path == "spacecraft[1].initial_state.semi_major_axis_m"
    assert issue.line == 14
    assert issue.expected == "a positive semi-major axis up to 1e10 m (26 Earth-Moon distances)"
    assert issue.got == "-5737400.0"


def test_string_where_a_number_belongs():
    issue = _file_issue("string_for_number.yaml")
    assert issue.key_path == "spacecraft[1].initial_state.inclination_deg"
    assert issue.line == 16
    assert issue.got == "'57.83 deg' (a string)"
    assert "bare number" in issue.hint


def test_missing_file_is_a_scenario_error(tmp_path):
    issue = _one_issue_of(lambda: load_scenario(tmp_path / "nope.yaml"))
    assert issue.got == "no such file" and issue.file == str(tmp_path / "nope.yaml")


def _one_issue_of(call):
    with pytest.raises(ScenarioError) as info:
        call()
    assert len(info.value.issues) == 1
    return info.value.issues[0]


# -- PyYAML quirks --------------------------------------------------------------------------


def test_duplicate_key_is_an_error():
    """yaml/pyyaml#165: PyYAML keeps the last of two equal keys without a word."""
    issue = _one_issue(HEAD + "duration_s: 3600.0\nspacecraft:\n" + LUMIO)
    assert (issue.key_path, issue.line, issue.got) == ("duration_s", 4, "'duration_s' again")
    assert issue.hint == "first given on line 2"


@pytest.mark.parametrize(("text", "value"), [("1e-3", 1e-3), ("5737.4e3", 5737.4e3), ("2E+4", 2e4)])
def test_exponent_without_dot_is_a_float(text, value):
    """yaml/pyyaml#173: YAML 1.1 resolves `1e-3` and `5737.4e3` as strings."""
    scenario = load_scenario_text(HEAD.replace("86400.0", text) + "spacecraft:\n" + LUMIO)
    assert scenario.duration_s == value and isinstance(scenario.duration_s, float)


# duration_s carries the float: any repr up to its limit (100 years) reads back exactly.
@given(st.floats(min_value=1e-300, max_value=MAX_DURATION_S, allow_nan=False, allow_infinity=False))
def test_any_python_float_repr_reads_back_exactly(duration_s):
    text = HEAD.replace("86400.0", repr(duration_s)) + "spacecraft:\n" + LUMIO
    scenario = load_scenario_text(text)
    assert scenario.duration_s == duration_s


def test_quoted_number_is_a_string():
    issue = _one_issue(_keplerian(eccentricity='"0.61"'))
    assert issue.key_path == "spacecraft[0].initial_state.eccentricity"
    assert issue.got == "'0.61' (a string)"


@pytest.mark.parametrize("word", ["no", "yes", "true", "off"])
def test_boolean_is_refused_where_a_number_belongs(word):
    issue = _one_issue(_keplerian(eccentricity=word))
    assert issue.key_path == "spacecraft[0].initial_state.eccentricity"
    assert issue.got.endswith("(a boolean)") and "booleans" in issue.hint
    assert issue.line == 10


def test_yaml_syntax_error_has_its_line():
    issue = _one_issue(HEAD + "spacecraft: [\n  {name: a\n")
    assert issue.expected == "valid YAML" and issue.line is not None and issue.line >= 5


def test_empty_file():
    assert _one_issue("# nothing\n").got == "an empty file"


def test_timestamp_with_time_zone_is_refused():
    issue = _one_issue("epoch_tdb: 2024-04-18T21:00:00Z\n" + HEAD + "spacecraft:\n" + LUMIO)
    assert issue.key_path == "epoch_tdb" and "time-zone" in issue.hint
    issue = _one_issue("epoch_utc: 2024-04-18T21:00:00Z\n" + HEAD + "spacecraft:\n" + LUMIO)
    assert issue.key_path == "epoch_utc" and "time-zone" in issue.hint and issue.line == 1


def test_epoch_utc_becomes_a_tdb_epoch():
    """epoch_utc is read with ERFA (liaison_cli/time.py); the old epoch_tdb key stays valid."""
    utc = load_scenario_text("epoch_utc: 2024-04-18T21:00:00\n" + HEAD + "spacecraft:\n" + LUMIO)
    assert utc.epoch_utc == "2024-04-18T21:00:00" and utc.epoch_tdb is None
    assert utc.epoch.tdb_iso(3) == "2024-04-18T21:01:09.186"
    tdb = load_scenario_text(
        "epoch_tdb: 2024-04-18T21:01:09.184\n" + HEAD + "spacecraft:\n" + LUMIO
    )
    assert tdb.epoch == Epoch.from_tdb("2024-04-18T21:01:09.184") and tdb.epoch_utc is None


@pytest.mark.parametrize(
    ("value", "says"),
    [
        ("2017-01-01T23:59:60", "no leap second"),  # :60 on a day without a leap second
        ("2024-02-30T00:00:00", "bad day"),
        ("2024-04-18", "ISO 8601"),
        ("12", "ISO 8601"),
    ],
)
def test_bad_epoch_utc_is_located_with_its_reason(value, says):
    issue = _one_issue(HEAD + f"epoch_utc: {value}\n" + "spacecraft:\n" + LUMIO)
    assert issue.key_path == "epoch_utc" and issue.line == HEAD.count("\n") + 1
    assert says in issue.got or says in issue.expected


def test_both_epoch_keys_are_refused():
    text = "epoch_utc: 2024-04-18T21:00:00\nepoch_tdb: 2024-04-18T21:01:09.184\n"
    issue = _one_issue(text + HEAD + "spacecraft:\n" + LUMIO)
    assert issue.key_path == "epoch_tdb" and "not both" in issue.expected


# -- schema ----------------------------------------------------------------------------------


def test_unknown_top_level_section_suggests_the_reserved_one():
    issue = _one_issue(HEAD + "spacecraft:\n" + LUMIO + "link: []\n")
    assert (issue.key_path, issue.line, issue.hint) == ("link", 6, "did you mean 'links'?")
    assert "'monte_carlo'" in issue.expected


def test_multiple_problems_are_collected_in_file_order():
    text = (
        "name: many\n"
        "duration_s: -1.0\n"
        "dynamics: {model: crtbp, system: earth_mon}\n"
        "spacecraft:\n"
        "  - {name: a, initial_state: {type: rotating_nd, state: [1, 2, 3]}}\n"
        "  - {name: a, initial_state: {type: halo, point: L3, family: south, jacobi: 3.1}}\n"
        "  - name: c\n"
        "    initial_state:\n"
        "      type: keplerian\n"
        "      central_body: moon\n"
        "      semi_major_axis_m: 5737.4\n"
        "      eccentricity: 1.2\n"
        "      inclination_deg: .nan\n"
        "      raan_deg: 0\n"
        "      argument_of_periapsis_deg: 0\n"
        "      true_anomaly_deg: 0\n"
        "      colour: red\n"
    )
    issues = _issues(text)
    assert [(issue.key_path, issue.line) for issue in issues] == [
        ("duration_s", 2),
        ("dynamics.system", 3),
        ("spacecraft[0].initial_state.state", 5),
        ("spacecraft[1].name", 6),
        ("spacecraft[1].initial_state.point", 6),
        ("spacecraft[2].initial_state.eccentricity", 12),
        ("spacecraft[2].initial_state.inclination_deg", 13),
        ("spacecraft[2].initial_state.colour", 17),
    ]
    assert issues[1].hint == "did you mean 'earth_moon'?"
    assert all(issue.file == "test.yaml" for issue in issues)


def test_elements_in_km_are_caught_by_the_periapsis_check():
    issue = _one_issue(_keplerian(semi_major_axis_m="5737.4"))
    assert issue.key_path == "spacecraft[0].initial_state.semi_major_axis_m"
    assert "mean radius" in issue.expected and "metres" in issue.hint


@pytest.mark.parametrize(
    ("key", "value"),
    [("eccentricity", "1.0"), ("eccentricity", "-0.1"), ("inclination_deg", "181"),
     ("raan_deg", ".inf"), ("gm_m3_s2", "0"), ("central_body", "mars")],
)  # fmt: skip
def test_bad_element_values(key, value):
    assert _one_issue(_keplerian(**{key: value})).key_path == f"spacecraft[0].initial_state.{key}"


def test_missing_keys_are_reported_once_each():
    text = _one_spacecraft("{type: keplerian, central_body: moon}")
    paths = {issue.key_path for issue in _issues(text)}
    assert paths == {
        f"spacecraft[0].initial_state.{key}"
        for key in ("semi_major_axis_m", "eccentricity", "inclination_deg", "raan_deg",
                    "argument_of_periapsis_deg", "true_anomaly_deg")
    }  # fmt: skip


def test_misspelt_type_key_and_unknown_type():
    issue = _one_issue(_one_spacecraft("{typ: halo}"))
    assert issue.key_path == "spacecraft[0].initial_state.typ"
    assert issue.hint == "did you mean 'type'?"
    issue = _one_issue(_one_spacecraft("{type: Halo}"))
    assert issue.key_path == "spacecraft[0].initial_state.type"
    assert issue.hint == "did you mean 'halo'?"


@pytest.mark.parametrize(
    ("targets", "got"), [("", "neither"), (", jacobi: 3.09, z_amplitude_m: 1e7", "both")]
)
def test_halo_needs_exactly_one_target(targets, got):
    issue = _one_issue(_one_spacecraft(f"{{type: halo, point: L2, family: south{targets}}}"))
    assert (issue.key_path, issue.got) == ("spacecraft[0].initial_state", got)


def test_rotating_state_needs_six_finite_numbers():
    issue = _one_issue(HEAD + "spacecraft:\n" + LUMIO.replace("-0.2, 0]", "-0.2, .nan]"))
    assert issue.key_path == "spacecraft[0].initial_state.state[5]"


def test_spacecraft_names_unique_and_plain():
    issue = _one_issue(HEAD + "spacecraft:\n" + LUMIO + LUMIO)
    assert issue.key_path == "spacecraft[1].name" and "spacecraft[0]" in issue.hint
    issue = _one_issue(HEAD + "spacecraft:\n" + LUMIO.replace("name: LUMIO", "name: ''"))
    assert issue.key_path == "spacecraft[0].name"


def test_dynamics_without_preset_needs_all_constants():
    text = HEAD.replace("{model: crtbp, system: earth_moon}", "{model: crtbp, mass_ratio: 0.6}")
    issues = _issues(text + "spacecraft:\n" + LUMIO)
    assert {issue.key_path for issue in issues} == {
        "dynamics.mass_ratio",
        "dynamics.length_unit_m",
        "dynamics.time_unit_s",
    }


def test_missing_top_level_keys():
    issues = _issues("name: x\n")
    assert {issue.key_path for issue in issues} == {"duration_s", "dynamics", "spacecraft"}
    assert all(issue.got == "missing" and issue.line == 1 for issue in issues)


def test_python_tags_are_refused_once():
    """SafeLoader composes any tag; the reader accepts only YAML's core scalar types."""
    issue = _one_issue(
        HEAD.replace("name: test", "name: !!python/object:os.system x") + "spacecraft:\n" + LUMIO
    )
    assert issue.key_path == "name" and "python/object" in issue.got


def test_schema_example_in_the_scenarios_readme_loads():
    readme = (REPO / "scenarios" / "README.md").read_text()
    example = readme.split("```yaml\n")[1].split("```")[0]
    scenario = load_scenario_text(example, source="scenarios/README.md")
    assert [type(sc.initial_state) for sc in scenario.spacecraft] == [
        RotatingState,
        KeplerianState,
        HaloState,
        OemTrajectory,  # read as written; its file is opened when the scenario is assembled
    ]
