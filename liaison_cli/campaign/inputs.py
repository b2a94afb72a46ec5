"""What a campaign feeds its filter: the truth and the measurement layout, shared by every run
(:func:`prepare_shared`), and each run's own draws (:func:`draw_runs`), chunk by chunk.

Run ``i``'s random numbers come from ``SeedSequence(seed, spawn_key=(i,))``, which is
``SeedSequence(seed).spawn(n)[i]`` for any ``n > i``, spawned in three (initial error, noise,
bias and clocks): a run's draws depend neither on the number of runs nor on the chunk it is
drawn in, so a campaign streamed in chunks is the campaign drawn at once, bit for bit.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from liaison_cli.campaign.availability import (
    availability_masks,
    availability_summary,
    measurement_grid,
    no_measurement_error,
    sigma_per_epoch,
)
from liaison_cli.campaign.regions import describe_regions, region_warnings
from liaison_cli.campaign.result import CampaignWarning, ObservableAvailability
from liaison_cli.campaign.setup import BiasRealisation, CampaignSetup, model_parameters
from liaison_cli.dynamics.fleet import propagate_fleet
from liaison_cli.errors import InputError
from liaison_cli.estimation.parameters import (
    Parameter,
    ParameterKind,
    ParameterRole,
    parameter_partials,
    term_tables,
)
from liaison_cli.estimation.process_noise import ProcessNoiseForm
from liaison_cli.measurements.simulate import true_observables


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignInputs:
    """The arrays a campaign feeds the filter (see ``batch_filter.run_filter``) for runs
    ``first_run .. first_run + R - 1``; built by :func:`prepare_campaign` (or
    :func:`prepare_shared`, ``R = 0``, then :func:`draw_runs`) so that an independent filter
    (benchmarks/reference_ekf.py) can run on exactly the same truth, measurements and initial
    estimates."""

    t_all: np.ndarray  # (K+1,) s, t_all[0] = 0 is the a-priori epoch
    t_meas: np.ndarray  # (K,)
    truth: np.ndarray  # (n_sc, K+1, 6)
    y: np.ndarray  # (R, K, m), NaN = no measurement
    sigma: np.ndarray  # (K, m), NaN where the link does not close
    true_bias: np.ndarray  # (R, m)
    x0: np.ndarray  # (R, n)
    P0: np.ndarray  # (n, n)
    C0: np.ndarray  # (n, q)
    B: np.ndarray  # (q, q)
    b0: np.ndarray  # (q,)
    initiator: np.ndarray  # (m,) spacecraft index of each observable's link ends
    transponder: np.ndarray  # (m,)
    observable_kind: np.ndarray  # (m,) batch_filter.OBS_*
    estimated_index: np.ndarray  # (m, E) state index of each estimated-parameter term, -1: none
    estimated_coef: np.ndarray  # (m, E, 2) its partial c0 + c1 t (t in s)
    considered_index: np.ndarray  # (m, E') index in the consider vector of each term, -1: none
    considered_coef: np.ndarray  # (m, E', 2)
    process_noise: np.ndarray  # (n_sc,) sigma m/s^2 or q m^2/s^3 (process_noise_form)
    process_noise_form: ProcessNoiseForm
    true_params: np.ndarray  # (R, p)
    param_names: tuple[str, ...]
    param_units: tuple[str, ...]
    seed: int
    parameters: tuple[Parameter, ...] = ()  # every realised one (model_parameters)
    true_parameters: np.ndarray | None = None  # (R, len(parameters))
    #: observable name -> measurements taken and lost to each cause (availability_summary)
    availability: dict[str, ObservableAvailability] = field(default_factory=dict)
    #: regions left and impacts along the truth (campaign/regions.py)
    warnings: tuple[CampaignWarning, ...] = ()
    #: (K, m) the observables along the truth, without noise, bias or clocks (m, m/s)
    true_observables: np.ndarray | None = None
    #: (K, m) bool: measured (tracking windows, occultation and link closure allow it)
    available: np.ndarray | None = None
    #: index of the first run held
    first_run: int = 0
    #: (K,) bool: the measurement epochs on some observable's cadence, which the NIS
    #: statistics use (several cadences put grid epochs on none); None: every epoch
    nis_epochs: np.ndarray | None = None
    #: (n_sc,) state index of each spacecraft's estimated Cr / index of its considered one in
    #: the consider vector, -1: none (FilterProblem); None: none at all
    dynamic_estimated_index: np.ndarray | None = None
    dynamic_considered_index: np.ndarray | None = None

    @property
    def n_runs(self) -> int:
        """``R``: the runs held (0 for the shared part alone)."""
        return int(self.y.shape[0])

    @property
    def n_states(self) -> int:
        """``n``: 6 per spacecraft, then the estimated parameters."""
        return int(self.P0.shape[0])


def run_seed_sequence(seed: int, run: int) -> np.random.SeedSequence:
    """Return the seed sequence of run ``run``: ``SeedSequence(seed).spawn(n)[run]``."""
    return np.random.SeedSequence(seed, spawn_key=(int(run),))


def prepare_campaign(setup: CampaignSetup, *, n_runs: int, seed: int) -> CampaignInputs:
    """Return the truth, each run's measurements and initial estimate, and the filter layout:
    :func:`draw_runs` of runs ``0 .. n_runs - 1`` on :func:`prepare_shared`.

    Raises
    ------
    InputError
        When no observable is measured at any epoch (tracking windows, occultation and link
        closure together remove them all): the message says what removed them.
    """
    if n_runs < 1:
        raise InputError(f"n_runs must be >= 1, got {n_runs}")
    return draw_runs(setup, prepare_shared(setup, seed=seed), 0, n_runs)


def prepare_shared(setup: CampaignSetup, *, seed: int) -> CampaignInputs:
    """Return what every run shares (the truth, the measurement grid and its availability,
    noise sigmas, the filter's layout and a-priori covariance), with no run (``R = 0``).

    Raises
    ------
    InputError
        When no observable is measured at any epoch (see :func:`prepare_campaign`).
    """
    fs = setup.filter
    system = setup.truth_dynamics
    n_sc = len(setup.spacecraft)
    m = len(setup.observables)

    # truth on the filter grid (one adaptive propagation, dense output at the epochs)
    grid = measurement_grid(setup)
    t_meas = grid.t_s
    t_all = np.concatenate([[0.0], t_meas])
    truth = truth_states(setup, t_all)  # (n_sc, K+1, 6)
    true_obs = true_observables(
        [o.spec for o in setup.observables],
        truth[:, 1:],
        frame_rate_rad_s=system.frame_rate_rad_s,
    )
    masks = availability_masks(setup, grid, truth[:, 1:])
    avail = masks.measured
    measurement_record = availability_summary(setup, t_meas, masks)
    if not avail.any():
        raise no_measurement_error(setup, measurement_record)
    sigma = sigma_per_epoch(setup, truth[:, 1:], masks.closes)
    warnings = region_warnings(
        system,
        describe_regions(system, setup.spacecraft, setup.initial_states_si),
        t_all,
        truth,
    )

    # filter state layout: states, then the estimated parameters; considered ones apart
    parameters = model_parameters(setup)
    estimated = tuple(p for p in parameters if p.role is ParameterRole.ESTIMATED)
    considered = tuple(p for p in parameters if p.role is ParameterRole.CONSIDERED)
    n_dyn = 6 * n_sc
    estimated_index, estimated_coef = term_tables(estimated, m, n_dyn)
    considered_index, considered_coef = term_tables(considered, m, 0)
    n = n_dyn + len(estimated)
    q = len(considered)
    sd = np.concatenate(
        [
            np.tile([fs.position_sigma_m] * 3 + [fs.velocity_sigma_m_s] * 3, n_sc),
            [p.a_priori_sigma for p in estimated],
        ]
    )
    B = np.diag([p.a_priori_sigma**2 for p in considered]) if q else np.zeros((0, 0))
    dynamic_estimated = np.full(n_sc, -1, dtype=np.int64)
    dynamic_considered = np.full(n_sc, -1, dtype=np.int64)
    for e, p in enumerate(estimated):
        if p.kind is ParameterKind.REFLECTIVITY:
            dynamic_estimated[p.spacecraft] = n_dyn + e
    for c, p in enumerate(considered):
        if p.kind is ParameterKind.REFLECTIVITY:
            dynamic_considered[p.spacecraft] = c
    process_noise = (
        np.zeros(n_sc)
        if not fs.process_noise
        else np.broadcast_to(np.asarray(fs.process_noise, dtype=float), (n_sc,)).copy()
    )
    K = t_meas.size
    return CampaignInputs(
        t_all=t_all,
        t_meas=t_meas,
        truth=truth,
        y=np.empty((0, K, m)),
        sigma=sigma,
        true_bias=np.zeros((0, m)),
        x0=np.zeros((0, n)),
        P0=np.diag(sd**2),
        C0=np.zeros((n, q)),
        B=B,
        b0=np.array([p.a_priori_value for p in considered], dtype=float),
        initiator=np.array([o.spec.initiator for o in setup.observables], dtype=np.int64),
        transponder=np.array([o.spec.transponder for o in setup.observables], dtype=np.int64),
        observable_kind=np.array([o.spec.code for o in setup.observables], dtype=np.int64),
        estimated_index=estimated_index,
        estimated_coef=estimated_coef,
        considered_index=considered_index,
        considered_coef=considered_coef,
        process_noise=process_noise,
        process_noise_form=fs.process_noise_form,
        true_params=np.zeros((0, len(estimated))),
        param_names=tuple(p.name for p in estimated),
        param_units=tuple(p.unit for p in estimated),
        seed=int(seed),
        parameters=parameters,
        true_parameters=np.zeros((0, len(parameters))),
        availability=measurement_record,
        warnings=warnings,
        true_observables=true_obs,
        available=avail,
        nis_epochs=_nis_epochs(grid.scheduled()),
        dynamic_estimated_index=dynamic_estimated,
        dynamic_considered_index=dynamic_considered,
    )


def truth_states(setup: CampaignSetup, t_s: np.ndarray) -> np.ndarray:
    """``(n_sc, T, 6)`` the truth at ``t_s``: the initial states propagated by the truth
    dynamics (one adaptive propagation, dense output; each spacecraft with its own model
    parameters, dynamics/fleet.py), or a spacecraft's given trajectory
    (``CampaignSetup.truth_trajectories``: an OEM)."""
    truth = propagate_fleet(setup.truth_dynamics, setup.initial_states_si, t_s).states
    for s, trajectory in enumerate(setup.truth_trajectories):
        if trajectory is not None:
            truth[s] = trajectory(t_s)
    return truth


def _nis_epochs(scheduled: np.ndarray) -> np.ndarray | None:
    """The measurement epochs the NIS statistics use: those on some observable's cadence
    (``scheduled`` ``(K, m)``, MeasurementGrid.scheduled).

    With several cadences the grid has epochs on none (45 s and 60 s: 15 s steps, half of
    them empty), which would dilute the measurements per epoch behind the NIS bounds. One
    cadence: every epoch (None)."""
    on_cadence = scheduled.any(axis=1)
    return None if on_cadence.all() else on_cadence


def draw_runs(
    setup: CampaignSetup, shared: CampaignInputs, start: int, stop: int
) -> CampaignInputs:
    """Return ``shared`` (:func:`prepare_shared`) with the draws of runs ``start .. stop - 1``:
    initial estimates, measurements (truth + bias + clocks + noise; NaN where not measured),
    true biases and parameters. The draws of a run do not depend on ``start`` or ``stop``."""
    if not 0 <= start < stop:
        raise InputError(f"runs {start} to {stop - 1}: need 0 <= start < stop")
    mc = setup.monte_carlo
    n_sc = len(setup.spacecraft)
    n_dyn = 6 * n_sc
    n_runs = stop - start
    t_meas, truth, sigma = shared.t_meas, shared.truth, shared.sigma
    K, m = shared.y.shape[1:]
    parameters = shared.parameters
    x0 = np.zeros((n_runs, shared.n_states))
    y = np.empty((n_runs, K, m))
    true_bias = np.zeros((n_runs, m))
    clock_kinds = (ParameterKind.CLOCK_OFFSET, ParameterKind.CLOCK_DRIFT)
    clock_params = tuple(p for p in parameters if p.kind in clock_kinds)
    true_clock = np.zeros((n_runs, len(clock_params)))
    err_sd = np.tile([mc.initial_position_error_m] * 3 + [mc.initial_velocity_error_m_s] * 3, n_sc)
    for i in range(n_runs):  # one generator per run: reproducible run by run
        seq = run_seed_sequence(shared.seed, start + i)
        g_init, g_noise, g_bias = (np.random.default_rng(c) for c in seq.spawn(3))
        x0[i, :n_dyn] = truth[:, 0].reshape(-1) + err_sd * g_init.standard_normal(n_dyn)
        for j, o in enumerate(setup.observables):
            gaussian = o.bias_realisation is BiasRealisation.GAUSSIAN
            true_bias[i, j] = o.bias + (
                o.bias_sigma * g_bias.standard_normal() if gaussian else 0.0
            )
        for c, par in enumerate(clock_params):  # after the biases: their draws are unchanged
            true_clock[i, c] = par.true_value + (
                par.a_priori_sigma * g_bias.standard_normal() if par.drawn_per_run else 0.0
            )
        y[i] = shared.true_observables + true_bias[i] + sigma * g_noise.standard_normal((K, m))
    if clock_params:
        clock_partials = parameter_partials(clock_params, m, t_meas)  # (K, m, c)
        y += np.einsum("kmc,rc->rkm", clock_partials, true_clock)  # every run of the chunk
    y[:, ~shared.available] = np.nan
    # true value of every parameter, in model_parameters order
    true_parameters = np.zeros((n_runs, len(parameters)))
    is_bias = np.array([par.kind is ParameterKind.BIAS for par in parameters], dtype=bool)
    true_parameters[:, is_bias] = true_bias[
        :, [p.terms[0].observable for p in parameters if p.kind is ParameterKind.BIAS]
    ]
    is_clock = np.array([par.kind in clock_kinds for par in parameters], dtype=bool)
    true_parameters[:, is_clock] = true_clock
    for p, par in enumerate(parameters):  # dynamic parameters (Cr): fixed in every run
        if par.kind is ParameterKind.REFLECTIVITY:
            true_parameters[:, p] = par.true_value
    est_cols = [p for p, par in enumerate(parameters) if par.role is ParameterRole.ESTIMATED]
    # a-priori estimates of the parameters: 0 for biases and clocks, a Cr's model value
    x0[:, n_dyn:] = [parameters[p].a_priori_value for p in est_cols]
    return dataclasses.replace(
        shared,
        y=y,
        x0=x0,
        true_bias=true_bias,
        true_params=true_parameters[:, est_cols],
        true_parameters=true_parameters,
        first_run=int(start),
    )
