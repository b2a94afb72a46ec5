"""The filter's grid from each link's own epochs (issue 11, item 4).

The grid used to step by the shortest cadence and keep ``mod(t, cadence) < 1e-3``: beside a
45 s link, a 60 s link was measured every 180 s. Now the grid steps by the cadences' common
divisor and each observable is taken on every ``cadence / step``-th epoch. The counts here are
checked against ``duration / cadence`` and the epochs against ``k cadence``, computed
independently of the grid; cadences without a common step are located issues.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from liaison_cli.analysis import statistics
from liaison_cli.campaign import budget
from liaison_cli.campaign.grid import (
    CADENCE_RTOL,
    MAX_SUBDIVISION,
    NoCommonStepError,
    build_grid,
    common_step,
)
from liaison_cli.campaign.monte_carlo import (
    run_campaign,
)
from liaison_cli.errors import ScenarioError
from liaison_cli.results.campaign_file import read_summary, write_campaign
from liaison_cli.scenario import load_scenario, load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

DATA = Path(__file__).resolve().parents[2] / "data" / "scenarios"
THREE = DATA / "three_spacecraft.yaml"


@pytest.mark.parametrize(
    "cadences", [(45.0, 60.0, 90.0), (60.0,), (60.0, 600.0), (7.0, 11.0, 13.0), (86400.0, 3600.0)]
)
def test_common_step_is_the_greatest_common_divisor_of_integer_cadences(cadences):
    """For whole seconds the step is math.gcd of the cadences, and each stride is the cadence
    over it."""
    step = common_step(cadences)
    assert step.step_s == math.gcd(*(int(c) for c in cadences))
    assert step.strides == tuple(int(c) // math.gcd(*(int(c) for c in cadences)) for c in cadences)


def test_common_step_of_decimal_cadences():
    """0.3 / 0.1 is 2.9999999999999996 in floats: still three steps of 0.1 s."""
    step = common_step((0.1, 0.3, 0.25))
    assert step.step_s == pytest.approx(0.05, rel=1e-15)
    assert step.strides == (2, 6, 5)


def test_a_cadence_within_the_tolerance_of_a_multiple_is_that_multiple():
    inside = common_step((45.0, 60.0 * (1 + 0.1 * CADENCE_RTOL)))
    assert inside.strides == (3, 4) and inside.step_s == 15.0
    with pytest.raises(NoCommonStepError):
        common_step((45.0, 60.0 * math.sqrt(2.0)))  # irrational ratio: no common step


def test_a_step_finer_than_the_subdivision_limit_is_no_common_step():
    """Two primes above the limit: their only common step is shortest / p."""
    p = 1009  # prime, > MAX_SUBDIVISION
    assert p > MAX_SUBDIVISION
    with pytest.raises(NoCommonStepError) as info:
        common_step((1.0, (p + 1) / p))
    assert info.value.other_cadence_s == 1.0


def test_grid_schedules_each_observable_on_its_own_epochs():
    """Over a day at 45 / 60 / 90 s: each observable's epochs are exactly k * cadence."""
    grid = build_grid(86400.0, (45.0, 60.0, 90.0))
    scheduled = grid.scheduled()
    for j, cadence in enumerate((45.0, 60.0, 90.0)):
        expected = cadence * np.arange(1, int(86400 // cadence) + 1)
        np.testing.assert_allclose(grid.t_s[scheduled[:, j]], expected, rtol=1e-15)


def test_one_cadence_keeps_the_grid_of_that_cadence_bit_for_bit():
    """Every paper scenario has one cadence: its grid is the old one, k * 60 s."""
    grid = build_grid(1_209_600.0, (60.0,))
    np.testing.assert_array_equal(grid.t_s, 60.0 * np.arange(1, 20161, dtype=float))
    assert grid.scheduled().all()


@pytest.fixture(scope="module")
def three_spacecraft():
    setup, store_every_s = assemble_campaign(load_scenario(THREE))
    return setup, store_every_s, run_campaign(setup)


def test_three_links_at_45_60_90_s_each_get_their_own_count(three_spacecraft, tmp_path):
    """3 spacecraft, links at 45, 60 and 90 s over one day: 1920, 1440 and 960 measurements
    (86400 / cadence), counted in the returned availability, the filter's residuals and the
    summary read back from the results file."""
    setup, store_every_s, result = three_spacecraft
    assert len(setup.spacecraft) == 3
    cadences = {o.name: o.cadence_s for o in setup.observables}
    assert sorted(set(cadences.values())) == [45.0, 60.0, 90.0]
    path = tmp_path / "three.h5"
    write_campaign(
        path,
        result,
        scenario_text=THREE.read_text(),
        resolved_parameters={},
        software_version="test",
        store_every_s=store_every_s,
    )
    stored = read_summary(path).availability
    for j, name in enumerate(result.observable_names):
        per_day = 86400.0 / cadences[name]
        assert result.summary.availability[name].measured_epochs == per_day
        assert result.summary.availability[name].scheduled_epochs == per_day
        assert stored[name].measured_epochs == per_day
        measured = np.isfinite(result.residuals[0, :, j])
        assert np.count_nonzero(measured) == per_day
        np.testing.assert_allclose(
            result.measurement_t_s[measured],
            cadences[name] * np.arange(1, per_day + 1),
            rtol=1e-15,
        )


def test_three_link_campaign_is_consistent(three_spacecraft):
    """NEES mean after day 0.5 inside its 95 % chi-square bounds (18 states, 20 runs; the
    initial errors are drawn from the filter's prior)."""
    _, _, result = three_spacecraft
    consistency = result.summary.consistency
    assert consistency.nees_dof == 18
    low, high = consistency.nees_bounds
    assert low <= consistency.nees_mean <= high
    assert result.summary.diverged_runs == 0


def _three(**cadences: str) -> str:
    text = THREE.read_text()
    for old, new in cadences.items():
        key = f"    cadence_s: {old}\n"
        assert key in text
        text = text.replace(key, f"    cadence_s: {new}\n")
    return text


def test_cadences_without_common_step_are_an_issue_naming_both():
    """45 s and 60 sqrt(2) s: no common step; the issue is at the second link's cadence and
    names the shortest cadence's key."""
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario_text(_three(**{"60.0": repr(60.0 * math.sqrt(2.0))})))
    (issue,) = info.value.issues
    assert issue.key_path == "links[1].cadence_s"
    assert "links[0].cadence_s = 45 s" in issue.expected
    assert "84.8528137424" in issue.got and issue.line is not None


def test_a_common_step_too_fine_for_the_epoch_limit_is_an_issue():
    """1 s and 1.001 s share a step of 1 ms: 86.4 million epochs a day."""
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario_text(_three(**{"45.0": "1.0", "60.0": "1.001"})))
    (issue,) = info.value.issues
    assert issue.key_path == "links[1].cadence_s"
    assert f"{budget.MAX_EPOCHS:,}" in issue.expected
    assert "86,400,000 epochs: 1.001 s and links[0].cadence_s = 1 s" in issue.got


def test_nis_bounds_count_the_measurements_of_the_epochs_on_some_cadence(three_spacecraft):
    """Half of the 15 s grid is on no cadence (45, 60, 90 s); the NIS bounds average the
    measurements over the other half (counted from the residuals), and the NIS is inside."""
    setup, _, result = three_spacecraft
    after = result.measurement_t_s >= setup.after_day * 86400.0
    per_epoch = np.count_nonzero(np.isfinite(result.residuals), axis=(0, 2))[after]
    assert np.count_nonzero(per_epoch == 0) == per_epoch.size // 2
    samples = int(np.round(per_epoch[per_epoch > 0].mean()))
    consistency = result.summary.consistency
    assert consistency.nis_bounds == statistics.chi2_mean_bounds(1, samples)
    assert consistency.nis_bounds[0] <= consistency.nis_mean <= consistency.nis_bounds[1]
