"""The ``links:`` section: schema, paper defaults, issues with their places, live crosslinks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from liaison_cli.errors import ScenarioError
from liaison_cli.frames import Primary
from liaison_cli.measurements import error_models, link_budget
from liaison_cli.measurements.link_model import NoiseDistance, RangingMethod
from liaison_cli.measurements.observables import Observable
from liaison_cli.measurements.radiometric import (
    LegCombination,
)
from liaison_cli.scenario import assemble, load_default_scenario, load_scenario, load_scenario_text

REPO = Path(__file__).resolve().parents[3]
PAPER = REPO / "scenarios" / "paper"
BAD = REPO / "tests" / "data" / "scenarios" / "bad"

#: Paper Table radioparam, "Measurement Errors" (1 sigma, two-way, at 89,000 km).
PAPER_DISTANCE_M = 89_000e3

HEAD = """\
name: links
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon}
spacecraft:
  - {name: LUMIO, initial_state: {type: rotating_nd, state: [1.1473302, 0, -0.15142308, 0, -0.21994554, 0]}}
  - {name: LPF, initial_state: {type: rotating_nd, state: [0.98512134, 0.00147649, 0.00492546, -0.8732973, -1.61190048, 0]}}
links:
"""  # noqa: E501
UPLINK = (
    "{carrier_hz: 2100.0e6, tx_power_dbw: 3.0, tx_losses_db: 1.0, tx_gain_dbi: 23.6,"
    " polarisation_loss_db: 0.5, data_rate_bps: 500.0, required_eb_n0_db: 2.5}"
)
DOWNLINK = (
    "{carrier_hz: 2200.0e6, tx_power_dbw: 3.0, tx_losses_db: 1.0, tx_gain_dbi: 6.5,"
    " polarisation_loss_db: 0.5, data_rate_bps: 4000.0, required_eb_n0_db: 2.5}"
)


def _link(**extra: str) -> str:
    """A scenario text with one link LPF -> LUMIO; ``extra`` adds or replaces link keys."""
    fields = {
        "initiator": "LPF",
        "transponder": "LUMIO",
        "uplink": UPLINK,
        "downlink": DOWNLINK,
        "ranging": "{method: pn}",
        **extra,
    }
    lines = [f"    {key}: {value}" for key, value in fields.items() if value is not None]
    return HEAD + "  -" + "\n".join(lines)[3:] + "\n"


def _issues(text: str) -> tuple:
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, source="test.yaml")
    return info.value.issues


def _one_issue(text: str):
    issues = _issues(text)
    assert len(issues) == 1, [issue.format() for issue in issues]
    return issues[0]


# -- the paper scenarios ---------------------------------------------------------------------


def test_baseline_link_is_table_radioparam_in_si():
    """scenarios/paper/baseline.yaml: paper Table radioparam, LPF initiates (it sends the
    2100 MHz uplink), PN ranging, range every 60 s, sigma at the worst-case distance."""
    (link,) = load_scenario(PAPER / "baseline.yaml").links
    assert (link.name, link.initiator, link.transponder) == ("LUMIO-LPF", "LPF", "LUMIO")
    assert link.uplink.carrier_hz == 2100e6 and link.downlink.carrier_hz == 2200e6
    assert (link.uplink.tx_gain_dbi, link.downlink.tx_gain_dbi) == (23.6, 6.5)
    assert (link.uplink.data_rate_bps, link.downlink.data_rate_bps) == (500.0, 4000.0)
    # The G/T defaults: derived so that each leg closes with 3 dB at 89,000 km.
    assert link.uplink.rx_g_over_t_db_k == link_budget.PAPER_UPLINK_RX_G_OVER_T_DB_K
    assert link.downlink.rx_g_over_t_db_k == link_budget.PAPER_DOWNLINK_RX_G_OVER_T_DB_K
    assert link.ranging.method is RangingMethod.PN
    assert link.ranging.pn.combination is LegCombination.RSS
    assert link.ranging.time_derived.combination is LegCombination.RMS
    assert link.measurements == (Observable.RANGE,) and link.cadence_s == 60.0
    assert link.noise_distance is NoiseDistance.WORST_CASE and link.light_time is False
    assert (link.sigma_range_m, link.sigma_range_rate_m_s) == (None, None)
    assert (link.bias_range_m, link.bias_range_rate_m_s) == (0.0, 0.0)
    assert link.occultation_bodies == (Primary.MOON, Primary.EARTH)
    assert link.tracking_windows_s == ()


def test_baseline_crosslink_gives_the_table_sigmas_at_89000_km():
    """Paper Table radioparam: 2.98 m (PN), 102.44 m (time-derived), 0.97 mm/s (Doppler)."""
    (link,) = assemble(load_default_scenario()).links
    assert link.sigma_range_m(PAPER_DISTANCE_M) == pytest.approx(2.98, abs=0.005)
    assert link.time_derived_ranging.sigma_range_m(PAPER_DISTANCE_M) == pytest.approx(
        102.44, abs=0.005
    )
    assert link.sigma_range_rate_m_s(PAPER_DISTANCE_M) * 1e3 == pytest.approx(0.97, abs=0.005)
    assert link.doppler.downlink_carrier_hz == link.downlink.carrier_hz
    assert link.uplink.name == "uplink" and link.downlink.name == "downlink"


def test_time_derived_and_range_rate_scenarios():
    (td,) = assemble(load_scenario(PAPER / "time_derived.yaml")).links
    assert td.ranging_method is RangingMethod.TIME_DERIVED
    assert td.sigma_range_m(PAPER_DISTANCE_M) == pytest.approx(102.44, abs=0.005)
    (rr,) = assemble(load_scenario(PAPER / "range_rate.yaml")).links
    assert rr.measurements == (Observable.RANGE_RATE,)
    assert rr.sigma_range_rate_m_s(PAPER_DISTANCE_M) * 1e3 == pytest.approx(0.97, abs=0.005)


def test_paper_scenarios_differ_from_the_baseline_only_where_they_say():
    base = load_scenario(PAPER / "baseline.yaml")
    td = load_scenario(PAPER / "time_derived.yaml")
    assert td.spacecraft == base.spacecraft and td.duration_s == base.duration_s
    assert td.links[0].ranging.pn == base.links[0].ranging.pn
    assert td.links[0].doppler == base.links[0].doppler


def test_omitted_blocks_default_to_the_paper_presets():
    (link,) = assemble(load_scenario_text(_link())).links
    assert link.name == "LPF-LUMIO"  # "<initiator>-<transponder>"
    assert link.pn_ranging == error_models.PAPER_PN_RANGING
    assert link.time_derived_ranging == error_models.PAPER_TIME_DERIVED_RANGING
    assert link.doppler == error_models.PAPER_DOPPLER
    assert link.uplink == link_budget.PAPER_UPLINK
    assert link.downlink == link_budget.PAPER_DOWNLINK


def test_block_values_and_combination_override_the_defaults():
    text = _link(
        ranging="{method: time_derived, time_derived: {combination: rss, correlator_time_s: 1}}",
        doppler="{count_time_s: 10.0, combination: uplink}",
    )
    (link,) = assemble(load_scenario_text(text)).links
    assert link.time_derived_ranging.combination is LegCombination.RSS
    assert link.time_derived_ranging.correlator_time_s == 1.0
    assert link.doppler.count_time_s == 10.0
    assert link.doppler.combination is LegCombination.UPLINK


# -- sigmas: derived, given, worst case or actual -------------------------------------------


def test_given_sigmas_override_derived_ones():
    text = _link(measurements="[range, range_rate]", sigma="{range_m: 5.0, range_rate_m_s: 2e-3}")
    (link,) = assemble(load_scenario_text(text)).links
    distances_m = np.array([31_000e3, 89_000e3])
    np.testing.assert_array_equal(link.sigma_range_m(distances_m), [5.0, 5.0])
    np.testing.assert_array_equal(link.sigma_range_rate_m_s(distances_m), [2e-3, 2e-3])
    # The derived one is still there, for the report.
    assert link.derived_sigma_range_m(PAPER_DISTANCE_M) == pytest.approx(2.98, abs=0.005)


def test_one_given_sigma_leaves_the_other_derived():
    text = _link(measurements="[range, range_rate]", sigma="{range_m: 5.0}")
    (link,) = assemble(load_scenario_text(text)).links
    assert link.sigma_range_m(PAPER_DISTANCE_M) == 5.0
    assert link.sigma_range_rate_m_s(PAPER_DISTANCE_M) * 1e3 == pytest.approx(0.97, abs=0.005)


def test_noise_distance_worst_case_or_actual():
    distances_m = np.array([40_000e3, 89_000e3, 60_000e3])
    (worst,) = assemble(load_scenario_text(_link())).links
    np.testing.assert_array_equal(worst.noise_distance_m(distances_m), [89_000e3] * 3)
    (actual,) = assemble(load_scenario_text(_link(sigma="{noise_distance: actual}"))).links
    np.testing.assert_array_equal(actual.noise_distance_m(distances_m), distances_m)
    sigmas_m = actual.sigma_range_m(actual.noise_distance_m(distances_m))
    assert sigmas_m[1] == pytest.approx(2.98, abs=0.005) and sigmas_m[0] < sigmas_m[2] < sigmas_m[1]


def test_other_link_options():
    text = _link(
        measurements="[range_rate, range]",
        cadence_s="10",
        light_time="true",
        bias="{range_m: 10.0, range_rate_m_s: -1e-4}",
        tracking_windows_s="[[0, 3600], [7200, 86400]]",
        occultation_bodies="[moon]",
        name="isl",
    )
    (link,) = load_scenario_text(text).links
    assert link.name == "isl" and link.measurements == (Observable.RANGE_RATE, Observable.RANGE)
    assert (link.cadence_s, link.light_time) == (10.0, True)
    assert (link.bias_range_m, link.bias_range_rate_m_s) == (10.0, -1e-4)
    assert link.tracking_windows_s == ((0.0, 3600.0), (7200.0, 86400.0))
    assert link.occultation_bodies == (Primary.MOON,)
    (live,) = assemble(load_scenario_text(text)).links
    epochs_s = live.measurement_epochs_s(86400.0)
    assert epochs_s[0] == 10.0 and not np.any((epochs_s > 3600.0) & (epochs_s < 7200.0))
    assert load_scenario_text(_link(occultation_bodies="[]")).links[0].occultation_bodies == ()


def test_clock_of_a_link():
    """``clock`` in s and s/s; an omitted key is 0, an omitted ``clock`` is no clock model."""
    (link,) = load_scenario_text(_link(clock="{offset_s: 1.0e-7, drift_s_per_s: -2.0e-12}")).links
    assert (link.clock_offset_s, link.clock_drift_s_per_s) == (1.0e-7, -2.0e-12)
    (link,) = load_scenario_text(_link(clock="{drift_s_per_s: 1.0e-12}")).links
    assert (link.clock_offset_s, link.clock_drift_s_per_s) == (0.0, 1.0e-12)
    (link,) = load_scenario_text(_link()).links
    assert (link.clock_offset_s, link.clock_drift_s_per_s) == (None, None)


def test_range_rate_link_needs_no_ranging():
    (link,) = load_scenario_text(_link(measurements="[range_rate]", ranging=None)).links
    assert link.ranging.method is RangingMethod.PN  # the paper default, for the report only


def test_no_links_section_means_no_links():
    text = HEAD.removesuffix("links:\n")
    assert load_scenario_text(text).links == ()
    assert load_scenario_text(HEAD + "  []\n").links == ()


# -- bad links: one issue each, with file, line and key path ---------------------------------


@pytest.mark.parametrize(
    ("name", "key_path", "line", "expected", "got", "hint"),
    [
        ("link_negative_frequency.yaml", "links[0].uplink.carrier_hz", 23,
         "a frequency from 1 to 1e12 (Hz)", "-2100000000.0", None),
        ("link_unknown_ranging_method.yaml", "links[0].ranging.method", 38,
         "one of 'pn', 'time_derived'", "'sequential_tone' (a string)", None),
        ("link_unknown_spacecraft.yaml", "links[0].initiator", 20,
         "the name of a spacecraft of this scenario, one of 'LUMIO', 'LPF'", "'LPX' (a string)",
         "did you mean 'LPF'?"),
        ("link_misspelt_key.yaml", "links[0].cadense_s", 39, None, "unknown key 'cadense_s'",
         "did you mean 'cadence_s'?"),
    ],
)  # fmt: skip
def test_bad_link_file_gives_one_issue_with_its_place(name, key_path, line, expected, got, hint):
    with pytest.raises(ScenarioError) as info:
        load_scenario(BAD / name)
    assert len(info.value.issues) == 1, info.value
    issue = info.value.issues[0]
    assert (issue.file, issue.line, issue.key_path) == (str(BAD / name), line, key_path)
    assert issue.got == got and issue.hint == hint
    if expected is not None:
        assert issue.expected == expected
    else:
        assert "'cadence_s'" in issue.expected  # the list of valid keys


def test_every_problem_of_a_link_is_collected():
    uplink = UPLINK.replace("2100.0e6", "-1.0").replace("bps: 500.0", "bps: 0")
    text = _link(
        uplink=uplink, ranging="{method: PN}", cadence_s="-60", measurements="[range, rang]"
    )
    issues = _issues(text)
    assert [issue.key_path for issue in issues] == [
        "links[0].uplink.carrier_hz",
        "links[0].uplink.data_rate_bps",
        "links[0].ranging.method",
        "links[0].cadence_s",
        "links[0].measurements[1]",
    ]
    assert issues[2].hint == "did you mean 'pn'?" and issues[4].hint == "did you mean 'range'?"
    assert all(issue.file == "test.yaml" and issue.line is not None for issue in issues)


@pytest.mark.parametrize(
    ("extra", "key_path", "in_hint"),
    [
        ({"transponder": "LPF"}, "links[0].transponder", None),
        ({"ranging": None}, "links[0].ranging", "measures range"),
        ({"ranging": "{method: pn, range_clock_hz: 2e6}"}, "links[0].ranging.range_clock_hz",
         "links[0].ranging.pn"),
        ({"ranging": "{method: pn, pn: {range_clock_hz: 0}}"}, "links[0].ranging.pn.range_clock_hz",
         None),
        ({"ranging": "{method: pn, pn: {combination: quadratic}}"},
         "links[0].ranging.pn.combination", None),
        ({"ranging": "{pn: {}}"}, "links[0].ranging.method", None),
        ({"doppler": "{count_time_s: 0}"}, "links[0].doppler.count_time_s", None),
        ({"doppler": "{downlink_carrier_hz: 2.2e9}"}, "links[0].doppler.downlink_carrier_hz",
         None),
        ({"sigma": "derived"}, "links[0].sigma", "omit 'sigma'"),
        ({"sigma": "{noise_distance: worst}"}, "links[0].sigma.noise_distance", "worst_case"),
        ({"sigma": "{range_m: -1}"}, "links[0].sigma.range_m", None),
        ({"sigma": "{range_rate_m_s: 1e-3}"}, "links[0].sigma.range_rate_m_s", "measurements"),
        ({"bias": "{range_rate_m_s: 1e-3}"}, "links[0].bias.range_rate_m_s", "measurements"),
        ({"clock": "{offset_s: fast}"}, "links[0].clock.offset_s", None),
        ({"clock": "{drift_ppb: 1}"}, "links[0].clock.drift_ppb", None),
        ({"clock": "1e-7"}, "links[0].clock", None),
        ({"measurements": "[range_rate]", "light_time": "true"}, "links[0].light_time", None),
        ({"light_time": "1"}, "links[0].light_time", None),
        ({"measurements": "[range, range]"}, "links[0].measurements[1]", None),
        ({"measurements": "[]"}, "links[0].measurements", None),
        ({"tracking_windows_s": "[[10, 5]]"}, "links[0].tracking_windows_s[0]", None),
        ({"tracking_windows_s": "[[0, 1e9]]"}, "links[0].tracking_windows_s[0][1]", None),
        ({"tracking_windows_s": "[[0, 10, 20]]"}, "links[0].tracking_windows_s[0]", None),
        ({"occultation_bodies": "[mars]"}, "links[0].occultation_bodies[0]", None),
        ({"occultation_bodies": "[moon, moon]"}, "links[0].occultation_bodies[1]", None),
        ({"uplink": UPLINK.replace("tx_losses_db: 1.0", "tx_losses_db: -1.0")},
         "links[0].uplink.tx_losses_db", None),
        ({"downlink": DOWNLINK.replace(", required_eb_n0_db: 2.5", "")},
         "links[0].downlink.required_eb_n0_db", None),
        ({"downlink": DOWNLINK.replace("tx_gain_dbi", "tx_gain_db")},
         "links[0].downlink.tx_gain_db", "tx_gain_dbi"),
        ({"name": "'two words'"}, "links[0].name", None),
    ],
)  # fmt: skip
def test_bad_link_value_gives_one_issue(extra, key_path, in_hint):
    issue = _one_issue(_link(**extra))
    assert issue.key_path == key_path
    assert issue.line is not None
    if in_hint is not None:
        assert in_hint in issue.hint


def test_links_must_be_a_list_with_unique_names():
    assert _one_issue(HEAD + "  {initiator: LPF}\n").key_path == "links"
    link = _link().removeprefix(HEAD)
    issue = _one_issue(HEAD + link + link)
    assert issue.key_path == "links[1]" and "links[0]" in issue.hint


def test_unknown_spacecraft_is_not_reported_when_the_spacecraft_list_is_broken():
    text = _link().replace("spacecraft:\n", "spacecraft: 3\nunused:\n")
    paths = {issue.key_path for issue in _issues(text)}
    assert "links[0].initiator" not in paths and "spacecraft" in paths


def test_a_link_with_every_sigma_given_needs_no_budget_blocks():
    """Issue 10: `sigma: {range_m: 3}` used to demand uplink, downlink and ranging anyway."""
    text = _link(uplink=None, downlink=None, ranging=None, sigma="{range_m: 3.0}")
    (link,) = assemble(load_scenario_text(text)).links
    assert link.uplink is None and link.downlink is None and not link.has_budget
    assert link.sigma_range_m(np.array([1e7, 9e7])).tolist() == [3.0, 3.0]
    assert link.closes(np.array([1e7, 1e12])).all()  # no budget: it always closes


def test_a_link_measuring_an_observable_without_given_sigma_needs_both_legs():
    text = _link(
        uplink=None, downlink=None, measurements="[range, range_rate]", sigma="{range_m: 3.0}"
    )
    paths = {issue.key_path for issue in _issues(text)}
    assert paths == {"links[0].uplink", "links[0].downlink"}
    one_leg = _link(downlink=None, sigma="{range_m: 3.0}")
    assert [issue.key_path for issue in _issues(one_leg)] == ["links[0].downlink"]


def test_the_link_closes_while_both_margins_reach_the_threshold():
    """The paper's budget has a 3 dB margin at 89,000 km (Table radioparam): the link closes
    there at the default 0 dB threshold, not with a 4 dB one, and not far beyond 89,000 km
    (free-space loss: +6.02 dB per doubling, so 2 x 89,000 km leaves about -3 dB)."""
    (link,) = assemble(load_scenario_text(_link())).links
    d = np.array([PAPER_DISTANCE_M, 2 * PAPER_DISTANCE_M])
    assert link.closes(d).tolist() == [True, False]
    (strict,) = assemble(load_scenario_text(_link(min_margin_db="4.0"))).links
    assert not strict.closes(d[:1]).any()
    (never,) = assemble(load_scenario_text(_link(min_margin_db="null"))).links
    assert never.min_margin_db is None and never.closes(d).all()
