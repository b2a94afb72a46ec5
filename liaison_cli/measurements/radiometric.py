"""Radiometric error models: PN and time-derived ranging, two-way Doppler range-rate sigmas.

Each method has one-way (per-leg) formulas, the paper's equation numbers in their docstrings,
and an explicit `LegCombination` that turns the uplink and downlink into the two-way figure.
The settings classes (`PnRanging`, `TimeDerivedRanging`, `DopplerTracking`), which hold per-leg
signal-to-noise ratios at a reference distance and let the sigmas follow the actual distance
through the free-space path loss, are in measurements/error_models.py.

Legend (paper section "Measurement Model")
------------------------------------------
``f_rc``     ranging clock frequency, Hz;  ``P_rc/N0``  ranging clock power to noise density,
dB-Hz;  ``B_L``  one-sided loop noise bandwidth, Hz;  ``T_sd``  symbol duration, s;  ``T_l``
correlator integration time, s;  ``Es/N0``  symbol energy to noise density, dB;  ``f_c``
downlink carrier, Hz;  ``T``  Doppler count time, s;  ``rho_L``  downlink carrier loop SNR, dB;
``P_C/N0``  uplink carrier power to noise density, dB-Hz;  ``G``  transponder turnaround ratio.

Which combination reproduces which paper number, and the parameters the paper omits, are
derived in docs/design/link-budget.md.
"""

from __future__ import annotations

import enum

import numpy as np
from numpy.typing import ArrayLike

from liaison_cli import constants
from liaison_cli.errors import InputError
from liaison_cli.measurements.link_budget import (
    require_finite,
    require_positive,
)

_C = constants.SPEED_OF_LIGHT_M_S

#: Chips per ranging-clock cycle of the CCSDS T2B/T4B codes: the range clock is "at one half of
#: the chip rate" (CCSDS 414.0-G, Pseudo-Noise (PN) Ranging Systems, section 2), T_c = 1/(2 f_rc).
CHIPS_PER_RANGE_CLOCK_CYCLE = 2.0


def _db_to_linear(value_db: np.ndarray) -> np.ndarray:
    return 10.0 ** (value_db / 10.0)


def _out(array: np.ndarray) -> np.ndarray:
    return array[()] if array.ndim == 0 else array


# ---------------------------------------------------------------------------------------------
# Combining the two legs into a two-way figure
# ---------------------------------------------------------------------------------------------


class LegCombination(enum.Enum):
    """How the uplink and downlink one-way sigmas make the two-way sigma.

    ``u`` is the uplink term, ``d`` the downlink term.
    """

    #: ``sqrt(u^2 + d^2)``: independent legs, round-trip error not halved. Reproduces the
    #: paper's PN ranging 2.98 m, and is eq. (rvsigma) itself for Doppler.
    RSS = "rss"
    #: ``sqrt((u^2 + d^2) / 2)``: quadratic mean. Reproduces the paper's time-derived 102.44 m.
    RMS = "rms"
    #: ``sqrt(u^2 + d^2) / 2``: independent legs, two-way range = half the round trip (the
    #: paper's own ``R = c (t4 - t1) / 2``). Not what the paper's Table uses.
    HALF_RSS = "half_rss"
    #: ``u + d``: fully correlated legs (a bound).
    SUM = "sum"
    #: ``(u + d) / 2``.
    MEAN = "mean"
    #: ``u`` only.
    UPLINK = "uplink"
    #: ``d`` only.
    DOWNLINK = "downlink"


def combine_legs(uplink: ArrayLike, downlink: ArrayLike, combination: LegCombination):
    """Return the two-way sigma from the per-leg sigmas (same unit as the inputs).

    Parameters
    ----------
    uplink, downlink : float or array
        Per-leg sigmas (or per-leg error terms), broadcasting against each other.
    combination : LegCombination
        The rule; see the members of `LegCombination`.
    """
    u = np.asarray(uplink, dtype=float)
    d = np.asarray(downlink, dtype=float)
    if not isinstance(combination, LegCombination):
        raise InputError(
            f"combination must be a LegCombination, one of "
            f"{[c.value for c in LegCombination]}; got {combination!r}."
        )
    rules = {
        LegCombination.RSS: lambda: np.hypot(u, d),
        LegCombination.RMS: lambda: np.hypot(u, d) / np.sqrt(2.0),
        LegCombination.HALF_RSS: lambda: np.hypot(u, d) / 2.0,
        LegCombination.SUM: lambda: u + d,
        LegCombination.MEAN: lambda: (u + d) / 2.0,
        LegCombination.UPLINK: lambda: np.broadcast_arrays(u, d)[0] * 1.0,
        LegCombination.DOWNLINK: lambda: np.broadcast_arrays(u, d)[1] * 1.0,
    }
    return _out(np.asarray(rules[combination]()))


# ---------------------------------------------------------------------------------------------
# Distance dependence
# ---------------------------------------------------------------------------------------------


def scale_with_distance_db(value_db: ArrayLike, distance_m: ArrayLike, reference_distance_m):
    """Return a received power ratio (C/N0, P_rc/N0, Es/N0, rho_L) moved to another distance, dB.

    ``value(d) = value(d_ref) - 20 log10(d / d_ref)``: the change of the free-space path loss,
    which is the same at every frequency. Everything else in the budget is held fixed.
    """
    value = require_finite("value_db", value_db, "dB")
    d = require_positive("distance_m", distance_m, "m")
    d_ref = require_positive("reference_distance_m", reference_distance_m, "m")
    return _out(value - 20.0 * np.log10(d / d_ref))


def component_to_noise_dbhz(c_n0_dbhz: ArrayLike, *, power_fraction_db: ArrayLike):
    """Return the power-to-noise density of one signal component, ``C/N0 + 10 log10(P_x/P_T)``.

    Parameters
    ----------
    c_n0_dbhz : float or array
        Total received C/N0, dB-Hz (`link_budget.LegBudget.c_n0_dbhz`).
    power_fraction_db : float or array
        Share of the total power in the component (ranging clock, residual carrier), dB <= 0:
        the modulation-index / power-split parameter of the full-budget model.
    """
    c_n0 = require_finite("c_n0_dbhz", c_n0_dbhz, "dB-Hz")
    fraction = require_finite("power_fraction_db", power_fraction_db, "dB")
    if np.any(fraction > 0.0):
        raise InputError(
            f"power_fraction_db must be <= 0 dB (a share of the total power); got "
            f"{power_fraction_db!r}."
        )
    return _out(c_n0 + fraction)


def es_n0_from_c_n0_db(
    c_n0_dbhz: ArrayLike, symbol_rate_sps: ArrayLike, *, power_fraction_db: ArrayLike = 0.0
):
    """Return the symbol SNR ``Es/N0 = C/N0 + 10 log10(P_d/P_T) - 10 log10(R_s)``, dB."""
    p_n0 = np.asarray(component_to_noise_dbhz(c_n0_dbhz, power_fraction_db=power_fraction_db))
    rate = require_positive("symbol_rate_sps", symbol_rate_sps, "symbol/s")
    return _out(p_n0 - 10.0 * np.log10(rate))


def loop_snr_db(carrier_to_noise_dbhz: ArrayLike, loop_bandwidth_hz: ArrayLike):
    """Return a carrier loop SNR ``rho_L = (P_C/N0) / B_L`` (linear-PLL theory), dB."""
    p_n0 = require_finite("carrier_to_noise_dbhz", carrier_to_noise_dbhz, "dB-Hz")
    b_l = require_positive("loop_bandwidth_hz", loop_bandwidth_hz, "Hz")
    return _out(p_n0 - 10.0 * np.log10(b_l))


# ---------------------------------------------------------------------------------------------
# PN ranging: eqs. (rsigma) and (rbias)
# ---------------------------------------------------------------------------------------------


def pn_range_sigma_one_way_m(
    *, range_clock_hz: ArrayLike, ranging_to_noise_dbhz: ArrayLike, loop_bandwidth_hz: ArrayLike
):
    """Return the one-way PN ranging sigma of a chip tracking loop, in m.

    Parameters
    ----------
    range_clock_hz : float or array
        Ranging clock frequency ``f_rc``, Hz (1 MHz in the paper).
    ranging_to_noise_dbhz : float or array
        Ranging clock power to noise density ``P_rc/N0``, dB-Hz (25 dB-Hz in the paper).
    loop_bandwidth_hz : float or array
        One-sided chip tracking loop noise bandwidth ``B_L``, Hz (1 Hz in the paper).

    Returns
    -------
    float or array
        ``sigma = c / (8 f_rc) sqrt(B_L / (P_rc/N0))``, m: paper eq. (rsigma), for a
        square-wave ranging clock (CCSDS 414.0-G-2). 2.107 m with the paper's values.
    """
    f_rc = require_positive("range_clock_hz", range_clock_hz, "Hz")
    p_n0 = _db_to_linear(require_finite("ranging_to_noise_dbhz", ranging_to_noise_dbhz, "dB-Hz"))
    b_l = require_positive("loop_bandwidth_hz", loop_bandwidth_hz, "Hz")
    return _out(_C / (8.0 * f_rc) * np.sqrt(b_l / p_n0))


def chip_mismatch_range_bias_m(
    *, chip_rate_offset_hz: ArrayLike, chip_rate_hz: ArrayLike, integration_time_s: ArrayLike
):
    """Return the range bias caused by a chip-rate mismatch, in m.

    Parameters
    ----------
    chip_rate_offset_hz : float or array
        Received minus local chip rate ``Delta f_chip``, Hz (100 Hz in the paper). Its sign is
        the sign of the bias.
    chip_rate_hz : float or array
        Chip rate ``f_chip``, chip/s; ``2 f_rc`` for the T2B code (`CHIPS_PER_RANGE_CLOCK_CYCLE`).
    integration_time_s : float or array
        ``T``, s. The paper does not give it; for a first-order chip tracking loop the
        steady-state lag behind a rate offset is this formula with ``T = 1 / B_L``, which
        `PnRanging.chip_mismatch_bias_m` uses by default (docs/design/link-budget.md).

    Returns
    -------
    float or array
        ``rho_bias = c Delta f_chip T / (4 f_chip)``, m: paper eq. (rbias).
    """
    offset = require_finite("chip_rate_offset_hz", chip_rate_offset_hz, "Hz")
    f_chip = require_positive("chip_rate_hz", chip_rate_hz, "chip/s")
    t = require_positive("integration_time_s", integration_time_s, "s")
    return _out(_C * offset * t / (4.0 * f_chip))


def pn_range_sigma_m(
    *,
    range_clock_hz: ArrayLike,
    loop_bandwidth_hz: ArrayLike,
    uplink_ranging_to_noise_dbhz: ArrayLike,
    downlink_ranging_to_noise_dbhz: ArrayLike,
    combination: LegCombination = LegCombination.RSS,
):
    """Return the two-way PN ranging sigma from the two legs' ``P_rc/N0``, in m.

    Each leg's one-way sigma is `pn_range_sigma_one_way_m` (eq. rsigma); ``combination``
    joins them. The default RSS reproduces the paper's 2.98 m (Table radioparam):
    ``sqrt(2) * 2.107 m``.
    """
    up = pn_range_sigma_one_way_m(
        range_clock_hz=range_clock_hz,
        ranging_to_noise_dbhz=uplink_ranging_to_noise_dbhz,
        loop_bandwidth_hz=loop_bandwidth_hz,
    )
    down = pn_range_sigma_one_way_m(
        range_clock_hz=range_clock_hz,
        ranging_to_noise_dbhz=downlink_ranging_to_noise_dbhz,
        loop_bandwidth_hz=loop_bandwidth_hz,
    )
    return combine_legs(up, down, combination)


# ---------------------------------------------------------------------------------------------
# Time-derived (telemetry/telecommand) ranging: eq. (tdrange)
# ---------------------------------------------------------------------------------------------


def time_derived_range_sigma_one_way_m(
    *, symbol_rate_sps: ArrayLike, correlator_time_s: ArrayLike, es_n0_db: ArrayLike
):
    """Return the one-way time-derived ranging sigma, in m.

    Parameters
    ----------
    symbol_rate_sps : float or array
        Symbol rate ``1 / T_sd``, symbol/s (4000 downlink, 2700 uplink in the paper).
    correlator_time_s : float or array
        Correlator integration time ``T_l``, s (0.5 s in the paper).
    es_n0_db : float or array
        Symbol-to-noise ratio ``Es/N0``, dB (-1 dB in the paper); used linear in the formula.

    Returns
    -------
    float or array
        ``sigma = 4 c T_sd^2 / (pi T_l Es/N0)``, m: paper eq. (tdrange), as printed (see
        docs/design/link-budget.md on its scaling). 60.07 m downlink, 131.83 m uplink.
    """
    rate = require_positive("symbol_rate_sps", symbol_rate_sps, "symbol/s")
    t_l = require_positive("correlator_time_s", correlator_time_s, "s")
    es_n0 = _db_to_linear(require_finite("es_n0_db", es_n0_db, "dB"))
    t_sd = 1.0 / rate
    return _out(4.0 * _C * t_sd**2 / (np.pi * t_l * es_n0))


def time_derived_range_sigma_m(
    *,
    correlator_time_s: ArrayLike,
    uplink_symbol_rate_sps: ArrayLike,
    downlink_symbol_rate_sps: ArrayLike,
    uplink_es_n0_db: ArrayLike,
    downlink_es_n0_db: ArrayLike,
    combination: LegCombination = LegCombination.RMS,
):
    """Return the two-way time-derived ranging sigma from the two legs, in m.

    Each leg is `time_derived_range_sigma_one_way_m` (eq. tdrange). The default RMS,
    ``sqrt((u^2 + d^2) / 2)``, reproduces the paper's 102.44 m (Table radioparam) and its
    "existing configuration would give 2700 m" (2719 m with a 500 symbol/s uplink).
    """
    up = time_derived_range_sigma_one_way_m(
        symbol_rate_sps=uplink_symbol_rate_sps,
        correlator_time_s=correlator_time_s,
        es_n0_db=uplink_es_n0_db,
    )
    down = time_derived_range_sigma_one_way_m(
        symbol_rate_sps=downlink_symbol_rate_sps,
        correlator_time_s=correlator_time_s,
        es_n0_db=downlink_es_n0_db,
    )
    return combine_legs(up, down, combination)


# ---------------------------------------------------------------------------------------------
# Two-way Doppler: eqs. (rvsigma) and (eqnsigmarangerate)
# ---------------------------------------------------------------------------------------------


def doppler_leg_terms_m_s(
    *,
    downlink_carrier_hz: ArrayLike,
    count_time_s: ArrayLike,
    downlink_loop_snr_db: ArrayLike,
    uplink_carrier_to_noise_dbhz: ArrayLike,
    uplink_loop_bandwidth_hz: ArrayLike,
    turnaround_ratio: ArrayLike = 1.0,
):
    """Return the uplink and downlink terms of the two-way Doppler sigma, in m/s.

    With ``k = c / (2 sqrt(2) pi f_c T)``: the uplink term is ``k G sqrt(B_L / (P_C/N0))``
    (transponder loop phase noise, turned around), the downlink term ``k sqrt(1 / rho_L)``.
    Their RSS is paper eq. (rvsigma).

    Returns
    -------
    (uplink_m_s, downlink_m_s) : tuple of float or array
    """
    f_c = require_positive("downlink_carrier_hz", downlink_carrier_hz, "Hz")
    t = require_positive("count_time_s", count_time_s, "s")
    rho_l = _db_to_linear(require_finite("downlink_loop_snr_db", downlink_loop_snr_db, "dB"))
    p_n0 = _db_to_linear(
        require_finite("uplink_carrier_to_noise_dbhz", uplink_carrier_to_noise_dbhz, "dB-Hz")
    )
    b_l = require_positive("uplink_loop_bandwidth_hz", uplink_loop_bandwidth_hz, "Hz")
    g = require_positive("turnaround_ratio", turnaround_ratio, "dimensionless")
    k = _C / (2.0 * np.sqrt(2.0) * np.pi * f_c * t)
    return _out(k * g * np.sqrt(b_l / p_n0)), _out(k * np.sqrt(1.0 / rho_l))


def doppler_range_rate_sigma_m_s(
    *,
    downlink_carrier_hz: ArrayLike,
    count_time_s: ArrayLike,
    downlink_loop_snr_db: ArrayLike,
    uplink_carrier_to_noise_dbhz: ArrayLike,
    uplink_loop_bandwidth_hz: ArrayLike,
    turnaround_ratio: ArrayLike = 1.0,
    combination: LegCombination = LegCombination.RSS,
):
    """Return the two-way Doppler range-rate sigma due to thermal noise, in m/s.

    Parameters
    ----------
    downlink_carrier_hz : float or array
        Downlink carrier ``f_c``, Hz.
    count_time_s : float or array
        Doppler count (integration) time ``T``, s. Not given by the paper.
    downlink_loop_snr_db : float or array
        Downlink carrier loop SNR ``rho_L``, dB. Not given by the paper.
    uplink_carrier_to_noise_dbhz : float or array
        Uplink carrier power to noise density ``P_C/N0`` at the transponder, dB-Hz.
    uplink_loop_bandwidth_hz : float or array
        Transponder carrier loop bandwidth ``B_L``, Hz.
    turnaround_ratio : float or array
        Transponder turnaround ratio ``G`` (1 in the paper).
    combination : LegCombination
        RSS (default) is paper eq. (rvsigma) exactly:
        ``sigma_V = c / (2 sqrt(2) pi f_c T) sqrt(1/rho_L + G^2 B_L / (P_C/N0))``
        (DSN 810-005, module 202).

    Returns
    -------
    float or array
        Two-way range-rate sigma, m/s. With the paper's values plus the chosen ``T = 1 s`` and
        ``rho_L = 30.8 dB`` it is 0.969 mm/s (Table radioparam: 0.97 mm/s).
    """
    up, down = doppler_leg_terms_m_s(
        downlink_carrier_hz=downlink_carrier_hz,
        count_time_s=count_time_s,
        downlink_loop_snr_db=downlink_loop_snr_db,
        uplink_carrier_to_noise_dbhz=uplink_carrier_to_noise_dbhz,
        uplink_loop_bandwidth_hz=uplink_loop_bandwidth_hz,
        turnaround_ratio=turnaround_ratio,
    )
    return combine_legs(up, down, combination)


def carrier_phase_noise_rad(loop_snr_db: ArrayLike):
    """Return the carrier phase-error sigma of a phase-locked loop, ``1 / sqrt(rho_L)``, rad."""
    return _out(1.0 / np.sqrt(_db_to_linear(require_finite("loop_snr_db", loop_snr_db, "dB"))))


def phase_noise_range_rate_sigma_m_s(
    *,
    transmit_carrier_hz: ArrayLike,
    count_time_s: ArrayLike,
    phase_noise_rad: ArrayLike,
    turnaround_ratio: ArrayLike = 1.0,
):
    """Return the two-way range-rate sigma from a Doppler phase noise, in m/s.

    Parameters
    ----------
    transmit_carrier_hz : float or array
        Transmitted (uplink) carrier ``f_t``, Hz; the received one is ``G f_t``.
    count_time_s : float or array
        Doppler count time ``t_c``, s.
    phase_noise_rad : float or array
        Phase noise sigma ``sigma_phi`` of one phase sample, rad.
    turnaround_ratio : float or array
        ``G``.

    Returns
    -------
    float or array
        ``sigma = sqrt(2) c / (2 G f_t t_c) * sigma_phi / (2 pi)``, m/s: paper eq.
        (eqnsigmarangerate) (Montenbruck & Gill 2000). The ``sqrt(2)`` is the difference of two
        phase samples, the 2 the two-way path. With ``sigma_phi^2 = 1/rho_L + G^2 B_L/(P_C/N0)``
        and ``G f_t = f_c`` it equals eq. (rvsigma).
    """
    f_t = require_positive("transmit_carrier_hz", transmit_carrier_hz, "Hz")
    t_c = require_positive("count_time_s", count_time_s, "s")
    sigma_phi = require_finite("phase_noise_rad", phase_noise_rad, "rad")
    if np.any(sigma_phi < 0.0):
        raise InputError(f"phase_noise_rad must be >= 0 rad; got {phase_noise_rad!r}.")
    g = require_positive("turnaround_ratio", turnaround_ratio, "dimensionless")
    return _out(np.sqrt(2.0) * _C / (2.0 * g * f_t * t_c) * sigma_phi / (2.0 * np.pi))


# ---------------------------------------------------------------------------------------------
