"""Radiometric error-model settings: per-leg signal-to-noise ratios at a reference distance
(`PnRanging`, `TimeDerivedRanging`, `DopplerTracking`), the sigmas they give at any distance
through the free-space path loss, their `NoiseTerm` tables for the link-budget agreement check
(``noise_from``, measurements/link_model.py), and the paper's settings.

The equations they evaluate, with the paper's equation numbers, are in
measurements/radiometric.py; docs/design/link-budget.md derives the parameters the paper omits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from liaison_cli import constants
from liaison_cli.errors import InputError
from liaison_cli.measurements.link_budget import (
    PAPER_DOWNLINK,
    PAPER_MAX_DISTANCE_M,
    PAPER_UPLINK,
    evaluate_leg,
    require_finite,
    require_positive,
)
from liaison_cli.measurements.radiometric import (
    CHIPS_PER_RANGE_CLOCK_CYCLE,
    LegCombination,
    chip_mismatch_range_bias_m,
    combine_legs,
    component_to_noise_dbhz,
    doppler_leg_terms_m_s,
    es_n0_from_c_n0_db,
    loop_snr_db,
    pn_range_sigma_one_way_m,
    scale_with_distance_db,
    time_derived_range_sigma_one_way_m,
)

_C = constants.SPEED_OF_LIGHT_M_S


# Settings: per-leg SNRs at a reference distance, sigmas at any distance
# ---------------------------------------------------------------------------------------------


def _distance_shift_db(distance_m: ArrayLike | None, reference_distance_m: float):
    """``-20 log10(d / d_ref)``, dB; 0 at the reference distance (``distance_m=None``)."""
    if distance_m is None:
        return np.float64(0.0)
    return np.asarray(scale_with_distance_db(0.0, distance_m, reference_distance_m))


@dataclass(frozen=True, slots=True, kw_only=True)
class NoiseTerm:
    """One SNR of an error model, as the power-to-noise density of its signal component.

    It ties the model to its leg's link budget: the budget gives the component
    ``C/N0(d_ref) + power_fraction_db`` (dB-Hz), the model's own value at its reference
    distance is ``given_dbhz``; the two agree when the scenario is consistent (a
    ``noise_from: reference`` link is refused otherwise, docs/design/link-budget.md).

    Attributes
    ----------
    leg : str
        ``"uplink"`` or ``"downlink"``: the budget whose C/N0 the component shares.
    key : str
        The model's field that holds the SNR (e.g. ``uplink_ranging_to_noise_dbhz``).
    quantity : str
        Its symbol (``P_rc/N0``, ``Es/N0``, ``P_C/N0``, ``rho_L``).
    given_dbhz : float
        The component's power-to-noise density at the reference distance, dB-Hz: the SNR
        itself for a density, ``Es/N0 + 10 log10 R_s`` for a symbol SNR, ``rho_L + 10 log10
        B_L`` for a loop SNR.
    given_text : str
        How ``given_dbhz`` follows from the key's value, for messages.
    fraction_key : str
        The model's field with the component's share of the leg's power, dB <= 0.
    power_fraction_db : float
        Its value.
    """

    leg: str
    key: str
    quantity: str
    given_dbhz: float
    given_text: str
    fraction_key: str
    power_fraction_db: float


def _check_settings(settings: object, positive: dict[str, str], finite: dict[str, str]) -> None:
    for name, unit in positive.items():
        require_positive(name, getattr(settings, name), unit)
    for name, unit in finite.items():
        require_finite(name, getattr(settings, name), unit)
    for name in ("uplink_power_fraction_db", "downlink_power_fraction_db"):
        fraction = float(require_finite(name, getattr(settings, name), "dB"))
        if fraction > 0.0:
            raise InputError(
                f"{name} must be <= 0 dB (a share of the leg's received power); got {fraction!r}."
            )
    if not isinstance(settings.combination, LegCombination):
        raise InputError(
            f"combination must be a LegCombination, one of "
            f"{[c.value for c in LegCombination]}; got {settings.combination!r}."
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class PnRanging:
    """PN ranging with a chip tracking loop on each leg.

    Parameters
    ----------
    range_clock_hz : float
        Ranging clock ``f_rc``, Hz.
    loop_bandwidth_hz : float
        Chip tracking loop bandwidth ``B_L``, Hz.
    uplink_ranging_to_noise_dbhz, downlink_ranging_to_noise_dbhz : float
        ``P_rc/N0`` of each leg at ``reference_distance_m``, dB-Hz. To anchor them on a link
        budget instead, use `component_to_noise_dbhz` on the legs' C/N0 there.
    reference_distance_m : float
        Distance at which the ``P_rc/N0`` hold, m.
    combination : LegCombination
        Two-way rule; RSS reproduces the paper.
    chip_rate_offset_hz : float
        Chip-rate mismatch ``Delta f_chip`` for `chip_mismatch_bias_m`, Hz.
    bias_integration_time_s : float or None
        ``T`` of eq. (rbias), s; None means ``1 / B_L`` (first-order loop lag).
    uplink_power_fraction_db, downlink_power_fraction_db : float
        Share of each leg's received power in the ranging clock, ``P_rc / P_T``, dB <= 0: ties
        ``P_rc/N0`` to the leg budget's C/N0 (`sigma_range_from_budget_m`, `noise_terms`).
    """

    range_clock_hz: float
    loop_bandwidth_hz: float
    uplink_ranging_to_noise_dbhz: float
    downlink_ranging_to_noise_dbhz: float
    reference_distance_m: float
    combination: LegCombination = LegCombination.RSS
    chip_rate_offset_hz: float = 0.0
    bias_integration_time_s: float | None = None
    uplink_power_fraction_db: float = 0.0
    downlink_power_fraction_db: float = 0.0

    def __post_init__(self) -> None:
        _check_settings(
            self,
            {"range_clock_hz": "Hz", "loop_bandwidth_hz": "Hz", "reference_distance_m": "m"},
            {
                "uplink_ranging_to_noise_dbhz": "dB-Hz",
                "downlink_ranging_to_noise_dbhz": "dB-Hz",
                "chip_rate_offset_hz": "Hz",
            },
        )
        if self.bias_integration_time_s is not None:
            require_positive("bias_integration_time_s", self.bias_integration_time_s, "s")

    def one_way_sigmas_m(self, distance_m: ArrayLike | None = None):
        """Return ``(uplink, downlink)`` one-way sigmas at ``distance_m`` (None: reference), m."""
        shift = _distance_shift_db(distance_m, self.reference_distance_m)
        return tuple(
            pn_range_sigma_one_way_m(
                range_clock_hz=self.range_clock_hz,
                loop_bandwidth_hz=self.loop_bandwidth_hz,
                ranging_to_noise_dbhz=snr + shift,
            )
            for snr in (self.uplink_ranging_to_noise_dbhz, self.downlink_ranging_to_noise_dbhz)
        )

    def sigma_range_m(self, distance_m: ArrayLike | None = None):
        """Return the two-way range sigma at ``distance_m`` (None: the reference distance), m.

        Grows linearly with distance (``P_rc/N0`` falls as ``d^-2``, sigma as its inverse root).
        """
        return combine_legs(*self.one_way_sigmas_m(distance_m), self.combination)

    def sigma_range_from_budget_m(self, uplink_c_n0_dbhz: ArrayLike, downlink_c_n0_dbhz: ArrayLike):
        """Return the two-way range sigma from the legs' budget C/N0 (dB-Hz, broadcasting), m:
        ``P_rc/N0 = C/N0 + power_fraction_db`` on each leg, then eq. (rsigma) and the
        combination."""
        legs = (
            (uplink_c_n0_dbhz, self.uplink_power_fraction_db),
            (downlink_c_n0_dbhz, self.downlink_power_fraction_db),
        )
        up, down = (
            pn_range_sigma_one_way_m(
                range_clock_hz=self.range_clock_hz,
                loop_bandwidth_hz=self.loop_bandwidth_hz,
                ranging_to_noise_dbhz=component_to_noise_dbhz(c_n0, power_fraction_db=fraction),
            )
            for c_n0, fraction in legs
        )
        return combine_legs(up, down, self.combination)

    def noise_terms(self) -> tuple[NoiseTerm, NoiseTerm]:
        """Return the uplink and downlink ``P_rc/N0`` as :class:`NoiseTerm` s."""
        return tuple(
            NoiseTerm(
                leg=leg,
                key=f"{leg}_ranging_to_noise_dbhz",
                quantity="P_rc/N0",
                given_dbhz=float(snr),
                given_text=f"{leg}_ranging_to_noise_dbhz {snr:.2f} dB-Hz",
                fraction_key=f"{leg}_power_fraction_db",
                power_fraction_db=float(fraction),
            )
            for leg, snr, fraction in (
                ("uplink", self.uplink_ranging_to_noise_dbhz, self.uplink_power_fraction_db),
                ("downlink", self.downlink_ranging_to_noise_dbhz, self.downlink_power_fraction_db),
            )
        )

    def chip_mismatch_bias_m(self):
        """Return the one-way range bias of eq. (rbias), m (independent of distance).

        ``f_chip = CHIPS_PER_RANGE_CLOCK_CYCLE * f_rc`` and ``T = bias_integration_time_s``
        or ``1 / B_L``.
        """
        t = self.bias_integration_time_s or 1.0 / self.loop_bandwidth_hz
        return chip_mismatch_range_bias_m(
            chip_rate_offset_hz=self.chip_rate_offset_hz,
            chip_rate_hz=CHIPS_PER_RANGE_CLOCK_CYCLE * self.range_clock_hz,
            integration_time_s=t,
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class TimeDerivedRanging:
    """Time-derived ranging from time stamps in the telemetry and telecommand frames.

    Parameters
    ----------
    correlator_time_s : float
        Correlator integration time ``T_l``, s.
    uplink_symbol_rate_sps, downlink_symbol_rate_sps : float
        Symbol rates ``1 / T_sd``, symbol/s.
    uplink_es_n0_db, downlink_es_n0_db : float
        ``Es/N0`` of each leg at ``reference_distance_m``, dB (`es_n0_from_c_n0_db` anchors
        them on a link budget).
    reference_distance_m : float
        Distance at which the ``Es/N0`` hold, m.
    combination : LegCombination
        Two-way rule; RMS reproduces the paper.
    uplink_power_fraction_db, downlink_power_fraction_db : float
        Share of each leg's received power in the data symbols, ``P_d / P_T``, dB <= 0: ties
        ``Es/N0`` to the leg budget's C/N0 (`es_n0_from_c_n0_db`).
    """

    correlator_time_s: float
    uplink_symbol_rate_sps: float
    downlink_symbol_rate_sps: float
    uplink_es_n0_db: float
    downlink_es_n0_db: float
    reference_distance_m: float
    combination: LegCombination = LegCombination.RMS
    uplink_power_fraction_db: float = 0.0
    downlink_power_fraction_db: float = 0.0

    def __post_init__(self) -> None:
        _check_settings(
            self,
            {
                "correlator_time_s": "s",
                "uplink_symbol_rate_sps": "symbol/s",
                "downlink_symbol_rate_sps": "symbol/s",
                "reference_distance_m": "m",
            },
            {"uplink_es_n0_db": "dB", "downlink_es_n0_db": "dB"},
        )

    def one_way_sigmas_m(self, distance_m: ArrayLike | None = None):
        """Return ``(uplink, downlink)`` one-way sigmas at ``distance_m`` (None: reference), m."""
        shift = _distance_shift_db(distance_m, self.reference_distance_m)
        return tuple(
            time_derived_range_sigma_one_way_m(
                symbol_rate_sps=rate,
                correlator_time_s=self.correlator_time_s,
                es_n0_db=es_n0 + shift,
            )
            for rate, es_n0 in (
                (self.uplink_symbol_rate_sps, self.uplink_es_n0_db),
                (self.downlink_symbol_rate_sps, self.downlink_es_n0_db),
            )
        )

    def sigma_range_m(self, distance_m: ArrayLike | None = None):
        """Return the two-way range sigma at ``distance_m`` (None: the reference distance), m.

        Grows as ``d^2`` (eq. tdrange is inverse in the linear ``Es/N0``).
        """
        return combine_legs(*self.one_way_sigmas_m(distance_m), self.combination)

    def sigma_range_from_budget_m(self, uplink_c_n0_dbhz: ArrayLike, downlink_c_n0_dbhz: ArrayLike):
        """Return the two-way range sigma from the legs' budget C/N0 (dB-Hz, broadcasting), m:
        ``Es/N0 = C/N0 + power_fraction_db - 10 log10 R_s`` on each leg, then eq. (tdrange)
        and the combination."""
        legs = (
            (uplink_c_n0_dbhz, self.uplink_symbol_rate_sps, self.uplink_power_fraction_db),
            (downlink_c_n0_dbhz, self.downlink_symbol_rate_sps, self.downlink_power_fraction_db),
        )
        up, down = (
            time_derived_range_sigma_one_way_m(
                symbol_rate_sps=rate,
                correlator_time_s=self.correlator_time_s,
                es_n0_db=es_n0_from_c_n0_db(c_n0, rate, power_fraction_db=fraction),
            )
            for c_n0, rate, fraction in legs
        )
        return combine_legs(up, down, self.combination)

    def noise_terms(self) -> tuple[NoiseTerm, NoiseTerm]:
        """Return the uplink and downlink ``Es/N0`` as data-power densities
        ``Es/N0 + 10 log10 R_s`` (:class:`NoiseTerm`)."""
        terms = []
        for leg, es_n0, rate, fraction in (
            ("uplink", self.uplink_es_n0_db, self.uplink_symbol_rate_sps,
             self.uplink_power_fraction_db),
            ("downlink", self.downlink_es_n0_db, self.downlink_symbol_rate_sps,
             self.downlink_power_fraction_db),
        ):  # fmt: skip
            density = float(es_n0 + 10.0 * np.log10(rate))
            terms.append(
                NoiseTerm(
                    leg=leg,
                    key=f"{leg}_es_n0_db",
                    quantity="Es/N0",
                    given_dbhz=density,
                    given_text=(
                        f"{leg}_es_n0_db {es_n0:.2f} dB + 10 log10({rate:g} symbol/s) = "
                        f"{density:.2f} dB-Hz"
                    ),
                    fraction_key=f"{leg}_power_fraction_db",
                    power_fraction_db=float(fraction),
                )
            )
        return tuple(terms)


@dataclass(frozen=True, slots=True, kw_only=True)
class DopplerTracking:
    """Coherent two-way Doppler (range-rate) tracking.

    Parameters
    ----------
    downlink_carrier_hz : float
        Downlink carrier ``f_c``, Hz.
    count_time_s : float
        Doppler count time ``T``, s.
    uplink_carrier_to_noise_dbhz : float
        Uplink ``P_C/N0`` at the transponder at ``reference_distance_m``, dB-Hz.
    uplink_loop_bandwidth_hz : float
        Transponder carrier loop bandwidth ``B_L``, Hz.
    downlink_loop_snr_db : float
        Downlink carrier loop SNR ``rho_L`` at ``reference_distance_m``, dB (`loop_snr_db`).
    reference_distance_m : float
        Distance at which the two SNRs hold, m.
    turnaround_ratio : float
        ``G``.
    combination : LegCombination
        RSS is eq. (rvsigma).
    uplink_power_fraction_db, downlink_power_fraction_db : float
        Share of each leg's received power in the residual carrier, ``P_C / P_T``, dB <= 0:
        ties the uplink ``P_C/N0`` and the downlink ``rho_L`` to the legs' budget C/N0.
    downlink_loop_bandwidth_hz : float
        Bandwidth of the downlink carrier loop, Hz: ``rho_L = (P_C/N0) / B_L`` (`loop_snr_db`)
        when ``rho_L`` follows the budget.
    """

    downlink_carrier_hz: float
    count_time_s: float
    uplink_carrier_to_noise_dbhz: float
    uplink_loop_bandwidth_hz: float
    downlink_loop_snr_db: float
    reference_distance_m: float
    turnaround_ratio: float = 1.0
    combination: LegCombination = LegCombination.RSS
    uplink_power_fraction_db: float = 0.0
    downlink_power_fraction_db: float = 0.0
    downlink_loop_bandwidth_hz: float = 1.0

    def __post_init__(self) -> None:
        _check_settings(
            self,
            {
                "downlink_carrier_hz": "Hz",
                "count_time_s": "s",
                "uplink_loop_bandwidth_hz": "Hz",
                "reference_distance_m": "m",
                "turnaround_ratio": "dimensionless",
                "downlink_loop_bandwidth_hz": "Hz",
            },
            {"uplink_carrier_to_noise_dbhz": "dB-Hz", "downlink_loop_snr_db": "dB"},
        )

    def leg_terms_m_s(self, distance_m: ArrayLike | None = None):
        """Return the ``(uplink, downlink)`` terms at ``distance_m`` (None: reference), m/s."""
        shift = _distance_shift_db(distance_m, self.reference_distance_m)
        return doppler_leg_terms_m_s(
            downlink_carrier_hz=self.downlink_carrier_hz,
            count_time_s=self.count_time_s,
            downlink_loop_snr_db=self.downlink_loop_snr_db + shift,
            uplink_carrier_to_noise_dbhz=self.uplink_carrier_to_noise_dbhz + shift,
            uplink_loop_bandwidth_hz=self.uplink_loop_bandwidth_hz,
            turnaround_ratio=self.turnaround_ratio,
        )

    def sigma_range_rate_m_s(self, distance_m: ArrayLike | None = None):
        """Return the two-way range-rate sigma at ``distance_m`` (None: reference), m/s.

        Grows linearly with distance (both SNRs fall as ``d^-2``).
        """
        return combine_legs(*self.leg_terms_m_s(distance_m), self.combination)

    def sigma_range_rate_from_budget_m_s(
        self, uplink_c_n0_dbhz: ArrayLike, downlink_c_n0_dbhz: ArrayLike
    ):
        """Return the two-way range-rate sigma from the legs' budget C/N0 (dB-Hz), m/s: the
        uplink ``P_C/N0 = C/N0 + power_fraction_db``, the downlink ``rho_L = (C/N0 +
        power_fraction_db) / B_L``, then eq. (rvsigma) and the combination."""
        up, down = doppler_leg_terms_m_s(
            downlink_carrier_hz=self.downlink_carrier_hz,
            count_time_s=self.count_time_s,
            downlink_loop_snr_db=loop_snr_db(
                component_to_noise_dbhz(
                    downlink_c_n0_dbhz, power_fraction_db=self.downlink_power_fraction_db
                ),
                self.downlink_loop_bandwidth_hz,
            ),
            uplink_carrier_to_noise_dbhz=component_to_noise_dbhz(
                uplink_c_n0_dbhz, power_fraction_db=self.uplink_power_fraction_db
            ),
            uplink_loop_bandwidth_hz=self.uplink_loop_bandwidth_hz,
            turnaround_ratio=self.turnaround_ratio,
        )
        return combine_legs(up, down, self.combination)

    def noise_terms(self) -> tuple[NoiseTerm, NoiseTerm]:
        """Return the uplink ``P_C/N0`` and the downlink ``rho_L`` as carrier densities
        (``rho_L + 10 log10 B_L``) (:class:`NoiseTerm`)."""
        down = float(self.downlink_loop_snr_db + 10.0 * np.log10(self.downlink_loop_bandwidth_hz))
        return (
            NoiseTerm(
                leg="uplink",
                key="uplink_carrier_to_noise_dbhz",
                quantity="P_C/N0",
                given_dbhz=float(self.uplink_carrier_to_noise_dbhz),
                given_text=f"uplink_carrier_to_noise_dbhz {self.uplink_carrier_to_noise_dbhz:.2f} "
                "dB-Hz",
                fraction_key="uplink_power_fraction_db",
                power_fraction_db=float(self.uplink_power_fraction_db),
            ),
            NoiseTerm(
                leg="downlink",
                key="downlink_loop_snr_db",
                quantity="rho_L",
                given_dbhz=down,
                given_text=(
                    f"downlink_loop_snr_db {self.downlink_loop_snr_db:.2f} dB + 10 log10("
                    f"{self.downlink_loop_bandwidth_hz:g} Hz) = {down:.2f} dB-Hz"
                ),
                fraction_key="downlink_power_fraction_db",
                power_fraction_db=float(self.downlink_power_fraction_db),
            ),
        )


# ---------------------------------------------------------------------------------------------
# The paper's radiometric parameters (Table radioparam), valid at the 89,000 km design distance
# ---------------------------------------------------------------------------------------------

#: Doppler count time, s. NOT in the paper: our choice (a conventional 1 s count).
PAPER_DOPPLER_COUNT_TIME_S = 1.0

#: Downlink carrier loop SNR rho_L, dB. NOT in the paper: our choice, the value that closes the
#: Table's 0.97 mm/s with T = 1 s and the Table's other values (docs/design/link-budget.md).
PAPER_DOPPLER_DOWNLINK_LOOP_SNR_DB = 30.8

#: Chip-rate mismatch, Hz (Table radioparam, "Chip rate difference").
PAPER_CHIP_RATE_OFFSET_HZ = 100.0

#: C/N0 of the paper's uplink and downlink budgets at 89,000 km, dB-Hz (32.49 and 41.52:
#: link_budget.PAPER_UPLINK / PAPER_DOWNLINK, 3 dB margin).
PAPER_UPLINK_C_N0_DBHZ = float(evaluate_leg(PAPER_UPLINK, PAPER_MAX_DISTANCE_M).c_n0_dbhz)
PAPER_DOWNLINK_C_N0_DBHZ = float(evaluate_leg(PAPER_DOWNLINK, PAPER_MAX_DISTANCE_M).c_n0_dbhz)

#: The power splits that tie the Table's SNRs to its budgets at 89,000 km (the paper gives no
#: modulation index; derived like the G/T, docs/design/link-budget.md section 4): the share
#: of each leg's C/N0 in the ranging clock (25 dB-Hz: -7.49 dB up, -16.52 dB down), in the
#: residual carrier (uplink P_C/N0 25 dB-Hz: -7.49 dB; downlink rho_L 30.8 dB in 1 Hz:
#: -10.72 dB) and in the data (Es/N0 -1 dB at 4000 symbol/s: -6.50 dB down). On the uplink
#: the Table's Es/N0 = -1 dB at 2700 symbol/s needs 0.82 dB more than all of the uplink's
#: power: no split reaches it, so the default is 0 dB (all the power in the data) and the
#: paper's time-derived case states the extra power (scenarios/paper/time_derived.yaml).
PAPER_PN_POWER_FRACTION_DB = (25.0 - PAPER_UPLINK_C_N0_DBHZ, 25.0 - PAPER_DOWNLINK_C_N0_DBHZ)
PAPER_CARRIER_POWER_FRACTION_DB = (
    25.0 - PAPER_UPLINK_C_N0_DBHZ,
    30.8 - PAPER_DOWNLINK_C_N0_DBHZ,
)
PAPER_DATA_POWER_FRACTION_DB = (
    0.0,
    -1.0 + 10.0 * float(np.log10(4000.0)) - PAPER_DOWNLINK_C_N0_DBHZ,
)

#: PN ranging: f_rc = 1 MHz, P_rc/N0 = 25 dB-Hz on both legs, B_L = 1 Hz (Table radioparam);
#: RSS of the legs gives the Table's 2.98 m.
PAPER_PN_RANGING = PnRanging(
    range_clock_hz=1.0e6,
    loop_bandwidth_hz=1.0,
    uplink_ranging_to_noise_dbhz=25.0,
    downlink_ranging_to_noise_dbhz=25.0,
    reference_distance_m=PAPER_MAX_DISTANCE_M,
    combination=LegCombination.RSS,
    chip_rate_offset_hz=PAPER_CHIP_RATE_OFFSET_HZ,
    uplink_power_fraction_db=PAPER_PN_POWER_FRACTION_DB[0],
    downlink_power_fraction_db=PAPER_PN_POWER_FRACTION_DB[1],
)

#: Time-derived ranging: T_l = 0.5 s, Es/N0 = -1 dB on both legs, 2700 / 4000 symbol/s
#: (Table radioparam); RMS of the legs gives the Table's 102.44 m.
PAPER_TIME_DERIVED_RANGING = TimeDerivedRanging(
    correlator_time_s=0.5,
    uplink_symbol_rate_sps=2700.0,
    downlink_symbol_rate_sps=4000.0,
    uplink_es_n0_db=-1.0,
    downlink_es_n0_db=-1.0,
    reference_distance_m=PAPER_MAX_DISTANCE_M,
    combination=LegCombination.RMS,
    uplink_power_fraction_db=PAPER_DATA_POWER_FRACTION_DB[0],
    downlink_power_fraction_db=PAPER_DATA_POWER_FRACTION_DB[1],
)

#: Two-way Doppler: f_c = 2200 MHz (downlink), G = 1, B_L = 1 Hz, P_C/N0 = 25 dB-Hz (the Table's
#: only power-to-noise figure, taken for the uplink carrier) from Table radioparam, plus the two
#: chosen values above; eq. (rvsigma) gives 0.969 mm/s (Table: 0.97 mm/s).
PAPER_DOPPLER = DopplerTracking(
    downlink_carrier_hz=2200e6,
    count_time_s=PAPER_DOPPLER_COUNT_TIME_S,
    uplink_carrier_to_noise_dbhz=25.0,
    uplink_loop_bandwidth_hz=1.0,
    downlink_loop_snr_db=PAPER_DOPPLER_DOWNLINK_LOOP_SNR_DB,
    reference_distance_m=PAPER_MAX_DISTANCE_M,
    turnaround_ratio=1.0,
    combination=LegCombination.RSS,
    uplink_power_fraction_db=PAPER_CARRIER_POWER_FRACTION_DB[0],
    downlink_power_fraction_db=PAPER_CARRIER_POWER_FRACTION_DB[1],
    downlink_loop_bandwidth_hz=1.0,
)
