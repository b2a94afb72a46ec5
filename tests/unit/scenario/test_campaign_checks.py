"""Cross-key checks of a campaign (issue 10): scenarios whose every key is valid alone but that
`run` could not run used to pass `validate` and crash `run` with a traceback. Each is now one
located issue from `assemble_campaign`, which `validate`, `run`, `observability` and every
sweep case call."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from liaison_cli.campaign import budget
from liaison_cli.errors import ScenarioError
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import (
    DEFAULT_AFTER_DAY,
    MAX_SUBSTEPS,
    assemble,
    assemble_campaign,
    check_campaign_memory,
)

REPO = Path(__file__).resolve().parents[3]
BASELINE = (REPO / "scenarios" / "paper" / "baseline.yaml").read_text()
LPF_ELEMENTS = """      type: keplerian
      central_body: moon
      semi_major_axis_m: 5737.4e3
      eccentricity: 0.61
      inclination_deg: 57.83
      raan_deg: 61.55
      argument_of_periapsis_deg: 90.0
      true_anomaly_deg: 0.0"""


def _edit(old: str, new: str) -> str:
    assert old in BASELINE
    return BASELINE.replace(old, new)


def _issues(text: str):
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario_text(text, source="f.yaml"))
    return info.value.issues


def test_a_cadence_longer_than_the_arc_is_refused():
    """`duration_s` shorter than the cadence crashed `run` with `zero-size array to reduction
    operation maximum`."""
    text = _edit("duration_s: 1209600.0", "duration_s: 30.0").replace(
        "after_day: 6 ", "after_day: 0.0001 "
    )
    (issue,) = _issues(text)
    assert issue.key_path == "links[0].cadence_s" and issue.got == "60 s"


def test_a_cadence_of_1e300_s_is_refused():
    (issue,) = _issues(_edit("cadence_s: 60.0 ", "cadence_s: 1e300 "))
    assert issue.key_path == "links[0].cadence_s"


def test_a_duration_of_1e300_s_is_refused_by_the_reader():
    """`duration_s: 1e300` crashed `run` with `Maximum allowed size exceeded`."""
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(_edit("duration_s: 1209600.0", "duration_s: 1e300"))
    (issue,) = info.value.issues
    assert issue.key_path == "duration_s" and "100 years" in issue.expected


def test_a_cadence_of_1_ms_is_refused_by_its_epoch_count():
    """1.2 billion epochs ended in a MemoryError after 13 s and 5.7 GB."""
    (issue,) = _issues(_edit("cadence_s: 60.0 ", "cadence_s: 1e-3 "))
    assert issue.key_path == "duration_s"
    assert f"{budget.MAX_EPOCHS:,}" in issue.expected and "1,209,600,000 epochs" in issue.got


def test_a_campaign_larger_than_the_available_memory_is_refused(monkeypatch):
    """The estimate against MemAvailable: a 1 s cadence is 1.2 million epochs of 100 runs."""
    scenario = load_scenario_text(_edit("cadence_s: 60.0 ", "cadence_s: 1.0 "))
    setup, _ = assemble_campaign(scenario)
    size = budget.campaign_size(setup)
    assert size.n_epochs == 1_209_600 and size.memory_bytes > 20 * 2**30
    module = sys.modules["liaison_cli.scenario.assemble"]  # the package exports a function so named
    monkeypatch.setattr(module, "available_memory_bytes", lambda: 2**34)
    with pytest.raises(ScenarioError) as info:
        check_campaign_memory(scenario, setup)
    (issue,) = info.value.issues
    assert "16.0 GiB" in issue.expected and "--runs" in issue.hint
    assert check_campaign_memory(scenario, setup, n_runs=1).n_runs == 1  # one run fits


def test_the_memory_estimate_is_of_the_measured_order_for_the_paper_baseline():
    """README/issue 4: the 100-run, 14-day baseline peaks at 0.89-1.2 GB RSS; the estimate
    must be within a factor of two of that, or the check refuses what runs, or accepts what
    cannot."""
    setup, _ = assemble_campaign(load_scenario_text(BASELINE))
    estimate = budget.campaign_size(setup).memory_bytes
    assert 0.45e9 < estimate < 2.4e9


def test_coincident_link_ends_are_refused_before_any_distance_is_divided_by():
    """Two spacecraft with the same initial state: `run`, `linkbudget` and `observability`
    stopped on `distance_m must be a positive, finite number`."""
    same = _edit(LPF_ELEMENTS, "      type: rotating_nd\n      state: [1.1473302, 0.0, "
                 "-0.15142308, 0.0, -0.21994554, 0.0]")  # fmt: skip
    with pytest.raises(ScenarioError) as info:
        assemble(load_scenario_text(same, source="f.yaml"))
    (issue,) = info.value.issues
    assert issue.key_path == "spacecraft[1].initial_state" and issue.got.startswith("0 m from")


def test_after_day_beyond_the_arc_is_refused():
    """It printed numpy's `Mean of empty slice` and `NEES ... nan ... OUTSIDE`."""
    (issue,) = _issues(_edit("after_day: 6 ", "after_day: 14.5 "))
    assert issue.key_path == "output.after_day" and issue.got == "14.5"
    # the arc's last day itself is within it: the statistics hold its last epoch
    setup, _ = assemble_campaign(load_scenario_text(_edit("after_day: 6 ", "after_day: 14 ")))
    assert setup.after_day == 14.0


def test_after_day_defaults_to_day_6_or_half_a_shorter_arc():
    long_text = _edit("  after_day: 6 ", "  # after_day: 6 ")
    setup, _ = assemble_campaign(load_scenario_text(long_text))
    assert setup.after_day == DEFAULT_AFTER_DAY == 6.0
    short = long_text.replace("duration_s: 1209600.0", "duration_s: 86400.0")
    setup, _ = assemble_campaign(load_scenario_text(short))
    assert setup.after_day == 0.5


def test_substeps_beyond_the_bound_are_refused():
    """`filter.substeps: 1000000` ran silently for minutes."""
    (issue,) = _issues(_edit("substeps: 1 ", "substeps: 1000000 "))
    assert issue.key_path == "filter.substeps" and str(MAX_SUBSTEPS) in issue.expected
    setup, _ = assemble_campaign(load_scenario_text(_edit("substeps: 1 ", "substeps: 1000 ")))
    assert setup.filter.substeps == MAX_SUBSTEPS


@pytest.mark.parametrize(
    ("old", "new", "key_path"),
    [
        ("state: [1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]",
         "state: [1.0e300, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]",
         "spacecraft[0].initial_state.state[0]"),
        ("system: earth_moon}", "system: earth_moon, time_unit_s: 1.0e-300}",
         "dynamics.time_unit_s"),
        ("system: earth_moon}", "system: earth_moon, length_unit_m: 1.0e-300}",
         "dynamics.length_unit_m"),
        ("system: earth_moon}", "system: earth_moon, mass_ratio: 1.0e-300}", "dynamics.mass_ratio"),
        ("{position_m: 500.0, velocity_m_s: 0.001}", "{position_m: 1.0e300, velocity_m_s: 0.001}",
         "monte_carlo.initial_error.position_m"),
        ("{position_m: 500.0, velocity_m_s: 0.001}", "{position_m: 500.0, velocity_m_s: 1.0e30}",
         "monte_carlo.initial_error.velocity_m_s"),
        ("{position_m: 1000.0, velocity_m_s: 0.01}", "{position_m: 1.0e9, velocity_m_s: 0.01}",
         "filter.a_priori_sigma.position_m"),
        ("sigma_m_s2: 0.0}", "sigma_m_s2: 1.0e300}", "filter.process_noise.sigma_m_s2"),
        ("reference_distance_m: 89000.0e3\n        chip",
         "reference_distance_m: 1.0e-300\n        chip",
         "links[0].ranging.pn.reference_distance_m"),
        ("reference_distance_m: 89000.0e3\n        chip",
         "reference_distance_m: 1.0e300\n        chip",
         "links[0].ranging.pn.reference_distance_m"),
        ("uplink_ranging_to_noise_dbhz: 25.0", "uplink_ranging_to_noise_dbhz: 5737.4e3",
         "links[0].ranging.pn.uplink_ranging_to_noise_dbhz"),
        ("count_time_s: 1.0 ", "count_time_s: 1.0e300 ", "links[0].doppler.count_time_s"),
        ("semi_major_axis_m: 5737.4e3", "semi_major_axis_m: 1.0e300",
         "spacecraft[1].initial_state.semi_major_axis_m"),
        ("runs: 100 ", "runs: 1.0e300 ", "monte_carlo.runs"),
    ],
)  # fmt: skip
def test_values_beyond_any_mission_are_refused_at_their_key(old, new, key_path):
    """Issue 10's fuzz: such values were accepted and ended in NaN or numpy warnings."""
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(_edit(old, new), source="f.yaml")
    assert key_path in [issue.key_path for issue in info.value.issues]


def test_a_state_inside_the_earth_is_refused():
    earth = "state: [-0.01215, 0.0, 0.0, 0.0, 0.0, 0.0]"  # the Earth's centre (mu = 0.01215)
    text = _edit("state: [1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]", earth)
    with pytest.raises(ScenarioError) as info:
        assemble(load_scenario_text(text))
    (issue,) = info.value.issues
    assert issue.key_path == "spacecraft[0].initial_state" and "outside the earth" in issue.expected


def test_a_link_that_never_measures_is_refused_at_the_key_that_removed_its_epochs():
    """The link measures only inside a 10 s window between its 60 s epochs: `run` refused
    it after `validate` accepted it."""
    from liaison_cli.scenario.assemble import check_measurements

    text = _edit("cadence_s: 60.0 ", "cadence_s: 60.0\n    tracking_windows_s: [[10.0, 20.0]]\n")
    text = text.replace("duration_s: 1209600.0", "duration_s: 14400.0").replace(
        "after_day: 6 ", "after_day: 0.1 "
    )
    scenario = load_scenario_text(text)
    setup, _ = assemble_campaign(scenario)
    with pytest.raises(ScenarioError) as info:
        check_measurements(scenario, setup)
    (issue,) = info.value.issues
    assert issue.key_path == "links[0].tracking_windows_s"
    assert "of its 240 epochs, 240 outside its tracking windows" in issue.got


def test_a_truth_that_falls_into_the_moon_is_located_at_its_initial_state():
    """LPF's elements converted with a GM of 1e3 m^3/s^2 give it almost no velocity: it falls
    into the Moon within a day, and the integrator stops (the fuzz: exit 1, no location)."""
    from liaison_cli.scenario.assemble import check_measurements

    text = _edit(
        "      true_anomaly_deg: 0.0", "      true_anomaly_deg: 0.0\n      gm_m3_s2: 1.0e3"
    )
    text = text.replace("duration_s: 1209600.0", "duration_s: 86400.0").replace(
        "after_day: 6 ", "after_day: 0.5 "
    )
    scenario = load_scenario_text(text)
    setup, _ = assemble_campaign(scenario)
    with pytest.raises(ScenarioError) as info:
        check_measurements(scenario, setup)
    (issue,) = info.value.issues
    assert issue.key_path == "spacecraft[1].initial_state" and "LPF's truth stops" in issue.got


def test_many_links_between_coincident_spacecraft_give_one_issue():
    """The fuzz: 500 links between two spacecraft at one place gave 501 issues (113 kB)."""
    same = _edit(LPF_ELEMENTS, "      type: rotating_nd\n      state: [1.1473302, 0.0, "
                 "-0.15142308, 0.0, -0.21994554, 0.0]")  # fmt: skip
    extra = "".join(
        f"  - {{name: l{i}, initiator: LPF, transponder: LUMIO, sigma: {{range_m: 3.0}}}}\n"
        for i in range(300)
    )
    text = same.replace("\n# -- the navigation campaign", extra + "\n# -- the navigation campaign")
    with pytest.raises(ScenarioError) as info:
        assemble(load_scenario_text(text, source="f.yaml"))
    assert [issue.key_path for issue in info.value.issues] == ["spacecraft[1].initial_state"]


def test_an_error_lists_at_most_its_limit_and_counts_the_rest():
    from liaison_cli.errors import Issue

    error = ScenarioError([Issue(f"k{i}", "x", "y") for i in range(250)])
    assert len(error.issues) == ScenarioError.MAX_LISTED == 100 and error.more == 150
