"""``noise_from`` in scenario files (issue 11): the key, the refusal of a reference link whose
budget disagrees with its SNRs, every shipped scenario against that rule, and the filter's
sigma following the budget."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from liaison_cli.campaign.monte_carlo import (
    prepare_campaign,
)
from liaison_cli.errors import ScenarioError
from liaison_cli.measurements.link_model import NoiseSource
from liaison_cli.scenario import assemble, load_default_scenario, load_scenario, load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign
from liaison_cli.scenario.link_checks import noise_issues
from liaison_cli.scenario.sweep_reader import is_sweep_file, load_sweep

REPO = Path(__file__).resolve().parents[3]
BASELINE = (REPO / "scenarios" / "paper" / "baseline.yaml").read_text()
UPLINK_POWER = "      carrier_hz: 2100.0e6\n      tx_power_dbw: 3.0\n"
DOWNLINK_POWER = "      carrier_hz: 2200.0e6\n      tx_power_dbw: 3.0\n"
LINK_KEY = "    cadence_s: 60.0 "


def _baseline(*, noise_from: str | None = None, power_db: float = 0.0, days: float = 1.0) -> str:
    """The baseline over ``days`` with both legs' transmit power raised by ``power_db``."""
    text = BASELINE
    for block in (UPLINK_POWER, DOWNLINK_POWER):
        assert block in text
        text = text.replace(block, block.replace("3.0\n", f"{3.0 + power_db!r}\n"))
    text = text.replace("duration_s: 1209600.0", f"duration_s: {days * 86400.0!r}")
    text = text.replace("  after_day: 6 ", f"  after_day: {days / 2!r} ")
    if noise_from is not None:
        assert LINK_KEY in text
        text = text.replace(LINK_KEY, f"    noise_from: {noise_from}\n{LINK_KEY}")
    return text


SHIPPED = sorted(
    [*(REPO / "scenarios").rglob("*.yaml"), *(REPO / "tests" / "data" / "scenarios").glob("*.yaml")]
)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_every_shipped_scenario_and_sweep_case_agrees_with_its_budget(path):
    """Every file in scenarios/ and tests/data/scenarios (each sweep case too) is accepted:
    its budgets give its reference SNRs within 0.1 dB (or it has no budget)."""
    if is_sweep_file(path):
        assert load_sweep(path).cases
        return
    scenario = load_scenario(path)
    if scenario.links:
        assert noise_issues(scenario, assemble(scenario)) == []
        assemble_campaign(scenario)


def test_the_built_in_default_agrees_with_its_budget():
    scenario = load_default_scenario()
    assert noise_issues(scenario, assemble(scenario)) == []


def test_noise_from_defaults_to_reference_and_reads_budget():
    (link,) = load_scenario_text(_baseline()).links
    assert link.noise_from is NoiseSource.REFERENCE
    (link,) = load_scenario_text(_baseline(noise_from="budget")).links
    assert link.noise_from is NoiseSource.BUDGET
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(_baseline(noise_from="budgett"))
    (issue,) = info.value.issues
    assert issue.key_path == "links[0].noise_from" and "'budget'" in issue.expected


def test_louder_reference_link_is_refused_with_both_numbers():
    """3 dB more power on both legs of a reference link: the budget gives P_rc/N0 = 28 dB-Hz
    on each leg, the file says 25 dB-Hz; validate and run refuse it at those keys."""
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario_text(_baseline(power_db=3.0)))
    issues = {issue.key_path: issue for issue in info.value.issues}
    assert set(issues) == {
        "links[0].ranging.pn.uplink_ranging_to_noise_dbhz",
        "links[0].ranging.pn.downlink_ranging_to_noise_dbhz",
    }
    for issue in issues.values():
        assert "28.00 dB-Hz" in issue.expected and "25.00 dB-Hz" in issue.got
        assert "tx_power_dbw" in issue.expected and "noise_from: budget" in issue.hint
        assert issue.line is not None


def test_a_budget_link_without_a_budget_is_refused():
    text = BASELINE.replace(LINK_KEY, f"    noise_from: budget\n{LINK_KEY}")
    start = text.index("    uplink:")
    stop = text.index("    ranging:")
    text = text[:start] + text[stop:]
    text = text.replace("sigma: {noise_distance: worst_case}", "sigma: {range_m: 3.0}")
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text)
    (issue,) = info.value.issues
    assert issue.key_path == "links[0].noise_from"


def test_a_power_fraction_above_0_db_is_refused():
    text = BASELINE.replace(
        "        chip_rate_offset_hz: 100.0\n",
        "        chip_rate_offset_hz: 100.0\n        uplink_power_fraction_db: 1.0\n",
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text)
    (issue,) = info.value.issues
    assert issue.key_path == "links[0].ranging.pn.uplink_power_fraction_db"


def _filter_sigma(text: str) -> np.ndarray:
    setup, _ = assemble_campaign(load_scenario_text(text))
    return prepare_campaign(setup, n_runs=1, seed=1).sigma


def test_the_filters_sigma_follows_the_budget():
    """The filter's (K, m) sigmas: with ``noise_from: budget`` the paper's budget gives the
    reference sigmas (they agree, to rounding), and 3 dB more power lowers them by
    10^(-3/20) (PN ranging, eq. rsigma), at the same worst-case distance."""
    reference = _filter_sigma(_baseline())
    budget = _filter_sigma(_baseline(noise_from="budget"))
    louder = _filter_sigma(_baseline(noise_from="budget", power_db=3.0))
    measured = np.isfinite(reference)
    assert measured.any()
    np.testing.assert_array_equal(np.isfinite(budget), measured)
    np.testing.assert_allclose(budget[measured], reference[measured], rtol=1e-12)
    np.testing.assert_allclose(louder[measured] / budget[measured], 10 ** (-3 / 20), rtol=1e-12)
