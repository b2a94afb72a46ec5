"""``dynamics:`` as a union tagged by ``model`` (issue 11 item 3): the tag first, then the
model's own keys; old scenarios stay valid."""

from __future__ import annotations

import pytest

from liaison_cli import constants
from liaison_cli.errors import ScenarioError
from liaison_cli.scenario import CrtbpSettings, load_scenario_text
from liaison_cli.scenario.assemble import DYNAMICS_BUILDERS, assemble
from liaison_cli.scenario.yaml_reader import _DYNAMICS_READERS

LUMIO = "  - {name: LUMIO, initial_state: {type: rotating_nd, state: [1.1, 0, -0.1, 0, -0.2, 0]}}\n"


def _text(dynamics: str) -> str:
    return f"name: t\nduration_s: 86400.0\ndynamics: {dynamics}\nspacecraft:\n" + LUMIO


def _issues(dynamics: str) -> tuple:
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(_text(dynamics), source="t.yaml")
    return info.value.issues


def test_every_model_has_a_reader_and_a_builder():
    """The tag's two registries (schema in the reader, constructor in assemble) agree."""
    assert set(_DYNAMICS_READERS) == set(DYNAMICS_BUILDERS) == {"crtbp", "ephemeris"}


@pytest.mark.parametrize(
    "dynamics",
    [
        "{model: crtbp, system: earth_moon}",  # the paper scenarios
        "{model: crtbp, mass_ratio: 0.01215, length_unit_m: 384747960.0, "
        "time_unit_s: 375235.2}",  # explicit constants, no preset
        "{model: crtbp, system: earth_moon, mass_ratio: 0.0121505856}",  # preset overridden
    ],
)
def test_existing_crtbp_forms_stay_valid(dynamics):
    scenario = load_scenario_text(_text(dynamics))
    assert isinstance(scenario.dynamics, CrtbpSettings) and scenario.dynamics.model == "crtbp"
    system = assemble(scenario).dynamics
    assert system.model == "crtbp"
    assert system.units.length_m == constants.EARTH_MOON_LENGTH_UNIT_M


def test_unknown_model_lists_the_known_ones_at_its_line():
    (issue,) = _issues("{model: crtpb, system: earth_moon}")
    assert issue.key_path == "dynamics.model" and issue.line == 3
    assert "'crtbp'" in issue.expected and "did you mean 'crtbp'" in issue.hint
    # the model's keys are not checked against a model that does not exist
    (issue,) = _issues("{model: n_body, ephemeris: de405, bodies: [earth, moon, sun]}")
    assert issue.key_path == "dynamics.model" and "'crtbp', 'ephemeris'" in issue.expected


def test_missing_model_is_reported_alone():
    (issue,) = _issues("{system: earth_moon}")
    assert issue.key_path == "dynamics.model" and issue.got == "missing"
    (issue,) = _issues("crtbp")
    assert issue.key_path == "dynamics" and "mapping" in issue.expected


def test_a_key_of_another_model_is_unknown_to_the_crtbp():
    (issue,) = _issues("{model: crtbp, system: earth_moon, bodies: [earth, moon]}")
    assert issue.key_path == "dynamics.bodies" and "unknown key" in issue.got
    assert "'system'" in issue.expected and "'mass_ratio'" in issue.expected
