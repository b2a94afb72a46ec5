"""Crosslink link budget: EIRP, free-space path loss, polarisation loss, C/N0, Eb/N0 and margin.

Pure functions on floats or numpy arrays (they broadcast), plus a frozen `LinkLeg` per
direction and `evaluate_leg(leg, distance_m)`, batched over distances.

Legend
------
``EIRP``  equivalent isotropic radiated power, dBW;  ``FSPL``  free-space path loss, dB;
``G/T``   receiver figure of merit, dB/K;  ``C/N0``  carrier (total received power) to noise
density, dB-Hz;  ``Eb/N0``  energy per bit to noise density, dB.  Losses are positive dB.

All equations, the paper's parameters and the derivation of the default G/T are in
docs/design/link-budget.md.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from liaison_cli import constants
from liaison_cli.errors import InputError

#: Boltzmann's constant in dBW/(K Hz): 10 log10(k) = -228.599 (k exact, SI 2019).
BOLTZMANN_DBW_PER_K_HZ = 10.0 * np.log10(constants.BOLTZMANN_J_K)


# ---------------------------------------------------------------------------------------------
# Input checks (shared with radiometric.py)
# ---------------------------------------------------------------------------------------------


def require_positive(name: str, value: ArrayLike, unit: str) -> np.ndarray:
    """Return ``value`` as a float array, or raise ValueError if any element is not > 0.

    NaN and infinities are refused too. The message names the argument, its unit, the first
    offending value and the fix.
    """
    array = np.asarray(value, dtype=float)
    bad = ~(np.isfinite(array) & (array > 0.0))
    if np.any(bad):
        first = float(array[bad].flat[0])
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = "" if array.ndim == 0 else f" (element {index})"
        raise InputError(
            f"{name} must be a positive, finite number ({unit}); got {first!r}{where}. "
            f"Pass {name} > 0 ({unit})."
        )
    return array


def require_finite(name: str, value: ArrayLike, unit: str) -> np.ndarray:
    """Return ``value`` as a float array, or raise ValueError if any element is NaN or infinite."""
    array = np.asarray(value, dtype=float)
    bad = ~np.isfinite(array)
    if np.any(bad):
        raise InputError(
            f"{name} must be a finite number ({unit}); got {float(array[bad].flat[0])!r}. "
            f"Pass a finite {name} ({unit})."
        )
    return array


def _out(array: np.ndarray) -> np.ndarray:
    """Return 0-d results as numpy scalars, others unchanged."""
    return array[()] if array.ndim == 0 else array


# ---------------------------------------------------------------------------------------------
# Budget terms
# ---------------------------------------------------------------------------------------------


def eirp_dbw(tx_power_dbw: ArrayLike, tx_losses_db: ArrayLike, tx_gain_dbi: ArrayLike):
    """Return the equivalent isotropic radiated power, in dBW.

    Parameters
    ----------
    tx_power_dbw : float or array
        Transmitter output power, dBW.
    tx_losses_db : float or array
        Losses between the power amplifier and the antenna (cables, diplexer), positive dB.
    tx_gain_dbi : float or array
        Transmit antenna gain towards the receiver, dBi.

    Returns
    -------
    float or array
        ``EIRP = P_t - L_t + G_t``, dBW (paper Table radioparam, "TX power", "TX path losses",
        "TX antenna gain").
    """
    p = require_finite("tx_power_dbw", tx_power_dbw, "dBW")
    loss = require_finite("tx_losses_db", tx_losses_db, "dB")
    gain = require_finite("tx_gain_dbi", tx_gain_dbi, "dBi")
    return _out(p - loss + gain)


def free_space_path_loss_db(distance_m: ArrayLike, carrier_hz: ArrayLike):
    """Return the free-space path loss between isotropic antennas, in dB.

    Parameters
    ----------
    distance_m : float or array
        Transmitter-receiver distance, m, > 0.
    carrier_hz : float or array
        Carrier frequency, Hz, > 0. Broadcasts against ``distance_m``.

    Returns
    -------
    float or array
        ``FSPL = 20 log10(4 pi d f / c)``, dB.

    Notes
    -----
    Friis' transmission formula with ``lambda = c / f``; identical to the
    ``32.45 + 20 log10(f / MHz) + 20 log10(d / km)`` form (ITU-R P.525-4, eq. 4, rounds the
    constant ``20 log10(4 pi 1e9 / c) = 32.448`` to 32.4).
    """
    d = require_positive("distance_m", distance_m, "m")
    f = require_positive("carrier_hz", carrier_hz, "Hz")
    return _out(20.0 * np.log10(4.0 * np.pi * d * f / constants.SPEED_OF_LIGHT_M_S))


def polarisation_loss_db(
    tx_axial_ratio_db: ArrayLike,
    rx_axial_ratio_db: ArrayLike,
    *,
    tilt_angle_rad: ArrayLike = np.pi / 2,
    same_sense: bool = True,
):
    """Return the polarisation mismatch loss between two elliptically polarised antennas, in dB.

    Parameters
    ----------
    tx_axial_ratio_db, rx_axial_ratio_db : float or array
        Axial ratios of the transmit and receive antennas, dB (0 dB: circular; large: linear).
    tilt_angle_rad : float or array
        Angle between the major axes of the two polarisation ellipses, rad. The default
        ``pi / 2`` is the worst case that link budgets quote.
    same_sense : bool
        True if both antennas have the same hand (e.g. both RHCP), False for opposite hands.

    Returns
    -------
    float or array
        ``-10 log10(PLF) >= 0``, dB, with the polarisation loss factor

        ``PLF = [(1 + r_t^2)(1 + r_r^2) +- 4 r_t r_r + (1 - r_t^2)(1 - r_r^2) cos(2 tau)]
        / [2 (1 + r_t^2)(1 + r_r^2)]``,

        ``r = 10^(AR/20)`` (voltage axial ratio), ``+`` for the same sense.

    Notes
    -----
    The projection ``|e_t . e_r*|^2`` of two unit Jones vectors, written with axial ratios
    (tests/unit/measurements/test_link_budget.py checks it against the Jones vectors). Two
    3 dB axial-ratio antennas give 0.51 dB in the worst case: the paper's 0.5 dB (Table
    radioparam, "Polarisation loss").
    """
    ar_t = require_finite("tx_axial_ratio_db", tx_axial_ratio_db, "dB")
    ar_r = require_finite("rx_axial_ratio_db", rx_axial_ratio_db, "dB")
    if np.any(ar_t < 0.0) or np.any(ar_r < 0.0):
        raise InputError(
            "axial ratios must be >= 0 dB (0 dB is circular); got "
            f"tx_axial_ratio_db={tx_axial_ratio_db!r}, rx_axial_ratio_db={rx_axial_ratio_db!r}."
        )
    tau = require_finite("tilt_angle_rad", tilt_angle_rad, "rad")
    r_t, r_r = 10.0 ** (ar_t / 20.0), 10.0 ** (ar_r / 20.0)
    sense = 1.0 if same_sense else -1.0
    a = (1.0 + r_t**2) * (1.0 + r_r**2)
    plf = (a + sense * 4.0 * r_t * r_r + (1.0 - r_t**2) * (1.0 - r_r**2) * np.cos(2.0 * tau)) / (
        2.0 * a
    )
    with np.errstate(divide="ignore"):
        return _out(-10.0 * np.log10(np.clip(plf, 0.0, 1.0)))


def carrier_to_noise_dbhz(
    eirp_dbw: ArrayLike,
    path_loss_db: ArrayLike,
    rx_g_over_t_db_k: ArrayLike,
    *,
    polarisation_loss_db: ArrayLike = 0.0,
    other_losses_db: ArrayLike = 0.0,
):
    """Return the received carrier-to-noise-density ratio C/N0, in dB-Hz.

    Parameters
    ----------
    eirp_dbw : float or array
        Transmitter EIRP, dBW (`eirp_dbw`).
    path_loss_db : float or array
        Free-space path loss, dB (`free_space_path_loss_db`).
    rx_g_over_t_db_k : float or array
        Receiver figure of merit G/T, dB/K.
    polarisation_loss_db, other_losses_db : float or array
        Polarisation mismatch and any further losses (pointing, receive line), positive dB.

    Returns
    -------
    float or array
        ``C/N0 = EIRP - FSPL - L_pol - L_other + G/T - 10 log10(k)``, dB-Hz, with
        ``-10 log10(k) = 228.6`` dBW/(K Hz).
    """
    terms = [
        require_finite("eirp_dbw", eirp_dbw, "dBW"),
        require_finite("path_loss_db", path_loss_db, "dB"),
        require_finite("rx_g_over_t_db_k", rx_g_over_t_db_k, "dB/K"),
        require_finite("polarisation_loss_db", polarisation_loss_db, "dB"),
        require_finite("other_losses_db", other_losses_db, "dB"),
    ]
    eirp, fspl, g_over_t, l_pol, l_other = terms
    return _out(eirp - fspl - l_pol - l_other + g_over_t - BOLTZMANN_DBW_PER_K_HZ)


def eb_n0_db(c_n0_dbhz: ArrayLike, data_rate_bps: ArrayLike):
    """Return the energy-per-bit to noise-density ratio Eb/N0 at a data rate, in dB.

    Parameters
    ----------
    c_n0_dbhz : float or array
        Received C/N0, dB-Hz (all the power in the data, as in the paper's budget).
    data_rate_bps : float or array
        Information bit rate, bit/s, > 0.

    Returns
    -------
    float or array
        ``Eb/N0 = C/N0 - 10 log10(R_b)``, dB.
    """
    c_n0 = require_finite("c_n0_dbhz", c_n0_dbhz, "dB-Hz")
    rate = require_positive("data_rate_bps", data_rate_bps, "bit/s")
    return _out(c_n0 - 10.0 * np.log10(rate))


def link_margin_db(eb_n0_db: ArrayLike, required_eb_n0_db: ArrayLike):
    """Return the link margin ``Eb/N0 - (Eb/N0)_required``, in dB."""
    have = require_finite("eb_n0_db", eb_n0_db, "dB")
    need = require_finite("required_eb_n0_db", required_eb_n0_db, "dB")
    return _out(have - need)


# ---------------------------------------------------------------------------------------------
# One direction of the crosslink
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkLeg:
    """The budget parameters of one direction (leg) of a crosslink.

    Parameters
    ----------
    carrier_hz : float
        Carrier frequency, Hz, > 0.
    tx_power_dbw : float
        Transmitter output power, dBW.
    tx_losses_db : float
        Transmit line losses, positive dB.
    tx_gain_dbi : float
        Transmit antenna gain, dBi.
    polarisation_loss_db : float
        Polarisation mismatch loss, positive dB (`polarisation_loss_db`).
    rx_g_over_t_db_k : float
        Receiver G/T, dB/K. The paper does not give it; `PAPER_DOWNLINK` and `PAPER_UPLINK`
        carry the values derived with `rx_g_over_t_for_margin_db_k` so that each leg closes
        with the paper's 3 dB margin at 89,000 km (docs/design/link-budget.md).
    data_rate_bps : float
        Information bit rate, bit/s, > 0.
    required_eb_n0_db : float
        Eb/N0 needed for the target bit error rate, dB.
    other_losses_db : float
        Any further losses (pointing, receive line, implementation), positive dB.
    name : str
        A label for tables ("downlink", "uplink").
    """

    carrier_hz: float
    tx_power_dbw: float
    tx_losses_db: float
    tx_gain_dbi: float
    polarisation_loss_db: float
    rx_g_over_t_db_k: float
    data_rate_bps: float
    required_eb_n0_db: float
    other_losses_db: float = 0.0
    name: str = "leg"

    def __post_init__(self) -> None:
        require_positive("carrier_hz", self.carrier_hz, "Hz")
        require_positive("data_rate_bps", self.data_rate_bps, "bit/s")
        for field in (
            "tx_power_dbw",
            "tx_losses_db",
            "tx_gain_dbi",
            "polarisation_loss_db",
            "rx_g_over_t_db_k",
            "required_eb_n0_db",
            "other_losses_db",
        ):
            require_finite(field, getattr(self, field), "dB")

    @property
    def eirp_dbw(self) -> float:
        """EIRP of the leg, dBW."""
        return float(eirp_dbw(self.tx_power_dbw, self.tx_losses_db, self.tx_gain_dbi))


@dataclass(frozen=True, slots=True, kw_only=True)
class LegBudget:
    """The budget of one leg at one or more distances; every array has the shape of distance_m.

    Attributes
    ----------
    distance_m : ndarray
        Transmitter-receiver distance, m.
    eirp_dbw : ndarray
        EIRP, dBW (the same at every distance).
    path_loss_db : ndarray
        Free-space path loss, dB.
    c_n0_dbhz : ndarray
        Received C/N0, dB-Hz.
    eb_n0_db : ndarray
        Eb/N0 at the leg's data rate, dB.
    margin_db : ndarray
        ``Eb/N0 - (Eb/N0)_required``, dB.
    """

    distance_m: np.ndarray
    eirp_dbw: np.ndarray
    path_loss_db: np.ndarray
    c_n0_dbhz: np.ndarray
    eb_n0_db: np.ndarray
    margin_db: np.ndarray


def evaluate_leg(leg: LinkLeg, distance_m: ArrayLike) -> LegBudget:
    """Return the budget of ``leg`` at each distance.

    Parameters
    ----------
    leg : LinkLeg
        The leg's parameters.
    distance_m : float or array, shape ``(...)``
        Transmitter-receiver distances, m, > 0.

    Returns
    -------
    LegBudget
        Arrays of the shape of ``distance_m`` (0-d for a scalar).
    """
    d = require_positive("distance_m", distance_m, "m")
    eirp = np.full(d.shape, leg.eirp_dbw)
    fspl = np.asarray(free_space_path_loss_db(d, leg.carrier_hz))
    c_n0 = np.asarray(
        carrier_to_noise_dbhz(
            eirp,
            fspl,
            leg.rx_g_over_t_db_k,
            polarisation_loss_db=leg.polarisation_loss_db,
            other_losses_db=leg.other_losses_db,
        )
    )
    eb_n0 = np.asarray(eb_n0_db(c_n0, leg.data_rate_bps))
    margin = np.asarray(link_margin_db(eb_n0, leg.required_eb_n0_db))
    return LegBudget(
        distance_m=d,
        eirp_dbw=eirp,
        path_loss_db=fspl,
        c_n0_dbhz=c_n0,
        eb_n0_db=eb_n0,
        margin_db=margin,
    )


def rx_g_over_t_for_margin_db_k(leg: LinkLeg, distance_m: ArrayLike, margin_db: ArrayLike):
    """Return the receiver G/T that gives ``leg`` exactly ``margin_db`` at ``distance_m``, dB/K.

    The margin is linear in G/T with unit slope, so the answer is the leg's own G/T shifted by
    the missing margin: ``G/T + (margin_db - margin(distance_m))``. ``leg.rx_g_over_t_db_k`` is
    therefore irrelevant to the result.
    """
    target = require_finite("margin_db", margin_db, "dB")
    budget = evaluate_leg(leg, distance_m)
    return _out(leg.rx_g_over_t_db_k + (target - budget.margin_db))


# ---------------------------------------------------------------------------------------------
# The paper's inter-satellite link (Table radioparam, section "A Lunar CubeSat scenario")
# ---------------------------------------------------------------------------------------------

#: Maximum LUMIO-LPF distance, m: the budget's design point (section "A Lunar CubeSat scenario").
PAPER_MAX_DISTANCE_M = 89_000e3

#: Minimum LUMIO-LPF distance, m (section "A Lunar CubeSat scenario").
PAPER_MIN_DISTANCE_M = 31_000e3

#: Link margin of both legs at the maximum distance, dB (Table radioparam, "Link Margin").
PAPER_LINK_MARGIN_DB = 3.0


def _paper_leg(**parameters: float | str) -> LinkLeg:
    """Build a Table-radioparam leg whose G/T closes it with 3 dB margin at 89,000 km."""
    leg = LinkLeg(rx_g_over_t_db_k=0.0, **parameters)
    g_over_t = rx_g_over_t_for_margin_db_k(leg, PAPER_MAX_DISTANCE_M, PAPER_LINK_MARGIN_DB)
    return dataclasses.replace(leg, rx_g_over_t_db_k=float(g_over_t))


#: Downlink (Table radioparam, "Downlink" column): 2200 MHz, 3 dBW, 1 dB, 6.5 dBi, 0.5 dB,
#: 4000 bit/s, 2.5 dB required. Derived G/T = +3.21 dB/K (docs/design/link-budget.md).
PAPER_DOWNLINK = _paper_leg(
    name="downlink",
    carrier_hz=2200e6,
    tx_power_dbw=3.0,
    tx_losses_db=1.0,
    tx_gain_dbi=6.5,
    polarisation_loss_db=0.5,
    data_rate_bps=4000.0,
    required_eb_n0_db=2.5,
)

#: Uplink (Table radioparam, "Uplink" column): 2100 MHz, 3 dBW, 1 dB, 23.6 dBi, 0.5 dB,
#: 500 bit/s, 2.5 dB required. Derived G/T = -23.33 dB/K (docs/design/link-budget.md).
PAPER_UPLINK = _paper_leg(
    name="uplink",
    carrier_hz=2100e6,
    tx_power_dbw=3.0,
    tx_losses_db=1.0,
    tx_gain_dbi=23.6,
    polarisation_loss_db=0.5,
    data_rate_bps=500.0,
    required_eb_n0_db=2.5,
)

#: Default receiver G/T of the paper's downlink receiver, dB/K (derived, see PAPER_DOWNLINK).
PAPER_DOWNLINK_RX_G_OVER_T_DB_K = PAPER_DOWNLINK.rx_g_over_t_db_k

#: Default receiver G/T of the paper's uplink receiver, dB/K (derived, see PAPER_UPLINK).
PAPER_UPLINK_RX_G_OVER_T_DB_K = PAPER_UPLINK.rx_g_over_t_db_k
