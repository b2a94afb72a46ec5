"""The paper's measurement errors and link budget, reproduced from its parameters.

Source of every number: Turan, Speretta & Gill (2022), paper Table radioparam ("Assumptions
for LUMIO", measurement errors 1 sigma, two-way, at the maximum 89,000 km distance) and the
text of sections "A Lunar CubeSat scenario" and "Simulation setup". Tolerances are half a
unit of the paper's last printed digit. The combination rules and the two Doppler parameters
the paper omits are derived in docs/design/link-budget.md.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from liaison_cli.measurements import error_models as em
from liaison_cli.measurements import link_budget as lb
from liaison_cli.measurements import radiometric as rm
from liaison_cli.measurements.radiometric import (
    LegCombination,
)


def test_pn_ranging_error_is_2_98_m():
    """Paper Table radioparam, "Conventional PN ranging error" 2.98 m: eq. (rsigma) with
    f_rc = 1 MHz, P_rc/N0 = 25 dB-Hz, B_L = 1 Hz on each leg (2.107 m), legs root-sum-squared."""
    sigma_m = rm.pn_range_sigma_m(
        range_clock_hz=1.0e6,
        loop_bandwidth_hz=1.0,
        uplink_ranging_to_noise_dbhz=25.0,
        downlink_ranging_to_noise_dbhz=25.0,
    )
    assert sigma_m == pytest.approx(2.98, abs=0.005)
    assert em.PAPER_PN_RANGING.sigma_range_m() == pytest.approx(2.98, abs=0.005)
    assert em.PAPER_PN_RANGING.combination is LegCombination.RSS


def test_time_derived_ranging_error_is_102_44_m():
    """Paper Table radioparam, "Time-derived ranging error" 102.44 m: eq. (tdrange) with
    T_l = 0.5 s, Es/N0 = -1 dB, 4000 symbol/s downlink (60.07 m) and 2700 symbol/s uplink
    (131.84 m), combined as the quadratic mean sqrt((u^2 + d^2) / 2)."""
    sigma_m = rm.time_derived_range_sigma_m(
        correlator_time_s=0.5,
        uplink_symbol_rate_sps=2700.0,
        downlink_symbol_rate_sps=4000.0,
        uplink_es_n0_db=-1.0,
        downlink_es_n0_db=-1.0,
    )
    assert sigma_m == pytest.approx(102.44, abs=0.005)
    assert em.PAPER_TIME_DERIVED_RANGING.sigma_range_m() == pytest.approx(102.44, abs=0.005)
    up_m, down_m = em.PAPER_TIME_DERIVED_RANGING.one_way_sigmas_m()
    assert (up_m, down_m) == (pytest.approx(131.84, abs=0.005), pytest.approx(60.07, abs=0.005))


def test_range_rate_error_is_0_97_mm_s():
    """Paper Table radioparam, "Range-rate error" 0.97 mm/s: eq. (rvsigma) with f_c = 2200 MHz,
    G = 1, B_L = 1 Hz, P_C/N0 = 25 dB-Hz (Table), plus two values the paper omits and we chose:
    T = 1 s and rho_L = 30.8 dB."""
    sigma_m_s = rm.doppler_range_rate_sigma_m_s(
        downlink_carrier_hz=2200e6,
        count_time_s=em.PAPER_DOPPLER_COUNT_TIME_S,
        downlink_loop_snr_db=em.PAPER_DOPPLER_DOWNLINK_LOOP_SNR_DB,
        uplink_carrier_to_noise_dbhz=25.0,
        uplink_loop_bandwidth_hz=1.0,
        turnaround_ratio=1.0,
    )
    assert sigma_m_s * 1e3 == pytest.approx(0.97, abs=0.005)
    assert em.PAPER_DOPPLER.sigma_range_rate_m_s() * 1e3 == pytest.approx(0.97, abs=0.005)
    assert (em.PAPER_DOPPLER_COUNT_TIME_S, em.PAPER_DOPPLER_DOWNLINK_LOOP_SNR_DB) == (1.0, 30.8)


def test_existing_configuration_gives_about_2700_m():
    """Paper section "Simulation setup": "the existing configuration would give 2700 m 1 sigma
    ranging accuracy". Existing uplink: 500 bit/s (Table radioparam, "Data rate"), i.e. 500
    symbol/s uncoded, other values as in the Table: 2719 m with the same RMS rule (2 digits)."""
    existing = dataclasses.replace(em.PAPER_TIME_DERIVED_RANGING, uplink_symbol_rate_sps=500.0)
    assert existing.sigma_range_m() == pytest.approx(2700.0, abs=50.0)
    # The other rules do not round to 2700 m: RSS and uplink-only give 3845 m, half-RSS 1922 m.
    for rule in (LegCombination.RSS, LegCombination.UPLINK, LegCombination.HALF_RSS):
        other = dataclasses.replace(existing, combination=rule).sigma_range_m()
        assert abs(other - 2700.0) > 50.0, rule


def test_no_single_rule_reproduces_all_three_values():
    """The Table uses RSS for PN and RMS for time-derived ranging: each rule fails the other."""
    pn_rms = dataclasses.replace(em.PAPER_PN_RANGING, combination=LegCombination.RMS)
    td_rss = dataclasses.replace(em.PAPER_TIME_DERIVED_RANGING, combination=LegCombination.RSS)
    assert pn_rms.sigma_range_m() == pytest.approx(2.107, abs=5e-4)
    assert td_rss.sigma_range_m() == pytest.approx(144.88, abs=5e-3)


def test_eirp_matches_the_table_and_the_text():
    """Table radioparam: 3 dBW - 1 dB + 6.5 dBi = 8.5 dBW downlink, 25.6 dBW uplink; the
    text's "9 dBW EIRP link" (section "A Lunar CubeSat scenario") is the downlink, rounded."""
    assert lb.PAPER_DOWNLINK.eirp_dbw == pytest.approx(8.5)
    assert lb.PAPER_UPLINK.eirp_dbw == pytest.approx(25.6)
    assert lb.PAPER_DOWNLINK.eirp_dbw == pytest.approx(9.0, abs=0.5)


def test_default_g_over_t_closes_both_legs_with_3_db_at_89000_km():
    """Table radioparam, "Link Margin" 3 dB at the maximum distance of 89,000 km. The G/T is
    not in the paper; ours is derived from that closure (docs/design/link-budget.md)."""
    for leg in (lb.PAPER_DOWNLINK, lb.PAPER_UPLINK):
        budget = lb.evaluate_leg(leg, lb.PAPER_MAX_DISTANCE_M)
        assert budget.margin_db == pytest.approx(lb.PAPER_LINK_MARGIN_DB, abs=1e-9)
        assert budget.eb_n0_db == pytest.approx(5.5, abs=1e-9)
    assert lb.PAPER_DOWNLINK_RX_G_OVER_T_DB_K == pytest.approx(3.21, abs=0.005)
    assert lb.PAPER_UPLINK_RX_G_OVER_T_DB_K == pytest.approx(-23.33, abs=0.005)


def test_margin_at_minimum_distance():
    """At the 31,000 km minimum distance both legs gain 20 log10(89/31) = 9.16 dB of margin,
    the factor 8 (9.03 dB) between the text's 0.5 and 4 kbps."""
    for leg in (lb.PAPER_DOWNLINK, lb.PAPER_UPLINK):
        budget = lb.evaluate_leg(leg, lb.PAPER_MIN_DISTANCE_M)
        assert budget.margin_db == pytest.approx(3.0 + 20 * np.log10(89 / 31), abs=1e-9)


def test_sigmas_at_minimum_distance():
    """Distance-following sigmas at 31,000 km (reference scaling from the 89,000 km Table)."""
    d_m = lb.PAPER_MIN_DISTANCE_M
    ratio = d_m / lb.PAPER_MAX_DISTANCE_M
    assert em.PAPER_PN_RANGING.sigma_range_m(d_m) == pytest.approx(2.980202 * ratio, rel=1e-6)
    assert em.PAPER_TIME_DERIVED_RANGING.sigma_range_m(d_m) == pytest.approx(
        102.442175 * ratio**2, rel=1e-6
    )
