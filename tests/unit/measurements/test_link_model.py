"""The live Crosslink: sigmas at a distance, given sigmas, worst-case noise, schedule, checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from liaison_cli.measurements import error_models, link_budget
from liaison_cli.measurements.link_model import (
    Crosslink,
    NoiseDistance,
    RangingMethod,
    evaluate_link,
)
from liaison_cli.measurements.observables import Observable

RANGE, RANGE_RATE = Observable.RANGE, Observable.RANGE_RATE

PAPER_LINK = Crosslink(
    name="LUMIO-LPF",
    initiator="LPF",
    transponder="LUMIO",
    uplink=link_budget.PAPER_UPLINK,
    downlink=link_budget.PAPER_DOWNLINK,
    ranging_method=RangingMethod.PN,
    pn_ranging=error_models.PAPER_PN_RANGING,
    time_derived_ranging=error_models.PAPER_TIME_DERIVED_RANGING,
    doppler=error_models.PAPER_DOPPLER,
)


def test_evaluation_at_89000_km_is_table_radioparam():
    """Paper Table radioparam: 2.98 m, 102.44 m, 0.97 mm/s, and 3 dB margin on both legs."""
    at = evaluate_link(PAPER_LINK, 89_000e3)
    assert at.pn_range_sigma_m == pytest.approx(2.98, abs=0.005)
    assert at.time_derived_range_sigma_m == pytest.approx(102.44, abs=0.005)
    assert at.range_rate_sigma_m_s * 1e3 == pytest.approx(0.97, abs=0.005)
    assert at.uplink.margin_db == pytest.approx(3.0) and at.downlink.margin_db == pytest.approx(3.0)
    assert at.sigma_range_m == at.pn_range_sigma_m
    assert at.chip_rate_bias_m == pytest.approx(3747.4, abs=0.05)  # docs/design/link-budget.md


def test_evaluation_broadcasts_over_distances():
    at = evaluate_link(PAPER_LINK, np.array([31_000e3, 89_000e3]))
    assert at.pn_range_sigma_m.shape == (2,) and at.uplink.margin_db.shape == (2,)
    # PN grows as d, time-derived as d^2 (docs/design/link-budget.md, section 4).
    ratio = 89.0 / 31.0
    assert at.pn_range_sigma_m[1] / at.pn_range_sigma_m[0] == pytest.approx(ratio)
    assert at.time_derived_range_sigma_m[1] / at.time_derived_range_sigma_m[0] == pytest.approx(
        ratio**2
    )


def test_chosen_method_feeds_the_range_sigma():
    link = dataclasses.replace(PAPER_LINK, ranging_method=RangingMethod.TIME_DERIVED)
    assert link.ranging is error_models.PAPER_TIME_DERIVED_RANGING
    assert link.sigma_range_m(89_000e3) == pytest.approx(102.44, abs=0.005)


def test_given_sigma_replaces_the_derived_one_at_every_distance():
    link = dataclasses.replace(PAPER_LINK, given_sigma_range_m=7.0)
    np.testing.assert_array_equal(link.sigma_range_m(np.array([1e7, 1e8])), [7.0, 7.0])
    assert link.sigma_range_m(1e7) == 7.0
    assert evaluate_link(link, 89_000e3).pn_range_sigma_m == pytest.approx(2.98, abs=0.005)


def test_worst_case_noise_distance_is_the_arc_maximum():
    d_m = np.array([3e7, 8e7, 5e7])
    np.testing.assert_array_equal(PAPER_LINK.noise_distance_m(d_m), [8e7, 8e7, 8e7])
    actual = dataclasses.replace(PAPER_LINK, noise_distance=NoiseDistance.ACTUAL)
    np.testing.assert_array_equal(actual.noise_distance_m(d_m), d_m)


def test_measurement_epochs_follow_cadence_and_windows():
    link = dataclasses.replace(PAPER_LINK, tracking_windows_s=((0.0, 300.0), (900.0, 1200.0)))
    np.testing.assert_array_equal(
        link.measurement_epochs_s(1800.0),
        [60, 120, 180, 240, 300, 900, 960, 1020, 1080, 1140, 1200],
    )
    assert PAPER_LINK.measurement_epochs_s(600.0).size == 10


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"transponder": "LPF"}, "two ends"),
        ({"measurements": (RANGE, "doppler")}, "Observable"),
        ({"measurements": ("range",)}, "Observable"),
        ({"measurements": (RANGE, RANGE)}, "repeat"),
        ({"measurements": (RANGE_RATE,), "light_time": True}, "light_time"),
        ({"cadence_s": 0.0}, "cadence_s"),
        ({"given_sigma_range_m": -1.0}, "given_sigma_range_m"),
        ({"tracking_windows_s": ((10.0, 5.0),)}, "stop > start"),
    ],
)
def test_inconsistent_crosslink_is_refused(changes, match):
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(PAPER_LINK, **changes)
