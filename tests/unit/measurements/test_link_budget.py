"""Link budget terms and radiometric error models: identities, scaling laws, options, bad input.

The paper's own numbers are checked in tests/reference/test_paper_radiometric.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from liaison_cli import constants
from liaison_cli.measurements import error_models as em
from liaison_cli.measurements import link_budget as lb
from liaison_cli.measurements import radiometric as rm
from liaison_cli.measurements.radiometric import (
    LegCombination,
)

positive_distances_m = st.floats(1.0, 1.0e12)
positive_frequencies_hz = st.floats(1.0e3, 1.0e12)


# ---------------------------------------------------------------------------------------------
# Free-space path loss
# ---------------------------------------------------------------------------------------------


def test_path_loss_at_1_km_and_1_ghz_matches_itu_r_p525():
    """ITU-R P.525-4 (2019) eq. (4): L_bf = 32.4 + 20 log f(MHz) + 20 log d(km), i.e. 92.4 dB
    at 1 km and 1000 MHz (the recommendation rounds the constant 32.448 to 32.4)."""
    assert lb.free_space_path_loss_db(1.0e3, 1.0e9) == pytest.approx(92.4, abs=0.05)
    assert lb.free_space_path_loss_db(1.0e3, 1.0e9) == pytest.approx(92.448, abs=1e-3)


@given(distance_m=positive_distances_m, carrier_hz=positive_frequencies_hz)
def test_path_loss_equals_the_km_mhz_form(distance_m, carrier_hz):
    """Friis: 20 log10(4 pi d f / c) = 20 log10(d/km) + 20 log10(f/MHz) + 20 log10(4 pi 1e9/c)."""
    constant_db = 20.0 * np.log10(4.0 * np.pi * 1.0e9 / constants.SPEED_OF_LIGHT_M_S)
    expected = 20.0 * np.log10(distance_m / 1e3) + 20.0 * np.log10(carrier_hz / 1e6) + constant_db
    assert lb.free_space_path_loss_db(distance_m, carrier_hz) == pytest.approx(expected, abs=1e-9)
    assert constant_db == pytest.approx(32.448, abs=1e-3)


def test_path_loss_broadcasts_distance_against_frequency():
    distance_m = np.array([1.0e6, 2.0e6, 4.0e6])
    carrier_hz = np.array([[2.1e9], [2.2e9]])
    fspl = lb.free_space_path_loss_db(distance_m, carrier_hz)
    assert fspl.shape == (2, 3)
    np.testing.assert_allclose(np.diff(fspl, axis=1), 20 * np.log10(2.0), atol=1e-12)
    np.testing.assert_allclose(fspl[1] - fspl[0], 20 * np.log10(2.2 / 2.1), atol=1e-12)


# ---------------------------------------------------------------------------------------------
# EIRP, C/N0, Eb/N0, margin
# ---------------------------------------------------------------------------------------------


def test_eirp_is_power_minus_losses_plus_gain():
    assert lb.eirp_dbw(3.0, 1.0, 6.5) == pytest.approx(8.5)
    np.testing.assert_allclose(lb.eirp_dbw(np.array([3.0, 3.0]), 1.0, [6.5, 23.6]), [8.5, 25.6])


def test_boltzmann_term_is_228_6_db():
    """-10 log10(1.380649e-23 J/K) = 228.599 dBW/(K Hz), the 228.6 of every link budget."""
    assert -lb.BOLTZMANN_DBW_PER_K_HZ == pytest.approx(228.6, abs=1e-3)


def test_c_n0_adds_up_the_budget_terms():
    c_n0 = lb.carrier_to_noise_dbhz(
        10.0, 200.0, -5.0, polarisation_loss_db=0.5, other_losses_db=1.5
    )
    assert c_n0 == pytest.approx(10.0 - 200.0 - 0.5 - 1.5 - 5.0 + 228.59916717, abs=1e-6)


def test_c_n0_falls_monotonically_and_6_02_db_per_doubling():
    distance_m = 1.0e6 * 2.0 ** np.arange(8)
    budget = lb.evaluate_leg(lb.PAPER_DOWNLINK, distance_m)
    steps = np.diff(budget.c_n0_dbhz)
    assert np.all(steps < 0.0)
    np.testing.assert_allclose(steps, -20.0 * np.log10(2.0), atol=1e-12)
    assert 20.0 * np.log10(2.0) == pytest.approx(6.02, abs=5e-3)


def test_eb_n0_and_margin():
    assert lb.eb_n0_db(41.0, 1000.0) == pytest.approx(11.0)
    assert lb.link_margin_db(5.5, 2.5) == pytest.approx(3.0)


def test_evaluate_leg_is_batched_over_distance():
    distance_m = np.linspace(31.0e6, 89.0e6, 12).reshape(3, 4)
    budget = lb.evaluate_leg(lb.PAPER_UPLINK, distance_m)
    for field in dataclasses.fields(budget):
        assert getattr(budget, field.name).shape == (3, 4), field.name
    one = lb.evaluate_leg(lb.PAPER_UPLINK, float(distance_m[1, 2]))
    assert one.c_n0_dbhz.shape == ()
    assert one.margin_db == pytest.approx(budget.margin_db[1, 2], abs=1e-12)


def test_g_over_t_for_margin_closes_the_leg():
    leg = dataclasses.replace(lb.PAPER_DOWNLINK, rx_g_over_t_db_k=-40.0)
    g_over_t = lb.rx_g_over_t_for_margin_db_k(leg, 5.0e7, 4.0)
    closed = dataclasses.replace(leg, rx_g_over_t_db_k=float(g_over_t))
    assert lb.evaluate_leg(closed, 5.0e7).margin_db == pytest.approx(4.0, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# Polarisation loss
# ---------------------------------------------------------------------------------------------


def _jones(axial_ratio_db: float, tilt_rad: float, hand: float) -> np.ndarray:
    """Unit Jones vector of an ellipse with this axial ratio, tilt and hand (+1 or -1)."""
    ellipticity = np.arctan(10.0 ** (-axial_ratio_db / 20.0))
    e = np.array([np.cos(ellipticity), 1j * hand * np.sin(ellipticity)])
    c, s = np.cos(tilt_rad), np.sin(tilt_rad)
    return np.array([[c, -s], [s, c]]) @ e


@given(
    ar_t=st.floats(0.0, 40.0),
    ar_r=st.floats(0.0, 40.0),
    tilt_rad=st.floats(0.0, np.pi),
    same_sense=st.booleans(),
)
def test_polarisation_loss_matches_jones_vector_projection(ar_t, ar_r, tilt_rad, same_sense):
    """PLF = |e_t . conj(e_r)|^2 for unit Jones vectors (independent construction)."""
    e_t = _jones(ar_t, 0.0, 1.0)
    e_r = _jones(ar_r, tilt_rad, 1.0 if same_sense else -1.0)
    plf = abs(np.vdot(e_r, e_t)) ** 2
    loss_db = lb.polarisation_loss_db(ar_t, ar_r, tilt_angle_rad=tilt_rad, same_sense=same_sense)
    if plf > 1e-9:
        assert loss_db == pytest.approx(-10.0 * np.log10(plf), abs=1e-6)


def test_polarisation_loss_limits():
    assert lb.polarisation_loss_db(0.0, 0.0) == pytest.approx(0.0, abs=1e-12)
    assert lb.polarisation_loss_db(0.0, 120.0) == pytest.approx(10 * np.log10(2.0), abs=1e-5)
    assert lb.polarisation_loss_db(80.0, 80.0, tilt_angle_rad=0.0) == pytest.approx(0, abs=1e-6)
    assert np.isinf(lb.polarisation_loss_db(0.0, 0.0, same_sense=False))
    # Two 3 dB axial-ratio antennas, worst case: the paper's 0.5 dB (Table radioparam).
    assert lb.polarisation_loss_db(3.0, 3.0) == pytest.approx(0.51, abs=0.005)


# ---------------------------------------------------------------------------------------------
# Leg combinations
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("combination", "expected"),
    [
        (LegCombination.RSS, 5.0),
        (LegCombination.RMS, 5.0 / np.sqrt(2.0)),
        (LegCombination.HALF_RSS, 2.5),
        (LegCombination.SUM, 7.0),
        (LegCombination.MEAN, 3.5),
        (LegCombination.UPLINK, 3.0),
        (LegCombination.DOWNLINK, 4.0),
    ],
)
def test_leg_combinations(combination, expected):
    assert rm.combine_legs(3.0, 4.0, combination) == pytest.approx(expected)
    batched = rm.combine_legs(np.array([3.0, 6.0]), np.array([4.0, 8.0]), combination)
    np.testing.assert_allclose(batched, [expected, 2 * expected])


def test_leg_combination_broadcasts_a_scalar_leg():
    out = rm.combine_legs(np.array([1.0, 2.0, 3.0]), 0.0, LegCombination.DOWNLINK)
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0])


def test_leg_combination_refuses_a_string():
    with pytest.raises(ValueError, match="LegCombination"):
        rm.combine_legs(1.0, 1.0, "rss")


def test_combination_is_a_settings_option():
    rss = em.PAPER_TIME_DERIVED_RANGING
    half = dataclasses.replace(rss, combination=LegCombination.HALF_RSS)
    up, down = rss.one_way_sigmas_m()
    assert half.sigma_range_m() == pytest.approx(np.hypot(up, down) / 2.0)


# ---------------------------------------------------------------------------------------------
# Radiometric models: scaling with distance, equivalences
# ---------------------------------------------------------------------------------------------


def test_pn_sigma_is_linear_in_distance():
    distance_m = np.array([1.0, 2.0, 4.0]) * 2.0e7
    sigma = em.PAPER_PN_RANGING.sigma_range_m(distance_m)
    np.testing.assert_allclose(sigma[1:] / sigma[:-1], 2.0, rtol=1e-12)


def test_time_derived_sigma_is_quadratic_in_distance():
    distance_m = np.array([1.0, 2.0, 4.0]) * 2.0e7
    sigma = em.PAPER_TIME_DERIVED_RANGING.sigma_range_m(distance_m)
    np.testing.assert_allclose(sigma[1:] / sigma[:-1], 4.0, rtol=1e-12)


def test_doppler_sigma_is_linear_in_distance():
    distance_m = np.array([1.0, 2.0, 4.0]) * 2.0e7
    sigma = em.PAPER_DOPPLER.sigma_range_rate_m_s(distance_m)
    np.testing.assert_allclose(sigma[1:] / sigma[:-1], 2.0, rtol=1e-12)


def test_sigma_at_reference_distance_equals_default():
    pn = em.PAPER_PN_RANGING
    assert pn.sigma_range_m(pn.reference_distance_m) == pytest.approx(pn.sigma_range_m())


def test_reference_scaling_equals_full_budget_with_fixed_power_split():
    """Anchoring P_rc/N0 on the budget at d_ref and scaling by FSPL is the full budget model."""
    fraction_db = -12.0
    d_ref = lb.PAPER_MAX_DISTANCE_M
    distance_m = np.linspace(31.0e6, 89.0e6, 7)
    up_ref = lb.evaluate_leg(lb.PAPER_UPLINK, d_ref).c_n0_dbhz + fraction_db
    down_ref = lb.evaluate_leg(lb.PAPER_DOWNLINK, d_ref).c_n0_dbhz + fraction_db
    pn = dataclasses.replace(
        em.PAPER_PN_RANGING,
        uplink_ranging_to_noise_dbhz=float(up_ref),
        downlink_ranging_to_noise_dbhz=float(down_ref),
    )
    full = rm.pn_range_sigma_m(
        range_clock_hz=pn.range_clock_hz,
        loop_bandwidth_hz=pn.loop_bandwidth_hz,
        uplink_ranging_to_noise_dbhz=rm.component_to_noise_dbhz(
            lb.evaluate_leg(lb.PAPER_UPLINK, distance_m).c_n0_dbhz, power_fraction_db=fraction_db
        ),
        downlink_ranging_to_noise_dbhz=rm.component_to_noise_dbhz(
            lb.evaluate_leg(lb.PAPER_DOWNLINK, distance_m).c_n0_dbhz,
            power_fraction_db=fraction_db,
        ),
    )
    np.testing.assert_allclose(pn.sigma_range_m(distance_m), full, rtol=1e-12)


def test_es_n0_from_c_n0():
    assert rm.es_n0_from_c_n0_db(41.0, 4000.0) == pytest.approx(41.0 - 36.0206, abs=1e-4)
    assert rm.es_n0_from_c_n0_db(41.0, 1000.0, power_fraction_db=-3.0) == pytest.approx(8.0)


@given(
    carrier_hz=st.floats(1e9, 4e10),
    turnaround_ratio=st.floats(0.5, 2.0),
    count_time_s=st.floats(0.1, 100.0),
    loop_snr_db=st.floats(10.0, 60.0),
    carrier_to_noise_dbhz=st.floats(10.0, 60.0),
    loop_bandwidth_hz=st.floats(0.1, 100.0),
)
def test_phase_noise_form_equals_thermal_noise_form(
    carrier_hz,
    turnaround_ratio,
    count_time_s,
    loop_snr_db,
    carrier_to_noise_dbhz,
    loop_bandwidth_hz,
):
    """Eq. (eqnsigmarangerate) with sigma_phi^2 = 1/rho_L + G^2 B_L/(P_C/N0), f_t = f_c / G,
    is eq. (rvsigma): the two forms of the paper agree (docs/design/link-budget.md)."""
    thermal = rm.doppler_range_rate_sigma_m_s(
        downlink_carrier_hz=carrier_hz,
        count_time_s=count_time_s,
        downlink_loop_snr_db=loop_snr_db,
        uplink_carrier_to_noise_dbhz=carrier_to_noise_dbhz,
        uplink_loop_bandwidth_hz=loop_bandwidth_hz,
        turnaround_ratio=turnaround_ratio,
    )
    phase_variance = 10 ** (-loop_snr_db / 10) + turnaround_ratio**2 * loop_bandwidth_hz / 10 ** (
        carrier_to_noise_dbhz / 10
    )
    phase = rm.phase_noise_range_rate_sigma_m_s(
        transmit_carrier_hz=carrier_hz / turnaround_ratio,
        count_time_s=count_time_s,
        phase_noise_rad=np.sqrt(phase_variance),
        turnaround_ratio=turnaround_ratio,
    )
    assert phase == pytest.approx(thermal, rel=1e-12)


def test_loop_snr_and_pll_phase_noise():
    assert rm.loop_snr_db(35.0, 10.0) == pytest.approx(25.0)
    assert rm.carrier_phase_noise_rad(20.0) == pytest.approx(0.1)


def test_chip_mismatch_bias_formula_and_default_time():
    """Eq. (rbias) c df T / (4 f_chip); the settings default T = 1/B_L, f_chip = 2 f_rc."""
    bias = rm.chip_mismatch_range_bias_m(
        chip_rate_offset_hz=1.0, chip_rate_hz=2.0e6, integration_time_s=2.0
    )
    assert bias == pytest.approx(constants.SPEED_OF_LIGHT_M_S * 2.0 / 8.0e6)
    pn = dataclasses.replace(em.PAPER_PN_RANGING, chip_rate_offset_hz=1.0, loop_bandwidth_hz=0.5)
    assert pn.chip_mismatch_bias_m() == pytest.approx(bias)


# ---------------------------------------------------------------------------------------------
# Bad inputs
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("distance_m", "carrier_hz", "name"),
    [
        (-1.0, 2.2e9, "distance_m"),
        (1.0e6, -2.2e9, "carrier_hz"),
        (0.0, 2.2e9, "distance_m"),
        (np.nan, 2.2e9, "distance_m"),
        (1.0e6, np.inf, "carrier_hz"),
    ],
)
def test_path_loss_refuses_non_positive_inputs(distance_m, carrier_hz, name):
    with pytest.raises(ValueError, match=rf"{name} must be a positive, finite number"):
        lb.free_space_path_loss_db(distance_m, carrier_hz)


def test_error_message_names_value_unit_and_element():
    with pytest.raises(ValueError) as info:
        lb.evaluate_leg(lb.PAPER_DOWNLINK, np.array([1.0e6, -5.0, 2.0e6]))
    message = str(info.value)
    assert "distance_m" in message and "(m)" in message and "-5.0" in message
    assert "(1,)" in message


def test_link_leg_refuses_negative_carrier_and_zero_rate():
    with pytest.raises(ValueError, match="carrier_hz"):
        dataclasses.replace(lb.PAPER_DOWNLINK, carrier_hz=-2.2e9)
    with pytest.raises(ValueError, match="data_rate_bps"):
        dataclasses.replace(lb.PAPER_DOWNLINK, data_rate_bps=0.0)
    with pytest.raises(ValueError, match="tx_gain_dbi"):
        dataclasses.replace(lb.PAPER_DOWNLINK, tx_gain_dbi=float("nan"))


def test_radiometric_models_refuse_bad_inputs():
    with pytest.raises(ValueError, match="range_clock_hz"):
        rm.pn_range_sigma_one_way_m(
            range_clock_hz=-1e6, ranging_to_noise_dbhz=25.0, loop_bandwidth_hz=1.0
        )
    with pytest.raises(ValueError, match="symbol_rate_sps"):
        rm.time_derived_range_sigma_one_way_m(
            symbol_rate_sps=0.0, correlator_time_s=0.5, es_n0_db=-1.0
        )
    with pytest.raises(ValueError, match="downlink_carrier_hz"):
        dataclasses.replace(em.PAPER_DOPPLER, downlink_carrier_hz=-2.2e9)
    with pytest.raises(ValueError, match="distance_m"):
        em.PAPER_PN_RANGING.sigma_range_m(-89.0e6)
    with pytest.raises(ValueError, match="power_fraction_db"):
        rm.component_to_noise_dbhz(40.0, power_fraction_db=3.0)
    with pytest.raises(ValueError, match="axial ratios"):
        lb.polarisation_loss_db(-1.0, 0.0)
