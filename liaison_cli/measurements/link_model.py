"""A crosslink's live model: its two ends, budget legs, error models, schedule and biases, and
the sigmas its measurements get at a distance.

`Crosslink` is what ``scenario.assemble`` builds from a ``links:`` entry and what the
measurement simulation and the filter ask for sigmas; `evaluate_link` gives the whole picture
at some distances (both legs' budgets, every method's sigma) for ``liaison linkbudget``.

Legend: the *initiator* transmits the uplink and receives the downlink, so the two-way
measurement is formed there; the *transponder* turns the uplink around as the downlink
(measurements/observables.py, docs/design/measurements.md).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from liaison_cli.errors import InputError
from liaison_cli.frames import Primary
from liaison_cli.measurements.error_models import (
    DopplerTracking,
    NoiseTerm,
    PnRanging,
    TimeDerivedRanging,
)
from liaison_cli.measurements.link_budget import LegBudget, LinkLeg, evaluate_leg, require_positive
from liaison_cli.measurements.observables import Observable
from liaison_cli.measurements.radiometric import (
    CHIPS_PER_RANGE_CLOCK_CYCLE,
)
from liaison_cli.measurements.schedule import in_windows, measurement_epochs

#: The scenario file's spellings of the observables a two-way crosslink can produce (range in
#: m, range-rate in m/s): the values of :class:`Observable`.
OBSERVABLES = tuple(o.value for o in Observable)


class RangingMethod(enum.Enum):
    """Which error model the range measurements of a link follow."""

    #: Pseudo-noise ranging with a chip tracking loop, paper eq. (rsigma).
    PN = "pn"
    #: Time-derived (telemetry/telecommand time-stamp) ranging, paper eq. (tdrange).
    TIME_DERIVED = "time_derived"


class NoiseSource(enum.Enum):
    """Where the SNRs behind a link's derived sigmas come from (docs/design/link-budget.md)."""

    #: Each error model's SNRs, given at its reference distance and moved with the free-space
    #: loss (the paper's Table radioparam). The legs' budgets must agree with them within
    #: NOISE_AGREEMENT_DB at that distance (`noise_disagreements`), or the scenario is refused.
    REFERENCE = "reference"
    #: Each leg's budget C/N0 at the noise distance (transmit power, losses, gains, G/T,
    #: path loss), times the model's power fraction of each component.
    BUDGET = "budget"


#: Most a leg's budget may differ from a reference-distance SNR of a ``noise_from:
#: reference`` link, dB.
NOISE_AGREEMENT_DB = 0.1


class NoiseDistance(enum.Enum):
    """At which distance the derived sigmas of a link's measurements are evaluated."""

    #: The largest distance of the arc, for every measurement: the paper's approach (its Table
    #: radioparam budget is "based on the maximum inter-satellite distance").
    WORST_CASE = "worst_case"
    #: Each measurement's own distance: sigmas follow the free-space loss.
    ACTUAL = "actual"


@dataclass(frozen=True, slots=True, kw_only=True)
class Crosslink:
    """A two-way crosslink: who measures, its budget, error models, schedule and biases.

    Parameters
    ----------
    name : str
        Label for tables and results.
    initiator, transponder : str
        Spacecraft names of the two ends (module legend).
    uplink, downlink : LinkLeg or None
        Initiator -> transponder and transponder -> initiator budgets; None (both) for a link
        whose every measured observable has a given sigma and no budget (it always closes).
    ranging_method : RangingMethod
        The model of the range sigma (`ranging`).
    pn_ranging : PnRanging
        PN ranging model (kept even when time-derived ranging is chosen, for comparison).
    time_derived_ranging : TimeDerivedRanging
        Time-derived ranging model (kept likewise).
    doppler : DopplerTracking
        Two-way Doppler range-rate model.
    measurements : tuple of Observable
        Observables produced, without repeats, in scenario order.
    cadence_s : float
        Time between measurements, s.
    light_time : bool
        Range with light-time correction (measurements.kernels.light_time_range); range only.
    noise_distance : NoiseDistance
        Where derived sigmas are evaluated (`noise_distance_m`).
    given_sigma_range_m, given_sigma_range_rate_m_s : float or None
        Sigmas that replace the derived ones (m, m/s), or None.
    bias_range_m, bias_range_rate_m_s : float
        Constant additive biases of the measurements, m and m/s.
    clock_offset_s, clock_drift_s_per_s : float
        Relative clock error of the two ends at the epoch (s) and its rate (s/s): the
        measurements gain ``c (offset + drift t)`` (range) and ``c drift`` (range-rate).
        None: the link has no clock model.
    tracking_windows_s : tuple of (start_s, stop_s)
        Times the link may measure, s; empty means always.
    occultation_bodies : tuple[Primary, ...]
        Bodies whose spheres block the line of sight.
    min_margin_db : float or None
        The link measures only while both legs' margins are at least this, dB (0 dB: the
        receiver still decodes at its required Eb/N0); None measures whatever the margin.
    noise_from : NoiseSource
        Whether derived sigmas follow the error models' reference-distance SNRs (the default)
        or the legs' budgets (`NoiseSource`).
    """

    name: str
    initiator: str
    transponder: str
    uplink: LinkLeg | None
    downlink: LinkLeg | None
    ranging_method: RangingMethod
    pn_ranging: PnRanging
    time_derived_ranging: TimeDerivedRanging
    doppler: DopplerTracking
    measurements: tuple[Observable, ...] = (Observable.RANGE,)
    cadence_s: float = 60.0
    light_time: bool = False
    noise_distance: NoiseDistance = NoiseDistance.WORST_CASE
    given_sigma_range_m: float | None = None
    given_sigma_range_rate_m_s: float | None = None
    bias_range_m: float = 0.0
    bias_range_rate_m_s: float = 0.0
    clock_offset_s: float | None = None  # None: no clock model
    clock_drift_s_per_s: float | None = None
    tracking_windows_s: tuple[tuple[float, float], ...] = ()
    occultation_bodies: tuple[Primary, ...] = (Primary.MOON, Primary.EARTH)
    min_margin_db: float | None = 0.0
    noise_from: NoiseSource = NoiseSource.REFERENCE

    #: Every crosslink here is two-way (STYLE.md's ``is_two_way``); one-way is not modelled.
    is_two_way: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if self.initiator == self.transponder:
            raise InputError(f"a crosslink needs two ends; got {self.initiator!r} twice.")
        if not self.measurements or any(not isinstance(m, Observable) for m in self.measurements):
            raise InputError(
                f"measurements must be a non-empty tuple of Observable ({', '.join(OBSERVABLES)}); "
                f"got {self.measurements!r}."
            )
        if len(set(self.measurements)) != len(self.measurements):
            raise InputError(f"measurements repeat an observable: {self.measurements!r}.")
        if self.light_time and Observable.RANGE not in self.measurements:
            raise InputError("light_time applies to range; this link measures no range.")
        require_positive("cadence_s", self.cadence_s, "s")
        for name, unit in (("given_sigma_range_m", "m"), ("given_sigma_range_rate_m_s", "m/s")):
            if getattr(self, name) is not None:
                require_positive(name, getattr(self, name), unit)
        for start_s, stop_s in self.tracking_windows_s:
            if not stop_s > start_s:
                raise InputError(f"tracking window needs stop > start, got ({start_s}, {stop_s})")
        if (self.uplink is None) != (self.downlink is None):
            raise InputError("give both legs' budgets (uplink and downlink) or neither")
        if self.noise_from is NoiseSource.BUDGET and self.uplink is None:
            raise InputError(
                f"link {self.name!r} takes its noise from its budget (noise_from budget) but has "
                "none: give the uplink and downlink, or take the noise from the reference SNRs"
            )
        if self.uplink is None:
            given = {
                Observable.RANGE: self.given_sigma_range_m,
                Observable.RANGE_RATE: self.given_sigma_range_rate_m_s,
            }
            missing = [m.value for m in self.measurements if given[m] is None]
            if missing:
                raise InputError(
                    f"link {self.name!r} has no budget (uplink, downlink), so every observable it "
                    f"measures needs a given sigma; {', '.join(missing)} has none"
                )

    @property
    def has_budget(self) -> bool:
        """True when the link has both legs' budgets (margins, derived sigmas)."""
        return self.uplink is not None and self.downlink is not None

    def closes(self, distance_m: ArrayLike) -> np.ndarray:
        """Return where the link closes at ``distance_m`` (m, any shape): both legs' margins
        at least `min_margin_db`. Always True without a budget or a threshold."""
        d = require_positive("distance_m", distance_m, "m")
        if not self.has_budget or self.min_margin_db is None:
            return np.ones(d.shape, dtype=bool)
        up = evaluate_leg(self.uplink, d).margin_db
        down = evaluate_leg(self.downlink, d).margin_db
        return (np.asarray(up) >= self.min_margin_db) & (np.asarray(down) >= self.min_margin_db)

    @property
    def ranging(self) -> PnRanging | TimeDerivedRanging:
        """The range error model of `ranging_method`."""
        if self.ranging_method is RangingMethod.PN:
            return self.pn_ranging
        return self.time_derived_ranging

    def noise_distance_m(self, distance_m: ArrayLike) -> np.ndarray:
        """Return the distances at which the noise of measurements at ``distance_m`` is evaluated.

        Parameters
        ----------
        distance_m : array, shape ``(n_epochs,)``
            Inter-satellite distances of the arc's measurements, m.

        Returns
        -------
        np.ndarray, shape ``(n_epochs,)``
            ``WORST_CASE``: the arc's largest distance at every epoch (so pass the whole arc,
            not one epoch at a time); ``ACTUAL``: ``distance_m`` itself.
        """
        d = require_positive("distance_m", distance_m, "m")
        if self.noise_distance is NoiseDistance.WORST_CASE:
            return np.full(d.shape, d.max())
        return d

    def leg_c_n0_dbhz(self, distance_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return the uplink and downlink budget C/N0 at ``distance_m`` (m, any shape), dB-Hz."""
        if not self.has_budget:
            raise InputError(f"link {self.name!r} has no budget (uplink, downlink)")
        return (
            np.asarray(evaluate_leg(self.uplink, distance_m).c_n0_dbhz),
            np.asarray(evaluate_leg(self.downlink, distance_m).c_n0_dbhz),
        )

    def method_sigma_range_m(self, method: RangingMethod, distance_m: ArrayLike | None = None):
        """Return the range sigma of ``method`` at ``distance_m``, m, from the SNRs that
        `noise_from` names. None evaluates at the model's reference distance (89,000 km for
        the paper's values)."""
        model = self.pn_ranging if method is RangingMethod.PN else self.time_derived_ranging
        if self.noise_from is NoiseSource.REFERENCE:
            return model.sigma_range_m(distance_m)
        d = model.reference_distance_m if distance_m is None else distance_m
        return model.sigma_range_from_budget_m(*self.leg_c_n0_dbhz(d))

    def derived_sigma_range_m(self, distance_m: ArrayLike | None = None):
        """Return the range sigma of the chosen ranging method at ``distance_m``, m
        (`method_sigma_range_m`)."""
        return self.method_sigma_range_m(self.ranging_method, distance_m)

    def derived_sigma_range_rate_m_s(self, distance_m: ArrayLike | None = None):
        """Return the two-way Doppler range-rate sigma at ``distance_m`` (None: the model's
        reference distance), m/s (paper eq. rvsigma), from the SNRs that `noise_from` names."""
        if self.noise_from is NoiseSource.REFERENCE:
            return self.doppler.sigma_range_rate_m_s(distance_m)
        d = self.doppler.reference_distance_m if distance_m is None else distance_m
        return self.doppler.sigma_range_rate_from_budget_m_s(*self.leg_c_n0_dbhz(d))

    def sigma_range_m(self, distance_m: ArrayLike):
        """Return the range sigma of a measurement at ``distance_m``, m: the given one if set,
        else the chosen method's (`derived_sigma_range_m`). Broadcasts over ``distance_m``."""
        if self.given_sigma_range_m is None:
            return self.derived_sigma_range_m(distance_m)
        return _full_like(distance_m, self.given_sigma_range_m)

    def sigma_range_rate_m_s(self, distance_m: ArrayLike):
        """Return the range-rate sigma of a measurement at ``distance_m``, m/s: the given one if
        set, else two-way Doppler (paper eq. rvsigma). Broadcasts over ``distance_m``."""
        if self.given_sigma_range_rate_m_s is None:
            return self.derived_sigma_range_rate_m_s(distance_m)
        return _full_like(distance_m, self.given_sigma_range_rate_m_s)

    def measurement_epochs_s(self, t_end_s: float, *, start_s: float = 0.0) -> np.ndarray:
        """Return the epochs ``start_s + k cadence_s`` (``k >= 1``, up to ``t_end_s``) inside the
        tracking windows, s. Line-of-sight occultation is not applied here (visibility.py)."""
        t_s = measurement_epochs(t_end_s - start_s, self.cadence_s, start_s=start_s)
        return t_s[in_windows(t_s, self.tracking_windows_s)]


def _full_like(distance_m: ArrayLike, value: float):
    d = require_positive("distance_m", distance_m, "m")
    out = np.full(d.shape, float(value))
    return out[()] if out.ndim == 0 else out


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkEvaluation:
    """A crosslink evaluated at some distances; every array has the shape of ``distance_m``.

    Attributes
    ----------
    distance_m : np.ndarray
        Inter-satellite distances, m.
    uplink, downlink : LegBudget or None
        Budgets of the two legs (EIRP, path loss, C/N0, Eb/N0, margin); None for a link
        without a budget (given sigmas).
    pn_range_sigma_m : np.ndarray
        Two-way PN ranging sigma, m (eq. rsigma per leg, `PnRanging.combination`).
    time_derived_range_sigma_m : np.ndarray
        Two-way time-derived ranging sigma, m (eq. tdrange per leg,
        `TimeDerivedRanging.combination`).
    range_rate_sigma_m_s : np.ndarray
        Two-way Doppler range-rate sigma, m/s (eq. rvsigma).
    chip_rate_bias_m : float
        One-way range bias of a chip-rate mismatch, m (eq. rbias; distance-independent).
        Reported, not applied: the measurements' bias is ``Crosslink.bias_range_m``.
    sigma_range_m, sigma_range_rate_m_s : np.ndarray
        The sigmas the link's measurements use (`Crosslink.sigma_range_m`, given or derived).
    """

    distance_m: np.ndarray
    uplink: LegBudget | None
    downlink: LegBudget | None
    pn_range_sigma_m: np.ndarray
    time_derived_range_sigma_m: np.ndarray
    range_rate_sigma_m_s: np.ndarray
    chip_rate_bias_m: float
    sigma_range_m: np.ndarray
    sigma_range_rate_m_s: np.ndarray


def evaluate_link(link: Crosslink, distance_m: ArrayLike) -> LinkEvaluation:
    """Return the budgets and every sigma of ``link`` at ``distance_m`` (m, any shape)."""
    d = require_positive("distance_m", distance_m, "m")
    return LinkEvaluation(
        distance_m=d,
        uplink=None if link.uplink is None else evaluate_leg(link.uplink, d),
        downlink=None if link.downlink is None else evaluate_leg(link.downlink, d),
        pn_range_sigma_m=np.asarray(link.method_sigma_range_m(RangingMethod.PN, d)),
        time_derived_range_sigma_m=np.asarray(
            link.method_sigma_range_m(RangingMethod.TIME_DERIVED, d)
        ),
        range_rate_sigma_m_s=np.asarray(link.derived_sigma_range_rate_m_s(d)),
        chip_rate_bias_m=float(link.pn_ranging.chip_mismatch_bias_m()),
        sigma_range_m=np.asarray(link.sigma_range_m(d)),
        sigma_range_rate_m_s=np.asarray(link.sigma_range_rate_m_s(d)),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class NoiseDisagreement:
    """An SNR of a ``noise_from: reference`` link that its leg's budget does not give.

    Attributes
    ----------
    block : str
        The error model's block in a ``links:`` entry: ``ranging.pn``,
        ``ranging.time_derived`` or ``doppler``.
    term : NoiseTerm
        The SNR, its key and power fraction (radiometric.py).
    reference_distance_m : float
        The model's reference distance, m.
    c_n0_dbhz : float
        The leg's budget C/N0 there, dB-Hz.
    budget_dbhz : float
        ``c_n0_dbhz + term.power_fraction_db``: the component's density the budget gives,
        dB-Hz, against ``term.given_dbhz``.
    """

    block: str
    term: NoiseTerm
    reference_distance_m: float
    c_n0_dbhz: float
    budget_dbhz: float

    @property
    def difference_db(self) -> float:
        """``given - budget``, dB."""
        return self.term.given_dbhz - self.budget_dbhz


def noise_models(
    link: Crosslink,
) -> tuple[tuple[str, PnRanging | TimeDerivedRanging | DopplerTracking], ...]:
    """Return the error models whose derived sigmas reach the link's measurements, with their
    blocks: the ranging method's if it measures range without a given sigma, Doppler if it
    measures range-rate without one."""
    out = []
    if Observable.RANGE in link.measurements and link.given_sigma_range_m is None:
        block = "pn" if link.ranging_method is RangingMethod.PN else "time_derived"
        out.append((f"ranging.{block}", link.ranging))
    if Observable.RANGE_RATE in link.measurements and link.given_sigma_range_rate_m_s is None:
        out.append(("doppler", link.doppler))
    return tuple(out)


def noise_disagreements(
    link: Crosslink, tolerance_db: float = NOISE_AGREEMENT_DB
) -> tuple[NoiseDisagreement, ...]:
    """Return the reference-distance SNRs of ``link`` that its legs' budgets miss by more than
    ``tolerance_db`` (dB) at the model's reference distance; none for a link without a budget
    or with ``noise_from: budget`` (its noise is the budget's)."""
    if not link.has_budget or link.noise_from is NoiseSource.BUDGET:
        return ()
    out = []
    for block, model in noise_models(link):
        up, down = link.leg_c_n0_dbhz(model.reference_distance_m)
        c_n0 = {"uplink": float(up), "downlink": float(down)}
        for term in model.noise_terms():
            budget = c_n0[term.leg] + term.power_fraction_db
            if not abs(term.given_dbhz - budget) <= tolerance_db:
                out.append(
                    NoiseDisagreement(
                        block=block,
                        term=term,
                        reference_distance_m=float(model.reference_distance_m),
                        c_n0_dbhz=c_n0[term.leg],
                        budget_dbhz=budget,
                    )
                )
    return tuple(out)


def chip_rate_bias_integration_time_s(pn: PnRanging) -> float:
    """Return the ``T`` of eq. (rbias) that `PnRanging.chip_mismatch_bias_m` uses, s."""
    return pn.bias_integration_time_s or 1.0 / pn.loop_bandwidth_hz


def chip_rate_hz(pn: PnRanging) -> float:
    """Return the PN chip rate ``f_chip = CHIPS_PER_RANGE_CLOCK_CYCLE * f_rc``, chip/s."""
    return CHIPS_PER_RANGE_CLOCK_CYCLE * pn.range_clock_hz
