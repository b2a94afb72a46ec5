"""The Monte Carlo navigation campaign: truth -> measurements -> filter, runs batched and
streamed.

``run_campaign(setup, ...)`` propagates the reference trajectories once (the truth: the paper
has no dynamics error; campaign/inputs.py), then chunk by chunk draws each run's measurements
(noise, and bias where it is realised per run) and initial estimate error from that run's own
seed, runs the batched numba filter (estimation/batch_filter.py) over the chunk, adds it into
the statistics (analysis/accumulate.py) and hands it to a sink (the results file writer).
Results are identical whatever the chunk size: every random number of run ``i`` comes from
``SeedSequence(seed).spawn(n_runs)[i]``, and the statistics add the runs one after the other.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from liaison_cli.analysis import statistics
from liaison_cli.analysis.accumulate import CampaignAccumulator
from liaison_cli.analysis.arc import ObservationArc, linearise_along_truth
from liaison_cli.analysis.crlb import CrlbResult, posterior_crlb, summarise_efficiency
from liaison_cli.campaign.inputs import (
    CampaignInputs,
    draw_runs,
    prepare_campaign,
    prepare_shared,
)
from liaison_cli.campaign.result import (
    STATUS_OK,
    CampaignLayout,
    CampaignResult,
    CampaignSummary,
    RunChunk,
    RunSink,
)
from liaison_cli.campaign.setup import CampaignSetup
from liaison_cli.errors import InputError
from liaison_cli.estimation import batch_filter
from liaison_cli.estimation.parameters import ParameterKind, ParameterRole, parameter_partials
from liaison_cli.estimation.problem import FilterModel, FilterOutputs, FilterProblem
from liaison_cli.estimation.process_noise import process_noise_covariance

#: ``prepare_campaign`` and ``CampaignInputs`` live in campaign/inputs.py; many callers take
#: them from here, beside the campaign they feed.
__all__ = ["CampaignInputs", "prepare_campaign", "run_campaign"]

_AXES = ("x", "y", "z", "vx", "vy", "vz")


class CrlbPrior(enum.Enum):
    """The covariance the Cramér-Rao bound starts from, ``J_0 = P_0^-1`` (analysis/crlb.py)."""

    #: The distribution the runs' initial estimate errors are drawn from (MonteCarloSettings):
    #: the bound of this Monte Carlo, which no estimator's mean squared error can beat.
    MONTE_CARLO = "monte_carlo"
    #: The filter's a-priori covariance (FilterSettings), usually more pessimistic: the bound
    #: of the problem as the filter believes it to be.
    FILTER = "filter"


def observation_arc(
    setup: CampaignSetup, inputs: CampaignInputs, *, cumulative_stms: bool = True
) -> ObservationArc:
    """Return the campaign's measurement model linearised along its truth: the STMs of the one
    propagator and the partials of every observable, with the campaign's noise sigmas,
    availability (NaN in ``inputs.y``) and the filter's a-priori sigmas
    (analysis/observability.py); ``cumulative_stms=False`` leaves out ``Phi(t_k, t_0)``,
    which only the Gramian needs."""
    n_dyn = 6 * len(setup.spacecraft)
    dynamic = any(
        par.kind is ParameterKind.REFLECTIVITY and par.role is not ParameterRole.NEGLECTED
        for par in inputs.parameters
    )
    return linearise_along_truth(
        setup.filter_dynamics,
        setup.initial_states_si,
        inputs.t_all,
        spacecraft=setup.spacecraft,
        observable_names=tuple(o.name for o in setup.observables),
        specs=[o.spec for o in setup.observables],
        sigma=inputs.sigma,
        available=inputs.available if inputs.available is not None else np.isfinite(inputs.y[0]),
        prior_sigma=np.sqrt(np.diag(inputs.P0))[:n_dyn],
        cumulative_stms=cumulative_stms,
        parameters=("reflectivity",) if dynamic else (),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class BoundModel:
    """What the Cramér-Rao bound of a campaign adds to its observation arc.

    Attributes
    ----------
    initial_covariance : np.ndarray
        ``(n + p, n + p)`` ``P_0 = J_0^-1``: states (CrlbPrior), then the bias parameters
        (the ``bias`` section's a-priori sigma), SI.
    process_noise : np.ndarray | None
        ``(n + p, n + p)`` (uniform grid) or ``(K, n + p, n + p)`` ``Q_k``; None when zero.
    parameter_partials : np.ndarray | None
        ``(K, m, p)``: the partials of each observable with respect to the parameters the
        filter estimates or considers at each measurement epoch (a bias: 1; a clock drift on a
        range: t).
    parameter_names, parameter_units : tuple[str, ...]
        ``(p,)`` e.g. ``"LUMIO-LPF.range.bias"``, ``"m"``.
    parameter_spacecraft : tuple[int, ...]
        ``(p,)`` a Cr's spacecraft (its STM column couples them), -1 for the others.
    """

    initial_covariance: np.ndarray
    process_noise: np.ndarray | None
    parameter_partials: np.ndarray | None
    parameter_names: tuple[str, ...]
    parameter_units: tuple[str, ...]
    parameter_spacecraft: tuple[int, ...] = ()


def bound_model(
    setup: CampaignSetup, inputs: CampaignInputs, *, prior: CrlbPrior = CrlbPrior.MONTE_CARLO
) -> BoundModel:
    """Return the prior, process noise and bias parameters of a campaign's CRLB.

    A bias or clock parameter the filter estimates or considers is a constant parameter of the
    bound with the a-priori sigma of the ``bias`` section (the bound of the joint problem; for a
    considered one, the states' block is the bound with it as a nuisance parameter); a Cr
    likewise, coupled to its spacecraft by its STM column; a neglected one is absent from the
    bound. Q is the filter's (:func:`process_noise_covariance`).
    """
    n_sc = len(setup.spacecraft)
    n_dyn = 6 * n_sc
    m = len(setup.observables)
    bound_parameters = tuple(
        par for par in inputs.parameters if par.role is not ParameterRole.NEGLECTED
    )
    p = len(bound_parameters)
    mc = setup.monte_carlo
    if prior is CrlbPrior.MONTE_CARLO:
        sd = np.tile([mc.initial_position_error_m] * 3 + [mc.initial_velocity_error_m_s] * 3, n_sc)
        P0_dyn = np.diag(sd**2)
    else:
        P0_dyn = inputs.P0[:n_dyn, :n_dyn]
    P0 = np.zeros((n_dyn + p, n_dyn + p))
    P0[:n_dyn, :n_dyn] = P0_dyn
    for q, par in enumerate(bound_parameters):
        P0[n_dyn + q, n_dyn + q] = par.a_priori_sigma**2
    partials = parameter_partials(bound_parameters, m, inputs.t_meas)
    Q = None
    if np.any(inputs.process_noise > 0):
        form = inputs.process_noise_form

        def q_matrix(dt_s: float) -> np.ndarray:
            out = np.zeros((n_dyn + p, n_dyn + p))
            for s in range(n_sc):
                block = slice(6 * s, 6 * s + 6)
                out[block, block] = process_noise_covariance(form, inputs.process_noise[s], dt_s)
            return out

        dt = np.diff(inputs.t_all)
        uniform = np.allclose(dt, dt[0], rtol=1e-12, atol=1e-9)
        Q = q_matrix(float(dt[0])) if uniform else np.stack([q_matrix(float(d)) for d in dt])
    return BoundModel(
        initial_covariance=P0,
        process_noise=Q,
        parameter_partials=partials if p else None,
        parameter_names=tuple(par.name for par in bound_parameters),
        parameter_units=tuple(par.unit for par in bound_parameters),
        parameter_spacecraft=tuple(
            par.spacecraft if par.kind is ParameterKind.REFLECTIVITY else -1
            for par in bound_parameters
        ),
    )


def campaign_crlb(
    setup: CampaignSetup,
    inputs: CampaignInputs,
    arc: ObservationArc | None = None,
    *,
    prior: CrlbPrior = CrlbPrior.MONTE_CARLO,
    measured: np.ndarray | None = None,
) -> CrlbResult:
    """Return the posterior CRLB of a campaign: the same truth, STMs, measurement noise and Q
    (:func:`bound_model`); ``measured`` ``(K, m)`` restricts the measurements."""
    arc = observation_arc(setup, inputs, cumulative_stms=False) if arc is None else arc
    model = bound_model(setup, inputs, prior=prior)
    return posterior_crlb(
        arc,
        initial_covariance=model.initial_covariance,
        process_noise=model.process_noise,
        parameter_partials=model.parameter_partials,
        parameter_names=model.parameter_names,
        measured=measured,
        parameter_spacecraft=model.parameter_spacecraft,
    )


def filter_model(setup: CampaignSetup, inputs: CampaignInputs) -> FilterModel:
    """Return the model the campaign's filter assumes: its dynamics (``filter_dynamics``, by
    default the truth's: the paper has no dynamics error), the filter settings' substeps and
    divergence threshold, and the process noise of ``inputs``; the kernel-row index of its Cr
    (``reflectivity``) when it has one, which an estimated or considered Cr sets."""
    dynamics = setup.filter_dynamics
    cr = dynamics.parameters.get("reflectivity")
    return FilterModel(
        model_id=dynamics.model_id,
        kernel_params=dynamics.kernel_params,
        length_unit_m=dynamics.units.length_m,
        time_unit_s=dynamics.units.time_s,
        frame_rate_rad_s=dynamics.frame_rate_rad_s,
        substeps=setup.filter.substeps,
        process_noise_form=inputs.process_noise_form,
        process_noise=inputs.process_noise,
        residual_limit_sigma=setup.filter.residual_limit_sigma,
        residual_edit_sigma=(
            float("inf")
            if setup.filter.residual_edit_sigma is None
            else setup.filter.residual_edit_sigma
        ),
        dynamic_parameter_index=-1 if cr is None else cr.index,
    )


def filter_problem(inputs: CampaignInputs) -> FilterProblem:
    """Return the campaign's data as the filter takes it (every run)."""
    return FilterProblem(
        t_s=inputs.t_all,
        measurements=inputs.y,
        measurement_sigma=inputs.sigma,
        initiator=inputs.initiator,
        transponder=inputs.transponder,
        observable_kind=inputs.observable_kind,
        estimated_index=inputs.estimated_index,
        estimated_coef=inputs.estimated_coef,
        considered_index=inputs.considered_index,
        considered_coef=inputs.considered_coef,
        x0=inputs.x0,
        P0=inputs.P0,
        C0=inputs.C0,
        B=inputs.B,
        b0=inputs.b0,
        truth=inputs.truth,
        true_parameters=inputs.true_params,
        dynamic_estimated_index=inputs.dynamic_estimated_index,
        dynamic_considered_index=inputs.dynamic_considered_index,
    )


def run_campaign(
    setup: CampaignSetup,
    *,
    n_runs: int | None = None,
    seed: int | None = None,
    chunk_runs: int | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    on_stage: Callable[[str], None] | None = None,
    sink: RunSink | None = None,
    keep_runs: bool = True,
) -> CampaignResult:
    """Run the Monte Carlo campaign and return its result (campaign/result.py).

    The runs are drawn, filtered and accumulated into the statistics chunk by chunk (each
    run's draws are its own: campaign/inputs.py), so with ``keep_runs=False`` the memory does
    not grow with the number of runs: each chunk goes to ``sink`` and is dropped.

    Parameters
    ----------
    n_runs, seed
        Override ``setup.monte_carlo``.
    chunk_runs
        Runs per chunk (default: :func:`default_chunk_runs`); results do not depend on it.
    on_progress
        Called with ``(runs_done, n_runs)`` after each chunk.
    on_stage
        Called with a short description as each stage starts: ``"truth and measurements"``,
        ``"filter"``, ``"Cramér-Rao bound and statistics"`` (the last takes about half the
        time of a year-long arc).
    sink
        Given the campaign's layout, then every chunk of runs in run order
        (``results.campaign_file.CampaignWriter`` writes them into a results file).
    keep_runs
        Keep every run's series in the result (``errors``, ``sigmas``, ``nees``,
        ``residuals``, ``nis``, ``measurement_values``); False leaves them None: the result
        then holds the layout, the statistics and the per-run scalars (status, true biases).
    """
    start = time.perf_counter()
    stage = on_stage or (lambda description: None)
    n_runs = setup.monte_carlo.n_runs if n_runs is None else n_runs
    seed = setup.monte_carlo.seed if seed is None else seed
    if n_runs < 1:
        raise InputError(f"n_runs must be >= 1, got {n_runs}")
    stage("truth and measurements")
    shared = prepare_shared(setup, seed=seed)
    layout = campaign_layout(setup, shared, n_runs)
    if sink is not None:
        sink.start(layout)
    stage("filter")
    K, m = shared.y.shape[1:]
    chunk = chunk_runs or default_chunk_runs(n_runs, bytes_per_run=run_bytes(K, shared.n_states, m))
    kept = _RunStore(layout, shared, keep_runs)
    acc = campaign_accumulator(setup, shared)
    model = filter_model(setup, shared)
    buffers = None
    for lo in range(0, n_runs, chunk):
        hi = min(lo + chunk, n_runs)
        inp = draw_runs(setup, shared, lo, hi)
        problem = filter_problem(inp)
        if keep_runs:
            out = kept.outputs.runs(lo, hi)
        else:  # one set of buffers, reused: the last chunk takes a view of its first runs
            buffers = buffers or FilterOutputs.allocate(problem)
            out = buffers.runs(0, hi - lo)
        batch_filter.run_filter(model, problem, out)
        _accumulate(acc, out.errors, out.sigmas, out.nees, out.nis, out.status, lo, shared)
        runs = kept.add(inp, out)
        if sink is not None:
            sink.add(runs)
        if on_progress is not None:
            on_progress(hi, n_runs)

    stage("Cramér-Rao bound and statistics")
    crlb = campaign_crlb(setup, shared)
    summary, series = summary_of(setup, shared, acc, kept.status, crlb=crlb)
    return CampaignResult(
        **{name: getattr(layout, name) for name in _LAYOUT_FIELDS},
        errors=kept.outputs.errors if keep_runs else None,
        sigmas=kept.outputs.sigmas if keep_runs else None,
        residuals=kept.outputs.residuals if keep_runs else None,
        nis=kept.outputs.nis if keep_runs else None,
        nees=kept.outputs.nees if keep_runs else None,
        measurement_values=kept.values,
        true_bias=kept.true_bias,
        status=kept.status,
        fail_epoch=kept.fail_epoch,
        elapsed_s=time.perf_counter() - start,
        summary=summary,
        # the bound of the filter's states (a considered bias is a parameter of the bound only)
        crlb_sigmas=crlb.sigmas[:, : shared.n_states],
        true_parameters=kept.true_parameters,
        rms_series=series,
    )


#: Chunks a campaign is cut into by default, when its chunks are not at their smallest or
#: largest: the progress steps, and the results writer (which writes a chunk while the next
#: one is filtered) waits on its last chunk alone, 1/32 of the writing.
CHUNKS = 32
#: Most runs of a default chunk: 64 runs of the paper's 14-day arc hold about 300 MB of filter
#: outputs and measurements (4.5 MB a run), whatever the number of runs.
MAX_CHUNK_RUNS = 64
#: Most bytes of a default chunk's series: a year-long arc (118 MB a run) streams 4 runs at a
#: time.
MAX_CHUNK_BYTES = 512 * 2**20

#: CampaignLayout fields a CampaignResult has too.
_LAYOUT_FIELDS = tuple(
    name
    for name in CampaignLayout.__dataclass_fields__
    if name not in ("n_runs", "with_measurement_values", "with_covariance")
)


def run_bytes(n_epochs: int, n_states: int, n_observables: int) -> int:
    """Bytes of one run's series in a chunk: errors, sigmas, NEES on the ``K + 1`` epochs,
    measurements, residuals and NIS on the ``K`` measurement epochs (float64)."""
    K, n, m = int(n_epochs), int(n_states), int(n_observables)
    return 8 * ((K + 1) * (2 * n + 1) + 3 * K * m)


def default_chunk_runs(n_runs: int, *, bytes_per_run: int = 0) -> int:
    """Runs per chunk: about CHUNKS chunks, big enough that every numba thread gets whole
    groups of runs (batch_filter.run_filter), at most MAX_CHUNK_RUNS runs and
    MAX_CHUNK_BYTES of series (:func:`run_bytes`), at least one run."""
    chunk = min(max(8 * numba.get_num_threads(), math.ceil(n_runs / CHUNKS)), MAX_CHUNK_RUNS)
    if bytes_per_run > 0:
        chunk = min(chunk, max(1, MAX_CHUNK_BYTES // bytes_per_run))
    return max(1, min(chunk, n_runs))


def campaign_layout(setup: CampaignSetup, shared: CampaignInputs, n_runs: int) -> CampaignLayout:
    """Return the names, epochs, truth and noise of a campaign's results."""
    state_names = tuple(f"{sc}.{ax}" for sc in setup.spacecraft for ax in _AXES)
    state_units = tuple(u for _ in setup.spacecraft for u in ("m",) * 3 + ("m/s",) * 3)
    return CampaignLayout(
        scenario_name=setup.name,
        spacecraft=tuple(setup.spacecraft),
        state_names=state_names + shared.param_names,
        state_units=state_units + shared.param_units,
        observable_names=tuple(o.name for o in setup.observables),
        observable_units=tuple(o.unit for o in setup.observables),
        bias_strategy=setup.filter.bias_strategy.value,
        t_s=shared.t_all,
        measurement_t_s=shared.t_meas,
        truth_states=shared.truth,
        measurement_sigma=shared.sigma,
        parameter_names=tuple(p.name for p in shared.parameters),
        parameter_units=tuple(p.unit for p in shared.parameters),
        parameter_strategies=tuple(p.role.value for p in shared.parameters),
        seed=int(shared.seed),
        n_runs=int(n_runs),
    )


class _RunStore:
    """The per-run arrays a campaign keeps: every series when ``keep``, else the scalars."""

    def __init__(self, layout: CampaignLayout, shared: CampaignInputs, keep: bool):
        R, K1, n = layout.n_runs, layout.t_s.size, shared.n_states
        m = len(layout.observable_names)
        self.keep = keep
        self.outputs = FilterOutputs.empty(R, K1, n, m) if keep else None
        self.values = np.empty((R, K1 - 1, m)) if keep else None
        self.status = self.outputs.status if keep else np.empty(R, dtype=np.int8)
        self.fail_epoch = self.outputs.fail_epoch if keep else np.empty(R, dtype=np.int64)
        self.true_bias = np.empty((R, m))
        self.true_parameters = np.empty((R, len(shared.parameters)))

    def add(self, inp: CampaignInputs, out: FilterOutputs) -> RunChunk:
        """Keep what is kept of runs ``inp.first_run ..``; return them as a chunk."""
        lo, hi = inp.first_run, inp.first_run + inp.n_runs
        if self.keep:
            self.values[lo:hi] = inp.y
        else:
            self.status[lo:hi] = out.status
            self.fail_epoch[lo:hi] = out.fail_epoch
        self.true_bias[lo:hi] = inp.true_bias
        self.true_parameters[lo:hi] = inp.true_parameters
        return RunChunk(
            first_run=lo,
            errors=out.errors,
            sigmas=out.sigmas,
            nees=out.nees,
            residuals=out.residuals,
            nis=out.nis,
            measurement_values=inp.y,
            true_bias=inp.true_bias,
            true_parameters=inp.true_parameters,
            status=out.status,
            fail_epoch=out.fail_epoch,
        )


def campaign_accumulator(setup: CampaignSetup, shared: CampaignInputs) -> CampaignAccumulator:
    """Return the empty accumulator of a campaign's statistics (analysis/accumulate.py)."""
    on_cadence = shared.nis_epochs
    return CampaignAccumulator(
        shared.t_all,
        shared.t_meas if on_cadence is None else shared.t_meas[on_cadence],
        after_s=setup.after_day * 86400.0,
        n_spacecraft=len(setup.spacecraft),
        n_states=shared.n_states,
    )


def _accumulate(
    acc: CampaignAccumulator,
    errors: np.ndarray,
    sigmas: np.ndarray,
    nees: np.ndarray,
    nis: np.ndarray,
    status: np.ndarray,
    first_run: int,
    shared: CampaignInputs,
) -> None:
    """Add the filter outputs of runs ``first_run ..`` into ``acc`` (the NIS on the epochs
    ``shared.nis_epochs``)."""
    nis = nis if shared.nis_epochs is None else nis[:, shared.nis_epochs]
    acc.add(errors, sigmas, nees, nis, status == STATUS_OK, first_run=first_run)


def summarise(
    setup: CampaignSetup,
    inp: CampaignInputs,
    err: np.ndarray,
    sig: np.ndarray,
    nis: np.ndarray,
    nees: np.ndarray,
    status: np.ndarray,
    *,
    crlb: CrlbResult | None = None,
    crlb_prior: CrlbPrior = CrlbPrior.MONTE_CARLO,
) -> CampaignSummary:
    """Return the campaign statistics of every run's filter outputs at once (the same numbers
    as run_campaign's, which accumulates them chunk by chunk; analysis/statistics.py defines
    each), and the filter efficiency against ``crlb`` (campaign_crlb) if given."""
    acc = campaign_accumulator(setup, inp)
    _accumulate(acc, err, sig, nees, nis, status, 0, inp)
    return summary_of(setup, inp, acc, status, crlb=crlb, crlb_prior=crlb_prior)[0]


def summary_of(
    setup: CampaignSetup,
    inp: CampaignInputs,
    acc: CampaignAccumulator,
    status: np.ndarray,
    *,
    crlb: CrlbResult | None = None,
    crlb_prior: CrlbPrior = CrlbPrior.MONTE_CARLO,
) -> tuple[CampaignSummary, dict[str, dict[str, np.ndarray]]]:
    """Return the campaign statistics from its accumulated runs, and each spacecraft's RMS
    series (CampaignResult.rms_series); the filter efficiency against ``crlb`` if given."""
    per_sc, series, efficiency = {}, {}, {}
    if crlb is not None:
        position_bound, velocity_bound = crlb.spacecraft_bounds(len(setup.spacecraft))
        for s, name in enumerate(setup.spacecraft):
            efficiency[name] = summarise_efficiency(
                acc.efficiency[s], position_bound[s], velocity_bound[s]
            )
    for s, name in enumerate(setup.spacecraft):
        req = None
        if setup.requirement is not None and name in setup.requirement.spacecraft:
            req = (setup.requirement.position_m, setup.requirement.velocity_m_s)
        per_sc[name], series[name] = statistics.summarise_spacecraft(acc.spacecraft[s], req)
    consistency, _ = statistics.summarise_consistency(acc.consistency)
    bias_rms = {
        name: statistics.arc_rms(acc.parameters[p].series(), acc.after)
        for p, name in enumerate(inp.param_names)
    }
    summary = CampaignSummary(
        after_day=setup.after_day,
        spacecraft=per_sc,
        mean=statistics.mean_summary(list(per_sc.values())),
        consistency=consistency,
        bias_error_rms=bias_rms,
        diverged_runs=int(np.sum(status != STATUS_OK)),
        filter_efficiency=efficiency,
        crlb_prior=crlb_prior.value if crlb is not None else "",
        availability=dict(inp.availability),
        warnings=tuple(inp.warnings),
    )
    return summary, series
