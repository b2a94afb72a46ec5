"""Ephemeris scenarios (issue 12 items 3-5): the `dynamics: {model: ephemeris}` schema, the
spacecraft surfaces, the initial states at the epoch, the filter's model, and every bad input
as a located issue (file, line, key path)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from liaison_cli import constants
from liaison_cli.dynamics.ephemeris import EphemerisSystem
from liaison_cli.dynamics.fleet import propagate_fleet, spacecraft_dynamics
from liaison_cli.dynamics.model import Dynamics
from liaison_cli.dynamics.propagate import propagate
from liaison_cli.errors import ScenarioError
from liaison_cli.frames import Frame, Primary
from liaison_cli.scenario import load_scenario, load_scenario_text
from liaison_cli.scenario.assemble import assemble, assemble_campaign

REPO = Path(__file__).resolve().parents[3]
PAPER = REPO / "scenarios" / "paper" / "ephemeris.yaml"


def _text(hours: float = 6.0, runs: int = 2) -> str:
    text = PAPER.read_text()
    text = text.replace("duration_s: 1209600.0", f"duration_s: {hours * 3600.0}")
    text = text.replace("runs: 100 ", f"runs: {runs} ")
    return text.replace("after_day: 6 ", f"after_day: {hours / 48.0} ")


def _issues(text: str, source: str = "e.yaml"):
    with pytest.raises(ScenarioError) as info:
        assemble(load_scenario_text(text, source=source))
    return info.value.issues


def _line_of(text: str, fragment: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)


@pytest.fixture(scope="module")
def paper():
    return assemble(load_scenario(PAPER))


def test_paper_scenario_builds_the_ephemeris_model_with_each_surface(paper):
    system = paper.dynamics
    assert isinstance(system, EphemerisSystem) and isinstance(system, Dynamics)
    assert system.ephemeris_name.lower() == "de405" and system.solar_radiation_pressure
    assert system.frame is Frame.EARTH_CENTRED_INERTIAL and system.frame_rate_rad_s == 0.0
    assert not system.is_autonomous
    # the paper's areas and reflectivities, one kernel-parameter row per spacecraft
    lumio, lpf = system.fleet
    assert (lumio.area_m2, lumio.reflectivity, lumio.mass_kg) == (0.41, 1.08, 22.0)
    assert (lpf.area_m2, lpf.reflectivity, lpf.mass_kg) == (3.0, 1.8, 280.0)
    params = system.kernel_params
    assert params.shape[0] == 2
    assert np.array_equal(params[0, :-3], params[1, :-3])  # the shared part
    assert params[1, -3:].tolist() == [1.8, 3.0, 280.0]


def test_lpf_starts_at_the_papers_periselene_about_the_ephemeris_moon(paper):
    """Paper Table LPF (a = 5737.4 km, e = 0.61, i = 57.83 deg, RAAN 61.55 deg, true anomaly
    0) against two-body relations: the periselene radius a(1 - e), the vis-viva speed, and
    the inclination and node of the angular momentum in the ephemeris' (ICRF) axes."""
    system = paper.dynamics
    lpf = system.units.state_to_si(paper.spacecraft[1].state_rot_nd)
    moon = system.body_states_m(np.array([0.0]))[0, 0]
    r, v = lpf[:3] - moon[:3], lpf[3:] - moon[3:]
    a, e, gm = 5737.4e3, 0.61, constants.GM_MOON_M3_S2
    assert np.linalg.norm(r) == pytest.approx(a * (1 - e), rel=1e-12)
    assert np.linalg.norm(v) == pytest.approx(
        math.sqrt(gm * (2 / (a * (1 - e)) - 1 / a)), rel=1e-12
    )
    h = np.cross(r, v)
    assert math.degrees(math.acos(h[2] / np.linalg.norm(h))) == pytest.approx(57.83, abs=1e-9)
    node = np.cross([0.0, 0.0, 1.0], h)
    assert math.degrees(math.atan2(node[1], node[0])) == pytest.approx(61.55, abs=1e-9)
    # the Moon is where the model puts it
    assert np.allclose(system.body_position_m(Primary.MOON, 0.0), moon[:3], rtol=0, atol=1e-6)
    assert np.all(system.body_position_m(Primary.EARTH, np.zeros(3)) == 0.0)


def test_lumio_cartesian_state_is_taken_as_given_in_gcrf(paper):
    lumio = paper.dynamics.units.state_to_si(paper.spacecraft[0].state_rot_nd)
    given = [-420783465.76677805, 212879730.6137219, 71569131.53258225,
             -440.2025604347817, -733.8576774735877, -370.65436849002543]  # fmt: skip
    assert np.allclose(lumio, given, rtol=1e-15, atol=0)
    assert math.isnan(paper.spacecraft[0].jacobi)  # the ephemeris model has no Jacobi constant


def test_each_spacecraft_is_propagated_with_its_own_srp(paper):
    """propagate_fleet gives spacecraft i the trajectory of its own model; LPF pushed with
    LUMIO's surface (Cr A / m 0.0201 m^2/kg against LPF's 0.0193) drifts away from its own
    within a day: the per-spacecraft parameters reach the kernel."""
    system = paper.dynamics
    x0 = system.units.state_to_si(np.stack([sc.state_rot_nd for sc in paper.spacecraft]))
    t = np.linspace(0.0, 86400.0, 25)
    fleet = propagate_fleet(system, x0, t).states
    for i in range(2):
        alone = propagate(spacecraft_dynamics(system, i), x0[i], t).states
        assert np.array_equal(fleet[i], alone)
    wrong = propagate(system.for_spacecraft(0), x0[1], t).states  # LPF with LUMIO's surface
    assert np.linalg.norm(wrong[-1, :3] - fleet[1, -1, :3]) > 1.0


def test_filter_dynamics_override_switches_srp_and_scales_cr():
    text = _text().replace(
        "  process_noise: {form: paper, sigma_m_s2: 0.0}",
        "  process_noise: {form: paper, sigma_m_s2: 0.0}\n"
        "  dynamics: {solar_radiation_pressure: false}",
    )
    setup, _ = assemble_campaign(load_scenario_text(text))
    assert setup.truth_dynamics.solar_radiation_pressure
    assert not setup.filter_dynamics.solar_radiation_pressure
    setup, _ = assemble_campaign(
        load_scenario_text(
            text.replace("solar_radiation_pressure: false", "reflectivity_scale: 1.1")
        )
    )
    cr = [s.reflectivity for s in setup.filter_dynamics.fleet]
    assert cr == pytest.approx([1.1 * 1.08, 1.1 * 1.8], rel=1e-15)
    assert [s.reflectivity for s in setup.truth_dynamics.fleet] == [1.08, 1.8]
    setup, _ = assemble_campaign(load_scenario_text(_text()))
    assert setup.filter_dynamics is setup.truth_dynamics  # the paper: no dynamics error


# -- bad input: each a located issue -----------------------------------------------------------


def test_epoch_outside_the_ephemeris_coverage_names_it_at_the_epoch_key():
    text = _text(hours=72.0).replace("ephemeris: de405 ", "ephemeris: de421 ")
    text = text.replace("epoch_utc: 2024-04-18T21:00:00", "epoch_utc: 2200-01-31T00:00:00")
    (issue,) = _issues(text)
    assert issue.key_path == "epoch_utc" and issue.file == "e.yaml"
    assert issue.line == _line_of(text, "epoch_utc:")
    assert "coverage" in issue.got and "2200-02-01" in issue.got


def test_unknown_body_lists_the_known_ones():
    text = _text().replace("bodies: [earth, moon, sun]", "bodies: [earth, moon, jupiter]")
    (issue,) = _issues(text)
    assert issue.key_path == "dynamics.bodies[2]" and "'sun'" in issue.expected
    assert issue.line == _line_of(text, "bodies:")
    text = _text().replace("bodies: [earth, moon, sun]", "bodies: [earth, moon]")
    (issue,) = _issues(text)
    assert (
        issue.key_path == "dynamics.bodies" and "dropping one is not implemented" in issue.expected
    )


def test_srp_without_mass_or_area_is_refused_at_the_spacecraft():
    text = _text().replace("    mass_kg: 22.0", "    #").replace("    srp_area_m2: 0.41", "    #")
    text = text.replace("    reflectivity: 1.08", "    #")
    (issue,) = _issues(text)
    assert issue.key_path == "spacecraft[0].mass_kg" and issue.got == "missing"
    assert "solar_radiation_pressure: false" in issue.hint
    # one key of three is an issue of its own
    text = _text().replace("    srp_area_m2: 3.0 ", "    # ")
    (issue,) = _issues(text)
    assert issue.key_path == "spacecraft[1].srp_area_m2"
    # with SRP off no surface is needed
    text = (
        _text().replace("    mass_kg: 280.0 ", "    # ").replace("    srp_area_m2: 3.0 ", "    # ")
    )
    text = text.replace("    reflectivity: 1.8 ", "    # ")
    text = text.replace("solar_radiation_pressure: true", "solar_radiation_pressure: false")
    assert assemble(load_scenario_text(text)).dynamics.fleet[1] is None


def test_missing_or_non_spk_bsp_is_refused_at_dynamics_ephemeris(tmp_path):
    text = _text().replace("ephemeris: de405 ", "ephemeris: nowhere/de440.bsp ")
    path = tmp_path / "e.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        assemble(load_scenario(path))
    (issue,) = info.value.issues
    assert issue.key_path == "dynamics.ephemeris" and "does not exist" in issue.got
    assert issue.line == _line_of(text, "ephemeris: nowhere")
    (tmp_path / "fake.bsp").write_text("this is not a DAF file\n" * 100)
    path.write_text(text.replace("nowhere/de440.bsp", "fake.bsp"))  # relative to the scenario
    with pytest.raises(ScenarioError) as info:
        assemble(load_scenario(path))
    (issue,) = info.value.issues
    assert issue.key_path == "dynamics.ephemeris" and "fake.bsp" in issue.got


def test_malformed_and_missing_epochs():
    text = _text().replace("epoch_utc: 2024-04-18T21:00:00", "epoch_utc: 2024-04-31T21:00:00")
    (issue,) = _issues(text)
    assert issue.key_path == "epoch_utc" and issue.line == _line_of(text, "epoch_utc:")
    text = _text().replace("epoch_utc: 2024-04-18T21:00:00", "")
    (issue,) = _issues(text)
    assert issue.key_path == "epoch_utc" and issue.got == "missing"


def test_cartesian_state_needs_the_ephemeris_model_and_filter_dynamics_too():
    text = (REPO / "scenarios" / "paper" / "baseline.yaml").read_text()
    lumio = "[1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]"
    text = text.replace(
        f"      type: rotating_nd\n      state: {lumio}",
        "      type: cartesian\n      central_body: earth\n      state: [4.0e8, 0, 0, 0, 1000, 0]",
    )
    (issue,) = _issues(text)
    assert issue.key_path == "spacecraft[0].initial_state.type"
    text = (
        (REPO / "scenarios" / "paper" / "baseline.yaml")
        .read_text()
        .replace("  substeps: 1 ", "  dynamics: {solar_radiation_pressure: false}\n  substeps: 1 ")
    )
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario_text(text, source="b.yaml"))
    (issue,) = info.value.issues
    assert issue.key_path == "filter.dynamics" and "crtbp" in issue.got


def test_reflectivity_strategy_builds_one_cr_parameter_per_spacecraft():
    """``filter.dynamics.reflectivity_strategy: estimated`` puts each spacecraft's Cr in the
    filter's state: a-priori value the filter model's Cr (here scaled by 1.1), true value the
    truth's, sigma ``sigma_reflectivity``; the filter model stays the truth's without other
    keys. Considered: the same in the consider vector."""
    from liaison_cli.campaign.inputs import prepare_campaign

    text = _text(hours=1.0).replace(
        "  process_noise: {form: paper, sigma_m_s2: 0.0}",
        "  process_noise: {form: paper, sigma_m_s2: 0.0}\n  dynamics: {reflectivity_scale: 1.1,"
        " reflectivity_strategy: estimated, sigma_reflectivity: 0.25}",
    )
    setup, _ = assemble_campaign(load_scenario_text(text))
    inputs = prepare_campaign(setup, n_runs=2, seed=1)
    assert inputs.param_names == ("LUMIO.reflectivity", "LPF.reflectivity")
    assert inputs.param_units == ("1", "1")
    np.testing.assert_allclose(inputs.x0[:, 12:], [[1.1 * 1.08, 1.1 * 1.8]] * 2, rtol=1e-15)
    np.testing.assert_array_equal(inputs.true_params, [[1.08, 1.8]] * 2)
    assert np.diag(inputs.P0)[12:].tolist() == [0.25**2] * 2
    assert inputs.dynamic_estimated_index.tolist() == [12, 13]
    assert inputs.dynamic_considered_index.tolist() == [-1, -1]
    setup, _ = assemble_campaign(
        load_scenario_text(
            text.replace("reflectivity_strategy: estimated", "reflectivity_strategy: considered")
        )
    )
    inputs = prepare_campaign(setup, n_runs=1, seed=1)
    assert inputs.x0.shape == (1, 12) and inputs.b0 == pytest.approx([1.1 * 1.08, 1.1 * 1.8])
    assert inputs.dynamic_considered_index.tolist() == [0, 1]
    only = _text(hours=1.0).replace(
        "  process_noise: {form: paper, sigma_m_s2: 0.0}",
        "  process_noise: {form: paper, sigma_m_s2: 0.0}\n"
        "  dynamics: {reflectivity_strategy: estimated}",
    )
    setup, _ = assemble_campaign(load_scenario_text(only))
    assert setup.filter_dynamics is setup.truth_dynamics  # only how Cr is treated
    assert setup.filter.reflectivity_sigma == 0.1  # the documented default


@pytest.mark.parametrize(
    ("dynamics", "key", "got"),
    [
        (
            "{solar_radiation_pressure: false, reflectivity_strategy: estimated}",
            "filter.dynamics.reflectivity_strategy",
            "solar_radiation_pressure: false",
        ),
        ("{reflectivity_strategy: fitted}", "filter.dynamics.reflectivity_strategy", "fitted"),
        ("{sigma_reflectivity: 0.0}", "filter.dynamics.sigma_reflectivity", "0"),
    ],
)
def test_bad_reflectivity_settings_are_located_issues(dynamics, key, got):
    text = _text(hours=1.0).replace(
        "  process_noise: {form: paper, sigma_m_s2: 0.0}",
        "  process_noise: {form: paper, sigma_m_s2: 0.0}\n  dynamics: " + dynamics,
    )
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario_text(text, source="e.yaml"))
    (issue,) = info.value.issues
    assert issue.key_path == key and got in issue.got, issue
    assert issue.file == "e.yaml" and issue.line == _line_of(text, "  dynamics: {")


def test_an_estimated_cr_needs_the_ephemeris_model():
    text = (REPO / "scenarios" / "paper" / "baseline.yaml").read_text()
    text = text.replace(
        "  substeps: 1 ", "  dynamics: {reflectivity_strategy: considered}\n  substeps: 1 "
    )
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario_text(text, source="b.yaml"))
    (issue,) = info.value.issues
    assert issue.key_path.startswith("filter.dynamics") and "crtbp" in issue.got


def test_a_cr_parameter_with_an_oem_truth_is_refused():
    """A spacecraft whose truth is an OEM has no known true Cr, so the Cr parameter's error
    would be meaningless: refused at filter.dynamics.reflectivity_strategy (checked before the
    OEM is read)."""
    from liaison_cli.scenario.assemble_ephemeris import reflectivity_settings

    text = _text(hours=1.0)
    lpf, links = text.index("  - name: LPF"), text.index("links:")
    text = (
        text[:lpf]
        + "  - name: LPF\n    mass_kg: 280.0\n    srp_area_m2: 3.0\n    reflectivity: 1.8\n"
        "    trajectory: {oem: truth.oem, object: LPF}\n\n" + text[links:]
    ).replace(
        "  process_noise: {form: paper, sigma_m_s2: 0.0}",
        "  process_noise: {form: paper, sigma_m_s2: 0.0}\n"
        "  dynamics: {reflectivity_strategy: estimated}",
    )
    with pytest.raises(ScenarioError) as info:
        reflectivity_settings(load_scenario_text(text, source="e.yaml"))
    (issue,) = info.value.issues
    assert issue.key_path == "filter.dynamics.reflectivity_strategy"
    assert "OEM truth for LPF" in issue.got and issue.line == _line_of(text, "  dynamics: {")
