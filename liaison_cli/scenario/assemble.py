"""Scenario -> Simulation: turn validated settings into live models (the "objects" [tudat]).

The registries of names a scenario may use (``dynamics.model``, ``dynamics.system``) live
here, so that string dispatch happens in one place; the reader checks names against them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from liaison_cli import constants
from liaison_cli.campaign.availability import losses_text
from liaison_cli.campaign.budget import CampaignSize, available_memory_bytes, campaign_size
from liaison_cli.campaign.monte_carlo import CampaignInputs, prepare_campaign
from liaison_cli.campaign.setup import (
    BiasRealisation,
    BiasStrategy,
    CampaignClock,
    CampaignObservable,
    CampaignSetup,
    FilterSettings,
    MonteCarloSettings,
    Requirement,
)
from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.model import Dynamics
from liaison_cli.errors import (
    Issue,
    LiaisonError,
    NoMeasurementError,
    PropagationError,
    ScenarioError,
)
from liaison_cli.estimation.process_noise import ProcessNoiseForm
from liaison_cli.frames import CanonicalUnits, Primary, elements_to_rotating_nd
from liaison_cli.measurements.error_models import (
    PAPER_DOPPLER,
    DopplerTracking,
    PnRanging,
    TimeDerivedRanging,
)
from liaison_cli.measurements.link_budget import LinkLeg
from liaison_cli.measurements.link_model import Crosslink
from liaison_cli.measurements.simulate import Observable, ObservableSpec
from liaison_cli.scenario import assemble_ephemeris as eph
from liaison_cli.scenario.link_checks import grid_issues, noise_issues
from liaison_cli.scenario.model import (
    HaloState,
    InitialState,
    KeplerianState,
    LegSettings,
    LinkSettings,
    OemTrajectory,
    RotatingState,
    Scenario,
)
from liaison_cli.scenario.oem_truth import initial_state_si, truth_trajectories


def _build_crtbp(scenario: Scenario) -> CrtbpSystem:
    settings = scenario.dynamics
    units = CanonicalUnits(length_m=settings.length_unit_m, time_s=settings.time_unit_s)
    return CrtbpSystem(
        mass_ratio=settings.mass_ratio, units=units, name=settings.system or settings.model
    )


#: ``dynamics.model`` -> constructor of the dynamics object (from the scenario: the ephemeris
#: model needs its epoch, arc and spacecraft surfaces).
DYNAMICS_BUILDERS: Mapping[str, Callable[[Scenario], Dynamics]] = MappingProxyType(
    {"crtbp": _build_crtbp, "ephemeris": eph.build_ephemeris}
)

#: ``dynamics.system`` -> preset whose constants a scenario starts from.
SYSTEM_PRESETS: Mapping[str, Callable[[], CrtbpSystem]] = MappingProxyType(
    {"earth_moon": CrtbpSystem.earth_moon}
)


@dataclass(frozen=True, slots=True, kw_only=True)
class ResolvedSpacecraft:
    """A spacecraft with its initial state resolved to the rotating frame at t = 0.

    Parameters
    ----------
    name : str
        The spacecraft's unique name.
    state_rot_nd : np.ndarray
        ``(6,)`` state ``[x, y, z, vx, vy, vz]`` at t = 0 in the model's frame and internal
        units (read-only): rotating nondimensional for the CRTBP, Earth-centred inertial
        (GCRF axes) in canonical Earth-Moon units for the ephemeris model.
    jacobi : float
        Jacobi constant ``C = 2U - v^2`` of that state, nondimensional (NaN for the
        ephemeris model, which has none).
    source : InitialState
        The settings the state was resolved from.
    halo_period_s : float | None
        Period of the designed halo orbit, s, when ``source`` is a :class:`HaloState`.
    """

    name: str
    state_rot_nd: np.ndarray
    jacobi: float
    source: InitialState
    halo_period_s: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Simulation:
    """The live models of a scenario: the dynamics, the spacecraft and the crosslinks.

    Parameters
    ----------
    dynamics : Dynamics
        The force model (dynamics/model.py; today the CRTBP of ``dynamics.model: crtbp``).
    spacecraft : tuple[ResolvedSpacecraft, ...]
        In scenario order.
    t_end_s : float
        End of the simulated span, s after the epoch (t = 0).
    links : tuple[Crosslink, ...]
        In scenario order; their ends name spacecraft (`spacecraft_index`).
    """

    dynamics: Dynamics
    spacecraft: tuple[ResolvedSpacecraft, ...]
    t_end_s: float
    links: tuple[Crosslink, ...] = ()

    def spacecraft_index(self, name: str) -> int:
        """Return the position of the spacecraft ``name`` in `spacecraft` (and in state batches)."""
        for i, sc in enumerate(self.spacecraft):
            if sc.name == name:
                return i
        raise KeyError(f"no spacecraft named {name!r}; have {[sc.name for sc in self.spacecraft]}")


def assemble(scenario: Scenario) -> Simulation:
    """Return the live models of a validated scenario.

    Keplerian states become rotating states through
    :func:`~liaison_cli.frames.elements_to_rotating_nd` at ``t_nd = 0`` (the inertial and
    rotating frames coincide at the epoch); halo states are designed by
    :func:`liaison_cli.dynamics.halo.design_halo`.
    """
    system = DYNAMICS_BUILDERS[scenario.dynamics.model](scenario)
    halos: dict[HaloState, tuple[np.ndarray, float]] = {}  # one design per distinct target
    spacecraft = tuple(
        _resolve(
            sc.name, sc.initial_state, system, scenario, f"spacecraft[{i}].initial_state", halos
        )
        for i, sc in enumerate(scenario.spacecraft)
    )
    links = tuple(build_crosslink(link) for link in scenario.links)
    simulation = Simulation(
        dynamics=system, spacecraft=spacecraft, t_end_s=scenario.duration_s, links=links
    )
    _check_outside_primaries(scenario, simulation)
    _check_link_ends_apart(scenario, simulation)
    return simulation


def _check_outside_primaries(scenario: Scenario, simulation: Simulation) -> None:
    """Refuse an initial state inside the Earth or the Moon (their mean radii): the dynamics
    divide by the distance to each primary's centre (a state at the Earth's centre gave an
    infinite Jacobi constant and numpy's divide-by-zero warnings)."""
    dynamics = simulation.dynamics
    issues = []
    for i, sc in enumerate(simulation.spacecraft):
        r_m = dynamics.units.state_to_si(sc.state_rot_nd)[:3]
        for body, radius_m in _BODY_RADII_M.items():
            centre_m = dynamics.body_position_m(body, 0.0)
            distance_m = float(np.linalg.norm(r_m - centre_m))
            if distance_m < radius_m:
                issues.append(
                    scenario.issue(
                        f"spacecraft[{i}].initial_state",
                        f"a state outside the {body.value} (mean radius {radius_m:g} m)",
                        f"{distance_m:.6g} m from its centre",
                    )
                )
    if issues:
        raise ScenarioError(issues)


#: Closest the two ends of a link may start, m: a crosslink needs a distance (its budget and
#: partials divide by it).
MIN_LINK_DISTANCE_M = 1.0


def _check_link_ends_apart(scenario: Scenario, simulation: Simulation) -> None:
    """Refuse a link whose two ends start at the same place (issue 10: `run`, `linkbudget` and
    `observability` stopped on ``distance_m must be a positive, finite number``)."""
    length_m = simulation.dynamics.units.length_m
    issues = []
    refused: set[tuple[int, int]] = set()  # one issue per pair of spacecraft
    for i, link in enumerate(simulation.links):
        a = simulation.spacecraft_index(link.initiator)
        b = simulation.spacecraft_index(link.transponder)
        ra = np.asarray(simulation.spacecraft[a].state_rot_nd[:3])
        rb = np.asarray(simulation.spacecraft[b].state_rot_nd[:3])
        distance_m = float(np.linalg.norm(ra - rb)) * length_m
        if not distance_m >= MIN_LINK_DISTANCE_M and (min(a, b), max(a, b)) not in refused:
            refused.add((min(a, b), max(a, b)))
            later = max(a, b)
            issues.append(
                scenario.issue(
                    f"spacecraft[{later}].initial_state",
                    f"a start at least {MIN_LINK_DISTANCE_M:g} m from the other end of link "
                    f"{link.name!r}",
                    f"{distance_m:.3g} m from {simulation.spacecraft[min(a, b)].name!r}",
                    f"links[{i}] joins two spacecraft that start at the same place",
                )
            )
    if issues:
        raise ScenarioError(issues)


def build_crosslink(settings: LinkSettings) -> Crosslink:
    """Return the live crosslink of a ``links:`` entry: the two budget legs and the PN,
    time-derived and Doppler error models (measurements/radiometric.py), with the Doppler
    downlink carrier taken from the downlink leg."""
    ranging = settings.ranging
    return Crosslink(
        name=settings.name,
        initiator=settings.initiator,
        transponder=settings.transponder,
        uplink=None if settings.uplink is None else _build_leg(settings.uplink, "uplink"),
        downlink=None if settings.downlink is None else _build_leg(settings.downlink, "downlink"),
        ranging_method=ranging.method,
        pn_ranging=PnRanging(**_fields(ranging.pn)),
        time_derived_ranging=TimeDerivedRanging(**_fields(ranging.time_derived)),
        doppler=DopplerTracking(
            downlink_carrier_hz=(
                PAPER_DOPPLER.downlink_carrier_hz  # unused: a link without budget has sigmas
                if settings.downlink is None
                else settings.downlink.carrier_hz
            ),
            **_fields(settings.doppler),
        ),
        measurements=settings.measurements,
        cadence_s=settings.cadence_s,
        light_time=settings.light_time,
        noise_distance=settings.noise_distance,
        given_sigma_range_m=settings.sigma_range_m,
        given_sigma_range_rate_m_s=settings.sigma_range_rate_m_s,
        bias_range_m=settings.bias_range_m,
        bias_range_rate_m_s=settings.bias_range_rate_m_s,
        clock_offset_s=settings.clock_offset_s,
        clock_drift_s_per_s=settings.clock_drift_s_per_s,
        tracking_windows_s=settings.tracking_windows_s,
        occultation_bodies=settings.occultation_bodies,
        min_margin_db=settings.min_margin_db,
        noise_from=settings.noise_from,
    )


def _build_leg(settings: LegSettings, name: str) -> LinkLeg:
    return LinkLeg(name=name, **_fields(settings))


def _fields(settings: Any) -> dict[str, Any]:
    """The fields of a settings dataclass as keywords (the live class has the same names)."""
    return {field.name: getattr(settings, field.name) for field in dataclasses.fields(settings)}


def _resolve(
    name: str,
    source: InitialState,
    system: CrtbpSystem,
    scenario: Scenario,
    path: str,
    halos: dict,
) -> ResolvedSpacecraft:
    halo_period_s = None
    if system.model == "ephemeris":
        index = [sc.name for sc in scenario.spacecraft].index(name)
        state_si = eph.resolve_ephemeris_state(source, system, scenario, path, halos, index)
        state_nd = system.units.state_from_si(state_si)
        state_nd.setflags(write=False)
        return ResolvedSpacecraft(name=name, state_rot_nd=state_nd, jacobi=math.nan, source=source)
    match source:
        case RotatingState():
            state_rot_nd = np.array(source.state_rot_nd, dtype=float)
        case KeplerianState():
            state_rot_nd = elements_to_rotating_nd(
                source.elements,
                source.central_body,
                gm_m3_s2=source.gm_m3_s2,
                mass_ratio=system.mass_ratio,
                units=system.units,
                t_nd=0.0,
            )
        case HaloState():
            if source not in halos:  # spacecraft on one halo share its design (seconds each)
                halos[source] = _design_halo(source, system, scenario, path)
            state_rot_nd, halo_period_s = halos[source]
            state_rot_nd = state_rot_nd.copy()
        case OemTrajectory():  # `trajectory:` (scenario/oem_truth.py)
            key = path.replace("initial_state", "trajectory")
            state_rot_nd = system.units.state_from_si(
                initial_state_si(source, system, scenario, key)
            )
    state_rot_nd.setflags(write=False)
    with np.errstate(divide="ignore", invalid="ignore"):  # inf at a primary's centre, which
        jacobi = float(system.jacobi_constant(state_rot_nd))  # assemble then refuses
    return ResolvedSpacecraft(
        name=name,
        state_rot_nd=state_rot_nd,
        jacobi=jacobi,
        source=source,
        halo_period_s=halo_period_s,
    )


def _design_halo(
    source: HaloState, system: CrtbpSystem, scenario: Scenario, path: str
) -> tuple[np.ndarray, float]:
    """Return the xz-plane state ``(6,)`` (ND) and period (s) of the requested halo orbit."""
    # Imported here: only scenarios with a halo pay for the differential corrector.
    from liaison_cli.dynamics.halo import design_halo

    length_m = system.units.length_m
    z_amplitude_nd = None if source.z_amplitude_m is None else source.z_amplitude_m / length_m
    try:
        orbit = design_halo(
            system,
            point=source.point,
            family=source.family,
            jacobi=source.jacobi,
            z_amplitude_nd=z_amplitude_nd,
        )
    except LiaisonError as exc:
        # A target the family does not reach is bad input: name its key and line.
        key = "jacobi" if source.jacobi is not None else "z_amplitude_m"
        expected = f"a target the {source.point} {source.family} halo family reaches"
        raise ScenarioError([scenario.issue(f"{path}.{key}", expected, str(exc))]) from exc
    return np.array(orbit.state_rot_nd, dtype=float), float(orbit.period_nd) * system.units.time_s


def resolved_parameters(scenario: Scenario, simulation: Simulation) -> dict[str, Any]:
    """Return the resolved scenario as plain JSON-ready data (floats, lists, strings).

    The same record serves ``liaison validate --json`` and the provenance of result files:
    the system constants in both unit sets, each spacecraft's initial rotating state in
    nondimensional and SI units (m, m/s; barycentric rotating frame) with its Jacobi constant,
    and what each link measures and how (``liaison linkbudget`` gives its budget and sigmas).
    """
    system = simulation.dynamics
    units = system.units
    epoch = scenario.epoch
    return {
        "name": scenario.name,
        "source": str(scenario.source_path) if scenario.source_path else None,
        "epoch_tdb": None if epoch is None else epoch.tdb_iso(),
        "epoch_utc": None if epoch is None else epoch.utc_iso(),
        "epoch_tdb_jd": None if epoch is None else list(epoch.tdb_jd),
        "duration_s": scenario.duration_s,
        "duration_nd": float(units.time_from_si(scenario.duration_s)),
        "system": {
            "model": scenario.dynamics.model,
            "name": system.name,
            "frame": system.frame.value,
            **eph.model_record(system),
            "length_unit_m": units.length_m,
            "time_unit_s": units.time_s,
            "velocity_unit_m_s": units.velocity_m_s,
        },
        "spacecraft": {
            sc.name: {
                "initial_state_type": sc.source.kind,
                "initial_state_description": sc.source.describe(),
                "state_rot_nd": sc.state_rot_nd.tolist(),
                "state_rot_si": units.state_to_si(sc.state_rot_nd).tolist(),
                "frame": system.frame.value,
                "jacobi": sc.jacobi,
                "halo_period_s": sc.halo_period_s,
            }
            for sc in simulation.spacecraft
        },
        "links": [_link_record(link) for link in simulation.links],
        "reserved_sections": sorted(scenario.sections),
    }


def _link_record(link: Crosslink) -> dict[str, Any]:
    """The settings of a link that say what it measures and how (no propagation needed)."""
    return {
        "name": link.name,
        "initiator": link.initiator,
        "transponder": link.transponder,
        "measurements": [observable.value for observable in link.measurements],
        "ranging_method": link.ranging_method.value,
        "cadence_s": link.cadence_s,
        "light_time": link.light_time,
        "noise_distance": link.noise_distance.value,
        "noise_from": link.noise_from.value,
        "given_sigma_range_m": link.given_sigma_range_m,
        "given_sigma_range_rate_m_s": link.given_sigma_range_rate_m_s,
        "bias_range_m": link.bias_range_m,
        "bias_range_rate_m_s": link.bias_range_rate_m_s,
        "clock_offset_s": link.clock_offset_s,
        "clock_drift_s_per_s": link.clock_drift_s_per_s,
        "tracking_windows_s": [list(window) for window in link.tracking_windows_s],
        "occultation_bodies": [body.value for body in link.occultation_bodies],
        "uplink_carrier_hz": None if link.uplink is None else link.uplink.carrier_hz,
        "downlink_carrier_hz": None if link.downlink is None else link.downlink.carrier_hz,
        "min_margin_db": link.min_margin_db if link.has_budget else None,
    }


# --------------------------------------------------------------------------------------------
# Scenario -> CampaignSetup (what `liaison run` runs)
# --------------------------------------------------------------------------------------------


def assemble_campaign(scenario: Scenario) -> tuple[CampaignSetup, float]:
    """Return the navigation campaign of a scenario and the results file's storage stride (s).

    Every observable of every link becomes a filter measurement: its sigma follows the link
    budget (at the worst-case or the actual distance, as the link says) unless given; its true
    bias is the link's ``bias``; the ``bias.strategy`` decides whether the filter neglects,
    estimates or considers it, with the a-priori sigma of the ``bias`` section. A link with a
    ``clock`` gets a clock offset (if it measures range) and drift, treated as
    ``bias.clock_strategy`` says (campaign.setup.CampaignClock).
    """
    simulation = assemble(scenario)
    if not simulation.links:
        raise ScenarioError(
            [scenario.issue("links", "at least one crosslink to navigate with", "no links")]
        )
    settings = scenario.campaign
    dynamics = simulation.dynamics
    units = dynamics.units
    bias = settings.bias
    strategy = BiasStrategy(bias.strategy)
    realisation = BiasRealisation(bias.realisation)
    uses_sigma = strategy is not BiasStrategy.NEGLECTED or realisation is BiasRealisation.GAUSSIAN
    clock_strategy = BiasStrategy(bias.clock_strategy or bias.strategy)
    clock_realisation = BiasRealisation(bias.clock_realisation or bias.realisation)
    clock_uses_sigma = (
        clock_strategy is not BiasStrategy.NEGLECTED
        or clock_realisation is BiasRealisation.GAUSSIAN
    )
    c = constants.SPEED_OF_LIGHT_M_S
    observables = []
    clocks = []
    for link in simulation.links:
        a = simulation.spacecraft_index(link.initiator)
        b = simulation.spacecraft_index(link.transponder)
        bodies = tuple((body, _BODY_RADII_M[body]) for body in link.occultation_bodies)
        first = len(observables)
        for measured in link.measurements:
            is_range = measured is Observable.RANGE
            observables.append(
                CampaignObservable(
                    name=f"{link.name}.{measured.value}",
                    spec=ObservableSpec(
                        initiator=a,
                        transponder=b,
                        observable=measured,
                        light_time=link.light_time and is_range,
                    ),
                    cadence_s=link.cadence_s,
                    sigma=_link_sigma(link, is_range),
                    bias=link.bias_range_m if is_range else link.bias_range_rate_m_s,
                    bias_sigma=(bias.sigma_range_m if is_range else bias.sigma_range_rate_m_s)
                    if uses_sigma
                    else 0.0,
                    bias_realisation=realisation,
                    tracking_windows_s=link.tracking_windows_s,
                    occulting_bodies=bodies,
                    closes=link.closes
                    if link.has_budget and link.min_margin_db is not None
                    else None,
                )
            )
        if link.clock_offset_s is not None:  # the link has a `clock`
            clocks.append(
                CampaignClock(
                    name=link.name,
                    observables=tuple(range(first, len(observables))),
                    offset_m=c * link.clock_offset_s,
                    drift_m_s=c * link.clock_drift_s_per_s,
                    offset_sigma_m=c * bias.sigma_clock_offset_s if clock_uses_sigma else 0.0,
                    drift_sigma_m_s=c * bias.sigma_clock_drift_s_per_s if clock_uses_sigma else 0.0,
                    realisation=clock_realisation,
                )
            )
    f = settings.filter
    mc = settings.monte_carlo
    out = settings.output
    names = tuple(sc.name for sc in simulation.spacecraft)
    requirement = None
    if out.requirement_position_m is not None and out.requirement_velocity_m_s is not None:
        requirement = Requirement(
            position_m=out.requirement_position_m,
            velocity_m_s=out.requirement_velocity_m_s,
            spacecraft=out.requirement_spacecraft or names,
        )
    after_day = out.after_day
    if after_day is None:  # the paper's day 6, or half the arc when shorter
        after_day = min(DEFAULT_AFTER_DAY, 0.5 * scenario.duration_s / constants.SECONDS_PER_DAY)
    setup = CampaignSetup(
        name=scenario.name,
        truth_dynamics=dynamics,
        epoch=scenario.epoch,
        spacecraft=names,
        truth_trajectories=truth_trajectories(scenario, dynamics),
        initial_states_si=units.state_to_si(
            np.stack([sc.state_rot_nd for sc in simulation.spacecraft])
        ),
        duration_s=scenario.duration_s,
        observables=tuple(observables),
        clocks=tuple(clocks),
        filter=FilterSettings(
            position_sigma_m=f.position_sigma_m,
            velocity_sigma_m_s=f.velocity_sigma_m_s,
            process_noise_form=ProcessNoiseForm(f.process_noise_form),
            process_noise=(f.process_noise,) * len(names),
            substeps=f.substeps,
            residual_limit_sigma=f.residual_limit_sigma,
            residual_edit_sigma=f.residual_edit_sigma,
            bias_strategy=strategy,
            clock_strategy=clock_strategy,
            **eph.reflectivity_settings(scenario),
        ),
        monte_carlo=MonteCarloSettings(
            n_runs=mc.runs,
            seed=mc.seed,
            initial_position_error_m=mc.initial_position_error_m,
            initial_velocity_error_m_s=mc.initial_velocity_error_m_s,
        ),
        after_day=after_day,
        requirement=requirement,
        filter_dynamics=eph.filter_dynamics(scenario, dynamics),
    )
    issues = campaign_issues(scenario, setup) + noise_issues(scenario, simulation)
    if issues:
        raise ScenarioError(issues)
    return setup, out.store_every_s


#: Statistics "after day N" when ``output.after_day`` is not given: the paper's day 6 (Table
#: MCtable), or half the arc for an arc of 12 days or less.
DEFAULT_AFTER_DAY = 6.0
#: Most fixed propagation steps per filter interval (``filter.substeps``): at 60 s, 60 ms steps.
MAX_SUBSTEPS = 1000


def campaign_issues(scenario: Scenario, setup: CampaignSetup) -> list[Issue]:
    """Return what makes a scenario's campaign unrunnable though each key is valid alone: a
    cadence longer than the arc (no measurement), cadences without a common grid step, more
    epochs than MAX_EPOCHS, an ``output.after_day`` beyond the arc, more than MAX_SUBSTEPS
    substeps. ``liaison validate`` and ``liaison run`` both refuse these, with the keys to
    change."""
    issues = []
    duration_s = scenario.duration_s
    for i, link in enumerate(scenario.links):
        if link.cadence_s > duration_s:
            issues.append(
                scenario.issue(
                    f"links[{i}].cadence_s",
                    f"a cadence no longer than duration_s ({duration_s:g} s), or the link "
                    "never measures",
                    f"{link.cadence_s:g} s",
                )
            )
    if not issues:
        issues += grid_issues(scenario, setup)
    given_after = scenario.campaign.output.after_day
    arc_days = duration_s / constants.SECONDS_PER_DAY
    if given_after is not None and given_after * constants.SECONDS_PER_DAY > duration_s:
        issues.append(
            scenario.issue(
                "output.after_day",
                f"a day within the arc (at most duration_s / 86400 = {arc_days:g} days): the "
                "statistics 'after day N' need epochs from it on",
                f"{given_after:g}",
            )
        )
    if setup.filter.substeps > MAX_SUBSTEPS:
        issues.append(
            scenario.issue(
                "filter.substeps",
                f"at most {MAX_SUBSTEPS} fixed steps per measurement interval",
                _count(setup.filter.substeps),
                "substeps split each interval of the filter's fixed-step DOP853 propagation "
                "(docs/design/propagator.md); the paper scenarios use 1",
            )
        )
    return issues


def check_measurements(scenario: Scenario, setup: CampaignSetup) -> CampaignInputs:
    """Return what the campaign feeds its filter for one run (campaign.monte_carlo
    prepare_campaign: the truth, the measurements left by tracking windows, occultations and
    link closure); raise a ScenarioError located at each link when none is left, as ``run``
    would refuse it (``validate`` calls this so that it accepts what ``run`` runs)."""
    try:
        return prepare_campaign(setup, n_runs=1, seed=setup.monte_carlo.seed)
    except NoMeasurementError as exc:
        raise no_measurement_issues(scenario, exc) from None
    except PropagationError as exc:
        raise truth_propagation_issue(scenario, setup, exc) from None


def truth_propagation_issue(
    scenario: Scenario, setup: CampaignSetup, exc: PropagationError
) -> ScenarioError:
    """The ScenarioError of a truth that cannot be integrated (a fall into a primary),
    located at the spacecraft's initial state (``exc.member`` is its index in the batch)."""
    n = len(setup.spacecraft)
    i = exc.member if exc.member is not None and 0 <= exc.member < n else None
    when = ""
    if exc.t is not None:
        time_s = setup.truth_dynamics.units.time_s  # exc.t is in the model's internal units
        when = f" on day {exc.t * time_s / constants.SECONDS_PER_DAY:.4g}"
    key = f"spacecraft[{i}].initial_state" if i is not None else "spacecraft"
    who = setup.spacecraft[i] if i is not None else "a spacecraft"
    return ScenarioError(
        [
            scenario.issue(
                key,
                "an initial state whose trajectory can be integrated over the arc",
                f"{who}'s truth stops{when}: {exc}",
                "it most likely falls into a primary: check the state, its central body's GM "
                "and the duration",
            )
        ]
    )


def no_measurement_issues(scenario: Scenario, exc: NoMeasurementError) -> ScenarioError:
    """The ScenarioError of a campaign left without measurements, one issue per link."""
    issues = []
    for i, link in enumerate(scenario.links):
        mine = [(n, a) for n, a in exc.availability.items() if n.startswith(link.name + ".")]
        lost = [f"{name.removeprefix(link.name + '.')}: {losses_text(a)}" for name, a in mine]
        # the key of the cause that removed most epochs: the one to change
        epochs = {key: sum(getattr(a, cause).epochs for _, a in mine) for cause, key in _CAUSE_KEYS}
        key = max(epochs, key=epochs.get) if any(epochs.values()) else "cadence_s"
        issues.append(
            scenario.issue(
                f"links[{i}].{key}",
                "a link that measures at least once over the arc (a filter without "
                "measurements only predicts)",
                "; ".join(lost) or "no measurement",
                "widen tracking_windows_s, drop occultation_bodies, lower min_margin_db, "
                "or shorten duration_s",
            )
        )
    return ScenarioError(issues)


#: Each cause of lost measurements and the link key that sets it.
_CAUSE_KEYS = (
    ("tracking_windows", "tracking_windows_s"),
    ("occultation", "occultation_bodies"),
    ("link_closure", "min_margin_db"),
)


def _count(n: int) -> str:
    return f"{n:,}" if n < 10**15 else f"{float(n):.3g}"


def check_campaign_memory(
    scenario: Scenario,
    setup: CampaignSetup,
    n_runs: int | None = None,
    *,
    concurrent: int = 1,
    resident_runs: int | None = None,
) -> CampaignSize:
    """Return the campaign's size (campaign/budget.py) with ``n_runs`` runs, ``resident_runs``
    of them in memory at once (default: all); raise ScenarioError when ``concurrent`` such
    campaigns at once need more memory than this machine has available."""
    size = campaign_size(setup, n_runs, resident_runs=resident_runs)
    available = available_memory_bytes()
    needed = size.memory_bytes * concurrent
    if available is not None and needed > available:
        at_once = f", {concurrent} at once" if concurrent > 1 else ""
        raise ScenarioError(
            [
                scenario.issue(
                    "duration_s",
                    f"a campaign that fits in the memory available ({available / 2**30:.1f} GiB)",
                    f"about {needed / 2**30:.3g} GiB ({_count(size.n_runs)} runs x "
                    f"{_count(size.n_epochs)} epochs of {size.grid_step_s:.6g} s x "
                    f"{size.n_states} states{at_once})",
                    "shorten duration_s, lengthen the links' cadence_s (or make them multiples "
                    "of a longer common step: the grid steps by their common divisor), or run "
                    "fewer runs (monte_carlo.runs, --runs)",
                )
            ]
        )
    return size


_BODY_RADII_M = {Primary.MOON: constants.RADIUS_MOON_M, Primary.EARTH: constants.RADIUS_EARTH_M}


def _link_sigma(link: Crosslink, is_range: bool) -> Callable[[np.ndarray], np.ndarray]:
    """The sigma of one observable of a link as a function of the arc's distances (m)."""
    if is_range:
        return lambda d: link.sigma_range_m(link.noise_distance_m(d))
    return lambda d: link.sigma_range_rate_m_s(link.noise_distance_m(d))


def campaign_parameters(scenario: Scenario, setup: CampaignSetup) -> dict[str, Any]:
    """Return the resolved scenario plus the campaign settings, JSON-ready (results files)."""
    record = resolved_parameters(scenario, assemble(scenario))
    record["campaign"] = {
        "filter": dataclasses.asdict(scenario.campaign.filter),
        "bias": dataclasses.asdict(scenario.campaign.bias),
        "monte_carlo": dataclasses.asdict(scenario.campaign.monte_carlo),
        "output": dataclasses.asdict(scenario.campaign.output),
        "observables": [
            {
                "name": o.name,
                "unit": o.unit,
                "cadence_s": o.cadence_s,
                "bias": o.bias,
                "bias_sigma": o.bias_sigma,
            }
            for o in setup.observables
        ],
        "clocks": [
            {
                "name": clock.name,
                "offset_m": clock.offset_m,
                "drift_m_s": clock.drift_m_s,
                "offset_sigma_m": clock.offset_sigma_m,
                "drift_sigma_m_s": clock.drift_sigma_m_s,
            }
            for clock in setup.clocks
        ],
    }
    return record
