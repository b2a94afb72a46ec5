"""What a Monte Carlo campaign is, as plain data: its observables, clocks, filter and Monte
Carlo settings, requirement (:class:`CampaignSetup`, built by scenario/assemble.py), and the
measurement-model parameters it realises (:func:`model_parameters`)."""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from liaison_cli.dynamics.model import Dynamics
from liaison_cli.errors import InputError
from liaison_cli.estimation.parameters import (
    MeasurementTerm,
    Parameter,
    ParameterKind,
    ParameterRole,
)
from liaison_cli.estimation.process_noise import ProcessNoiseForm
from liaison_cli.frames import Primary
from liaison_cli.measurements.simulate import Observable, ObservableSpec
from liaison_cli.time import Epoch


class BiasStrategy(enum.Enum):
    """How the filter treats a constant measurement bias (paper section "Estimation Model");
    :attr:`role` is the estimation parameter role it gives (estimation/parameters.py)."""

    NEGLECTED = "neglected"  # the filter ignores it
    ESTIMATED = "estimated"  # state augmented: H gets a 1, Phi a 1
    CONSIDERED = "considered"  # Schmidt-Kalman: a-priori value and covariance, not estimated

    @property
    def role(self) -> ParameterRole:
        """The role of a parameter the filter treats so."""
        return _ROLES[self]


_ROLES = {
    BiasStrategy.NEGLECTED: ParameterRole.NEGLECTED,
    BiasStrategy.ESTIMATED: ParameterRole.ESTIMATED,
    BiasStrategy.CONSIDERED: ParameterRole.CONSIDERED,
}


class BiasRealisation(enum.Enum):
    """How the true bias of each run is drawn."""

    FIXED = "fixed"  # the same value in every run (the paper's 10 m systematic bias)
    GAUSSIAN = "gaussian"  # drawn per run from N(value, bias_sigma^2)


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignObservable:
    """One observable of one link, as the campaign needs it (built by scenario.assemble).

    ``sigma`` is a 1-sigma noise (units of the observable) or a function of the inter-satellite
    distance (m) returning it (the distance-dependent link budget). ``occulting_bodies`` are
    ``(body, radius_m)``: the truth dynamics place each body along the arc
    (``Dynamics.body_position_m``).
    """

    name: str
    spec: ObservableSpec
    cadence_s: float
    sigma: float | Callable[[np.ndarray], np.ndarray]
    bias: float = 0.0
    bias_sigma: float = 0.0
    bias_realisation: BiasRealisation = BiasRealisation.FIXED
    tracking_windows_s: tuple[tuple[float, float], ...] = ()
    occulting_bodies: tuple[tuple[Primary, float], ...] = ()
    #: inter-satellite distance (m) -> True where the link closes (measurements.link_model
    #: Crosslink.closes: both legs' margins above the threshold); None: it always closes.
    closes: Callable[[np.ndarray], np.ndarray] | None = None

    @property
    def unit(self) -> str:
        return self.spec.observable.unit


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignClock:
    """The relative clock error between the two ends of one link, range-equivalent (built by
    scenario.assemble from the link's ``clock`` in s and s/s).

    ``offset_m = c dt_0`` at the a-priori epoch (t = 0) and ``drift_m_s = c d(dt)/dt``: the
    clock adds ``offset_m + drift_m_s t`` to the link's ranges and ``drift_m_s`` to its
    range-rates (measurements time-tagged by two free-running clocks). Its two parameters are
    constants (Phi = 1); the drift's range partial is ``t`` (docs/design/filters.md,
    "Measurement-model parameters"). ``observables`` index ``CampaignSetup.observables``; a
    sigma is the a-priori 1-sigma the filter uses (and the spread of a ``gaussian``
    realisation).
    """

    name: str
    observables: tuple[int, ...]
    offset_m: float = 0.0
    drift_m_s: float = 0.0
    offset_sigma_m: float = 0.0
    drift_sigma_m_s: float = 0.0
    realisation: BiasRealisation = BiasRealisation.FIXED


@dataclass(frozen=True, slots=True, kw_only=True)
class FilterSettings:
    """The on-board filter: a-priori covariance, process noise, integration, bias handling."""

    position_sigma_m: float = 1000.0  # paper Table "tablefilterparam": 1 km per axis
    velocity_sigma_m_s: float = 0.01  # 1 cm/s per axis
    process_noise_form: ProcessNoiseForm = ProcessNoiseForm.PAPER
    process_noise: tuple[float, ...] = ()  # per spacecraft (sigma_m_s2 or q_m2_s3); () = zero
    substeps: int = 1  # fixed 8th-order steps per measurement interval
    residual_limit_sigma: float = 1e3  # |nu| > limit sqrt(S) flags the run diverged
    #: residual editing: |nu| > edit sqrt(S) rejects the measurement; None: campaigns do not
    #: edit (their noise is Gaussian by construction), `liaison estimate` edits at 5 sigmas
    residual_edit_sigma: float | None = None
    bias_strategy: BiasStrategy = BiasStrategy.NEGLECTED
    clock_strategy: BiasStrategy = BiasStrategy.NEGLECTED  # for CampaignSetup.clocks
    #: each spacecraft's Cr in the filter's ephemeris model (with SRP): neglected (the model's
    #: value, fixed), estimated or considered about it with a-priori 1-sigma reflectivity_sigma
    reflectivity_strategy: BiasStrategy = BiasStrategy.NEGLECTED
    reflectivity_sigma: float = 0.1


@dataclass(frozen=True, slots=True, kw_only=True)
class MonteCarloSettings:
    """Runs, seed and the distribution of the initial estimate error (Gaussian, per axis)."""

    n_runs: int = 100
    seed: int = 0
    initial_position_error_m: float = 500.0  # paper Table "tablefilterparam"
    initial_velocity_error_m_s: float = 1e-3


@dataclass(frozen=True, slots=True, kw_only=True)
class Requirement:
    """A navigation requirement (3-D RMS over runs) for some spacecraft (paper: 1 km, 1 cm/s)."""

    position_m: float
    velocity_m_s: float
    spacecraft: tuple[str, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignSetup:
    """Everything a campaign needs, in SI, in the frame of its dynamics (rotating for the
    CRTBP).

    ``truth_dynamics`` propagates the truth (and places the occulting bodies);
    ``filter_dynamics`` is the model the filter, the observability Gramian and the CRLB assume:
    by default the truth's (the paper has no dynamics error). Both must integrate in the same
    frame (the filter's errors are its estimates minus the truth, component by component).
    ``epoch`` is the calendar epoch of ``t = 0`` (TDB), None when the scenario gives none.
    """

    name: str
    truth_dynamics: Dynamics
    spacecraft: tuple[str, ...]
    initial_states_si: np.ndarray  # (n_spacecraft, 6)
    duration_s: float
    observables: tuple[CampaignObservable, ...]
    clocks: tuple[CampaignClock, ...] = ()
    filter: FilterSettings = field(default_factory=FilterSettings)
    monte_carlo: MonteCarloSettings = field(default_factory=MonteCarloSettings)
    after_day: float = 6.0  # statistics "after day N" (paper: day 6)
    requirement: Requirement | None = None
    filter_dynamics: Dynamics | None = None  # None: the truth's (set in __post_init__)
    epoch: Epoch | None = None
    #: per spacecraft, None (its initial state propagated by truth_dynamics is its truth) or
    #: a callable (T,) s -> (T, 6) SI states in the dynamics' frame: a trajectory given as
    #: truth (an OEM, scenario/oem_truth.py); () : every spacecraft propagated
    truth_trajectories: tuple[Callable[[np.ndarray], np.ndarray] | None, ...] = ()

    def __post_init__(self) -> None:
        if self.filter_dynamics is None:
            object.__setattr__(self, "filter_dynamics", self.truth_dynamics)
        if self.filter_dynamics.frame is not self.truth_dynamics.frame:
            raise InputError(
                f"the filter's dynamics integrate in {self.filter_dynamics.frame.value} and the "
                f"truth's in {self.truth_dynamics.frame.value}; give both one frame (the "
                "filter's errors are differences of states)"
            )


def model_parameters(setup: CampaignSetup) -> tuple[Parameter, ...]:
    """Return the campaign's realised measurement-model and dynamic parameters in state order:
    the observables' biases (those with a value or a sigma), then each clock's offset (if it
    has a range to act on) and drift, then each spacecraft's Cr when the filter estimates or
    considers it; their roles from the bias, clock and reflectivity strategies."""
    fs = setup.filter
    out = []

    def add(name, kind, unit, sigma, value, strategy, realisation, terms) -> None:
        if sigma > 0 or value != 0:  # a parameter with neither is no error at all
            out.append(
                Parameter(
                    name=name,
                    kind=kind,
                    unit=unit,
                    a_priori_sigma=sigma,
                    true_value=value,
                    role=strategy.role,
                    terms=tuple(MeasurementTerm(*term) for term in terms),
                    drawn_per_run=realisation is BiasRealisation.GAUSSIAN,
                )
            )

    for j, o in enumerate(setup.observables):
        add(
            f"{o.name}.bias", ParameterKind.BIAS, o.unit, o.bias_sigma, o.bias,
            fs.bias_strategy, o.bias_realisation, [(j, 1.0, 0.0)],
        )  # fmt: skip
    for clock in setup.clocks:
        ranges = [j for j in clock.observables if _is_range(setup.observables[j])]
        if ranges:  # the offset acts on ranges only
            add(
                f"{clock.name}.clock_offset", ParameterKind.CLOCK_OFFSET, "m",
                clock.offset_sigma_m, clock.offset_m, fs.clock_strategy, clock.realisation,
                [(j, 1.0, 0.0) for j in ranges],
            )  # fmt: skip
        add(
            f"{clock.name}.clock_drift", ParameterKind.CLOCK_DRIFT, "m/s",
            clock.drift_sigma_m_s, clock.drift_m_s, fs.clock_strategy, clock.realisation,
            [(j, 0.0, 1.0) if j in ranges else (j, 1.0, 0.0) for j in clock.observables],
        )  # fmt: skip
    return tuple(out) + _reflectivity_parameters(setup)


def _reflectivity_parameters(setup: CampaignSetup) -> tuple[Parameter, ...]:
    """Each spacecraft's Cr as the filter's estimated or considered parameter (none when
    neglected): a-priori value the filter model's Cr, true value the truth's (0 when the truth
    has no SRP: Cr then moves nothing)."""
    fs = setup.filter
    if fs.reflectivity_strategy is BiasStrategy.NEGLECTED:
        return ()
    model = getattr(setup.filter_dynamics, "fleet", ())
    truth = getattr(setup.truth_dynamics, "fleet", ())
    truth_srp = getattr(setup.truth_dynamics, "solar_radiation_pressure", False)
    if not (getattr(setup.filter_dynamics, "solar_radiation_pressure", False) and model):
        raise InputError(
            "an estimated or considered Cr needs a filter model with solar radiation pressure "
            f"and every spacecraft's surface, got the {setup.filter_dynamics.model} model"
        )
    return tuple(
        Parameter(
            name=f"{name}.reflectivity",
            kind=ParameterKind.REFLECTIVITY,
            unit="1",
            a_priori_sigma=fs.reflectivity_sigma,
            true_value=truth[s].reflectivity if truth_srp and truth[s] is not None else 0.0,
            role=fs.reflectivity_strategy.role,
            terms=(),
            spacecraft=s,
            a_priori_value=model[s].reflectivity,
        )
        for s, name in enumerate(setup.spacecraft)
    )


def _is_range(obs: CampaignObservable) -> bool:
    return obs.spec.observable is Observable.RANGE
