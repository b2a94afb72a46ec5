"""The batched navigation filter kernel: EKF, estimated-bias EKF and Schmidt-Kalman filter over
a measurement grid, all Monte Carlo runs at once (numba, parallel over groups of runs).

``run_filter(model, problem, outputs)`` takes three typed records: :class:`FilterModel` (the
dynamics and measurement model the filter assumes), :class:`FilterProblem` (a campaign's data:
grid, measurements, link ends, parameter terms, a-priori estimate, truth) and
:class:`FilterOutputs` (preallocated results, written in place).

State layout: ``x = [spacecraft 0 (6), spacecraft 1 (6), ..., estimated parameters (p)]`` in SI
(m, m/s, and the parameters' units); consider parameters ``c`` (q) with constant covariance
``B`` and a-priori value ``b0``, cross-covariance ``C`` (n, q). Each spacecraft's estimate is
propagated with its own 6x6 STM by the one propagator's fixed-step DOP853 kernel, the
``dynamics.lanes.LANES``-wide version (``integrate_fixed_lanes``): the runs of a group and
their spacecraft share its SIMD lanes. The covariance time update uses the block-diagonal STM
(upper triangles, mirrored) and the state-noise-compensation Q (estimation/process_noise.py
forms); scalar measurements are processed one at a time with the Joseph-form consider update
of estimation/kalman.py (identical algebra, expanded as a symmetric rank-two update with the
sparse measurement partial; docs/design/filters.md), which is the EKF update when q = 0. A full
group of the paper's shape (two spacecraft, 12 states, no parameters) does the same arithmetic
with its runs side by side, SIMD across them (estimation/group_update.py; the same bits).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numba
import numpy as np

from liaison_cli.dynamics.lanes import LANE_SCRATCH_SIZE, LANES, integrate_fixed_lanes
from liaison_cli.errors import InputError
from liaison_cli.estimation import consistency
from liaison_cli.estimation.group_update import (
    GROUP_LANES,
    GROUP_WORK_SIZE,
    pack_covariances,
    side_by_side_shape,
    update_group,
)
from liaison_cli.estimation.measurement_update import (
    H_DYN,
    OBS_RANGE,
    OBS_RANGE_LIGHT_TIME,
    OBS_RANGE_RATE,
    UPDATE_DONE,
    UPDATE_REFUSED,
    all_finite,
    consider_terms,
    measurement_partial,
    measurement_update,
)
from liaison_cli.estimation.parameters import parameter_terms
from liaison_cli.estimation.problem import FilterModel, FilterOutputs, FilterProblem
from liaison_cli.estimation.process_noise import add_process_noise, process_noise_terms
from liaison_cli.estimation.status import STATUS_DIVERGED, STATUS_INTEGRATION_FAILED, STATUS_OK
from liaison_cli.estimation.time_update import block_time_update, dynamic_parameter_update

#: Most runs in one group of the kernel (their NEES factorisations run interleaved).
RUN_LANES = GROUP_LANES  # 4


# ---------------------------------------------------------------------------------------------
# The kernel's steps: numba.njit(inline="always"), inlined into the kernel's IR, so that it
# compiles as the one function it was before it was carved (as plain njit calls the kernel was
# 7-12 % slower; docs/design/numba.md, "The filter kernel's steps")
# ---------------------------------------------------------------------------------------------

_STEP = {"cache": True, "error_model": "numpy", "inline": "always"}


@numba.njit(**_STEP)
def _start_runs(r0, x0, P0, C0, xs, Ps, Cs, status, fail_epoch):
    """Load the a-priori estimate of runs ``r0 .. r0 + nr - 1`` (``x0`` (R, n), ``P0`` (n, n),
    ``C0`` (n, q)) into the group's ``xs`` (nr, n), ``Ps`` (nr, n, n), ``Cs`` (nr, n, q), and
    mark them ``STATUS_OK`` (``fail_epoch`` -1)."""
    nr, n = xs.shape
    q = Cs.shape[2]
    for rr in range(nr):
        r = r0 + rr
        for i in range(n):
            xs[rr, i] = x0[r, i]
            for j in range(n):
                Ps[rr, i, j] = P0[i, j]
            for j in range(q):
                Cs[rr, i, j] = C0[i, j]
        status[r] = STATUS_OK
        fail_epoch[r] = -1


@numba.njit(**_STEP)
def _propagate_group(dynamics, t0, t1, xs, Phi, Psi, active, truth, k, lanes, with_cr):
    """Propagate every active run's spacecraft estimates from ``t0`` to ``t1`` (nondimensional
    times) and write their SI STMs (and Cr columns), (run, spacecraft) pairs side by side in
    the propagator's lanes.

    ``dynamics = (model_id, params, n_sub, scale, ratio, slot, estimated, considered, b0)``:
    ``slot`` the index in a parameter row of the dynamic parameter (Cr; -1: none),
    ``estimated`` and ``considered`` (n_sc,) each spacecraft's estimated (state index) or
    considered (index into ``b0``, its value) Cr, -1: none; a lane of a spacecraft with one
    propagates with its current estimate (or consider value) and integrates its column into
    ``Psi`` (nr, n_sc, 6), SI per unit Cr (only ``with_cr``, some spacecraft has one). ``params``
    (nr, n_sc, p) the model parameters of each (run, spacecraft) trajectory of the group,
    ``scale`` (6,) the SI size of one nondimensional unit of each state component, ``ratio``
    (6, 6) ``scale[i] / scale[j]`` (``Phi_si = S Phi_nd S^-1``). ``xs`` (nr, n) SI, in place;
    ``Phi`` (nr, n_sc, 6, 6) out; ``active`` (nr,); ``truth[0, k - 1]`` (SI) and the
    parameters of the group's first trajectory start an idle lane (any finite state will
    do); ``lanes = (Y, Kst, S, PL)`` the lanes' workspace, ``PL`` (n_batches, LANES, p) the
    passes' rows, filled once (``k == 1``; a stopped run's lane keeps its row; a Cr parameter
    rewrites its entry every step): an ephemeris row holds its table, 620 numbers.
    """
    model_id, params, n_sub, scale, ratio = (
        dynamics[0],
        dynamics[1],
        dynamics[2],
        dynamics[3],
        dynamics[4],
    )  # indexing, not unpacking: see _update_runs
    slot, cr_est, cr_con, b0 = dynamics[5], dynamics[6], dynamics[7], dynamics[8]
    Y, Kst, S, PL = lanes[0], lanes[1], lanes[2], lanes[3]
    n_sc = Phi.shape[1]
    n_par = params.shape[2]
    n_traj = xs.shape[0] * n_sc
    n_batches = (n_traj + LANES - 1) // LANES
    for bt in range(n_batches):
        # (run, spacecraft) of each lane counted on, not divided out (an integer division by the
        # run-time n_sc costs tens of cycles, and this runs for every lane and epoch)
        rr0, s0 = (bt * LANES) // n_sc, (bt * LANES) % n_sc
        rr, s = rr0, s0
        for lane in range(LANES):
            qq = bt * LANES + lane
            if lane > 0:
                s += 1
                if s == n_sc:
                    s = 0
                    rr += 1
            use = False
            if qq < n_traj:
                use = active[rr]
            for i in range(6):
                if use:
                    Y[i * LANES + lane] = xs[rr, 6 * s + i] / scale[i]
                else:  # an idle lane: any finite state will do
                    Y[i * LANES + lane] = truth[0, k - 1, i] / scale[i]
            if k == 1:
                for i in range(n_par):
                    PL[bt, lane, i] = params[rr, s, i] if qq < n_traj else params[0, 0, i]
            for i in range(36):
                Y[(6 + i) * LANES + lane] = 0.0
            for i in range(6):
                Y[(6 + 7 * i) * LANES + lane] = 1.0
            if with_cr:
                for i in range(6):
                    Y[(42 + i) * LANES + lane] = 0.0
                if use and cr_est[s] >= 0:
                    PL[bt, lane, slot] = xs[rr, cr_est[s]]
                elif use and cr_con[s] >= 0:
                    PL[bt, lane, slot] = b0[cr_con[s]]
                elif not use:  # an idle lane: its row's own (finite) Cr
                    PL[bt, lane, slot] = params[rr, s, slot] if qq < n_traj else params[0, 0, slot]
        integrate_fixed_lanes(model_id, PL[bt], Y, t0, t1, n_sub, True, with_cr, Kst, S)
        rr, s = rr0, s0
        for lane in range(LANES):
            qq = bt * LANES + lane
            if lane > 0:
                s += 1
                if s == n_sc:
                    s = 0
                    rr += 1
            if qq >= n_traj:
                break
            if not active[rr]:
                continue
            for i in range(6):
                xs[rr, 6 * s + i] = Y[i * LANES + lane] * scale[i]
                for j in range(6):
                    Phi[rr, s, i, j] = Y[(6 + 6 * i + j) * LANES + lane] * ratio[i, j]
                if with_cr:
                    Psi[rr, s, i] = Y[(42 + i) * LANES + lane] * scale[i]


@numba.njit(**_STEP)
def _update_runs(
    group,
    Qs,
    B,
    b0,
    data,
    r0,
    k,
    links,
    dt_ref,
    frame_rate_rad_s,
    limits,
    work,
    book,
    with_cr,
    lanes,
    by_lanes,
):
    """Time and measurement updates of the group's active runs at epoch ``k`` (``t_s[k]``).
    Returns the number of runs failed. ``by_lanes``: a full group of the paper's shape, whose
    runs go side by side (:func:`_update_side_by_side`, ``lanes`` its workspace; the same
    bits as the per-run updates below).

    Per run: a propagated estimate not finite fails the run (``STATUS_INTEGRATION_FAILED``);
    else ``P <- Phi P Phi^T + Q``, ``C <- Phi C`` (estimation/time_update.py's
    ``block_time_update`` and ``dynamic_parameter_update``, then
    :func:`~liaison_cli.estimation.process_noise.add_process_noise`), then the measurements one
    scalar at a time; one that ``measurement_update`` refuses fails the run
    (``STATUS_DIVERGED``) there, the rest of its epoch left as it was; one it edits out
    (beyond ``limits[1]`` sigmas) keeps its pre-fit residual with a NaN NIS, and the run goes
    on (``limits`` (2,): the divergence and editing thresholds, sigmas of the innovation).

    ``group = (xs, Ps, Cs, Phi, active, Psi)``: the group's estimates (nr, n), covariances (nr,
    n, n), cross-covariances (nr, n, q), STMs (nr, n_sc, 6, 6), active flags (nr,) and Cr
    columns (nr, n_sc, 6; :func:`_propagate_group`); ``Qs``
    (n_sc, 3) of :func:`~liaison_cli.estimation.process_noise.process_noise_terms`; ``book =
    (status, fail_epoch)`` the outputs' (R,); ``B`` (q, q), ``b0`` (q,) the consider
    covariance and a-priori values; ``data = (y, sigma, resid, nis)``: the problem's
    measurements (R, K, m) (NaN: none) and noise sigmas (K, m), units of each observable, and
    the outputs' pre-fit residuals and their normalised squares (R, K, m), written at ``[r, k -
    1]`` (NaN where no measurement); ``links = (initiator, transponder, kind, est_idx,
    est_coef, con_idx, con_coef, cr_est, cr_con)`` the observables and the spacecraft's
    dynamic parameters (FilterProblem); ``dt_ref`` s since the
    a-priori epoch; ``frame_rate_rad_s`` the rotation rate of the estimates' frame (the
    light-time range, ``measurement_partial``); ``work = (hidx, hval, cidx, cval, u, Kg,
    hC, T, V)`` workspace; ``with_cr`` some spacecraft has a Cr.

    Tuples are indexed, not unpacked, and none is nested: numba's parfor array analysis mixed
    up the shapes of either in an inlined step with the kernel's ("Dimension mismatch").
    """
    if by_lanes:
        return _update_side_by_side(
            group, Qs, data, r0, k, links, dt_ref, frame_rate_rad_s, limits, work, book, lanes
        )
    xs, Ps, Cs, Phi, active = group[0], group[1], group[2], group[3], group[4]
    status, fail_epoch = book[0], book[1]
    y, sigma, resid, nis = data[0], data[1], data[2], data[3]
    initiator, transponder, kind = links[0], links[1], links[2]
    est_idx, est_coef, con_idx, con_coef = links[3], links[4], links[5], links[6]
    hidx, hval, cidx, cval = work[0], work[1], work[2], work[3]
    u, Kg, hC, T, V = work[4], work[5], work[6], work[7], work[8]
    n_sc = Phi.shape[1]
    n_failed = 0
    for rr in range(xs.shape[0]):
        if not active[rr]:
            continue
        r = r0 + rr
        x = xs[rr]
        P = Ps[rr]
        C = Cs[rr]
        if not all_finite(x):
            _fail_run(status, fail_epoch, active, r, rr, k, STATUS_INTEGRATION_FAILED)
            n_failed += 1
            continue
        block_time_update(P, C, Phi[rr], n_sc, T, V)
        if with_cr:  # some Cr (none: the identity; a call binds seven arrays, above)
            dynamic_parameter_update(P, C, B, group[5][rr], links[7], links[8], u)
        add_process_noise(P, Qs)
        for jo in range(y.shape[2]):
            meas = y[r, k - 1, jo]
            if not np.isfinite(meas):
                resid[r, k - 1, jo] = np.nan
                nis[r, k - 1, jo] = np.nan
                continue
            h, nh = measurement_partial(
                x,
                6 * initiator[jo],
                6 * transponder[jo],
                kind[jo],
                frame_rate_rad_s,
                est_idx[jo],
                est_coef[jo],
                dt_ref,
                hidx,
                hval,
            )
            nb, nc = consider_terms(con_idx[jo], con_coef[jo], dt_ref, b0, cidx, cval)
            h += nb
            R = sigma[k - 1, jo] * sigma[k - 1, jo]
            nu = meas - h
            S_nu, code = measurement_update(
                x, P, C, B, nu, R, cidx, cval, nc, hidx, hval, nh, limits, u, Kg, hC
            )
            if code == UPDATE_REFUSED:
                _fail_run(status, fail_epoch, active, r, rr, k, STATUS_DIVERGED)
                n_failed += 1
                break
            resid[r, k - 1, jo] = nu
            nis[r, k - 1, jo] = nu * nu / S_nu if code == UPDATE_DONE else np.nan
    return n_failed


@numba.njit(**_STEP)
def _update_side_by_side(
    group, Qs, data, r0, k, links, dt_ref, frame_rate_rad_s, limits, work, book, lanes
):
    """:func:`_update_runs` for a full group of the paper's shape, its runs side by side
    (estimation/group_update.py; the same results bit for bit); ``lanes = (W, failed)`` that
    module's workspace. Returns the number of runs failed."""
    W, failed = lanes[0], lanes[1]
    hw = (work[0], work[1])
    update_group(group, Qs, data, r0, k, links, dt_ref, frame_rate_rad_s, limits, hw, W, failed)
    n_failed = 0
    for rr in range(failed.shape[0]):
        if failed[rr] != STATUS_OK:
            _fail_run(book[0], book[1], group[4], r0 + rr, rr, k, failed[rr])
            n_failed += 1
    return n_failed


@numba.njit(**_STEP)
def _record_errors(xs, Ps, active, truth, true_params, r0, k, es, err, sig):
    """Write estimate minus truth and ``sqrt(diag P)`` of the group's active runs at epoch
    ``k`` into ``err``, ``sig`` (R, K+1, n) (NaN for a negative variance), and the errors into
    ``es`` (nr, n) for :func:`_record_nees`. ``truth`` (n_sc, K+1, 6) SI, ``true_params``
    (R, p)."""
    nr, n = xs.shape
    n_dyn = 6 * truth.shape[0]
    for rr in range(nr):
        if not active[rr]:
            continue
        r = r0 + rr
        P = Ps[rr]
        for i in range(n_dyn):
            es[rr, i] = xs[rr, i] - truth[i // 6, k, i % 6]
        for i in range(n_dyn, n):
            es[rr, i] = xs[rr, i] - true_params[r, i - n_dyn]
        for i in range(n):
            err[r, k, i] = es[rr, i]
            sig[r, k, i] = np.sqrt(P[i, i]) if P[i, i] >= 0.0 else np.nan


@numba.njit(**_STEP)
def _fail_run(status, fail_epoch, active, r, rr, k, code):
    """Mark run ``r`` (``rr`` in its group) failed at epoch ``k`` with status ``code``."""
    status[r] = code
    fail_epoch[r] = k
    active[rr] = False


@numba.njit(**_STEP)
def _record_nees(Ps, es, active, r0, k, nees, status, fail_epoch, lanes):
    """Write the NEES ``es^T P^-1 es`` of the group's active runs at epoch ``k`` into ``nees``
    (R, K+1), failing (``STATUS_DIVERGED``) a run whose covariance is lost; ``lanes = (L, d,
    z, out, flat)`` the workspace of :func:`~liaison_cli.estimation.consistency.nees_group`.
    Returns the number of runs failed."""
    LL, dL, zL, nees_out = lanes[0], lanes[1], lanes[2], lanes[3]  # see _update_runs
    # failed runs' lanes: computed, unused
    consistency.nees_group(Ps, es, LL, dL, zL, lanes[4], nees_out)
    n_failed = 0
    for rr in range(Ps.shape[0]):
        if not active[rr]:
            continue
        r = r0 + rr
        if nees_out[rr] < 0.0:
            # Cholesky of P failed. After days without measurements (an outage, a long
            # prediction) P is indefinite by rounding alone while the filter is fine, and the
            # next update restores it: only a non-positive variance or a non-finite entry is a
            # diverged run; otherwise NEES is undefined here.
            if consistency.covariance_broken(Ps[rr]):
                nees[r, k] = nees_out[rr]
                _fail_run(status, fail_epoch, active, r, rr, k, STATUS_DIVERGED)
                n_failed += 1
            else:
                nees[r, k] = np.nan
        else:
            nees[r, k] = nees_out[rr]
    return n_failed


@numba.njit(**_STEP)
def _blank_failed_runs(r0, nr, status, fail_epoch, err, sig, resid, nis, nees):
    """Set every output of a failed run of the group NaN from its failing epoch on."""
    n_epochs = nees.shape[1] - 1
    n = err.shape[2]
    n_obs = resid.shape[2]
    for rr in range(nr):
        r = r0 + rr
        if status[r] == STATUS_OK:
            continue
        for kk in range(fail_epoch[r], n_epochs + 1):
            for i in range(n):
                err[r, kk, i] = np.nan
                sig[r, kk, i] = np.nan
            nees[r, kk] = np.nan
            if kk >= 1:
                for jo in range(n_obs):
                    resid[r, kk - 1, jo] = np.nan
                    nis[r, kk - 1, jo] = np.nan


@numba.njit(cache=True, parallel=True, nogil=True, error_model="numpy")
def _run_filter_kernel(model, problem, outputs, n_threads):
    """The numba kernel of :func:`run_filter`: ``model``, ``problem``, ``outputs`` are the
    :class:`_KernelModel`, :class:`_KernelProblem` and :class:`_KernelOutputs` of
    :func:`_kernel_arguments`.

    Runs are split into groups of at most ``min(RUN_LANES, LANES // n_sc)`` runs, as many groups
    as a multiple of ``n_threads`` when there are that many runs (threads get equal shares);
    the groups run in parallel and the (run, spacecraft) trajectories of a group share the SIMD
    lanes of the propagator. The grouping does not change any result: runs are independent,
    every lane is integrated alike.
    """
    # No tuple unpacking of four or more names here (Python compiles three or fewer without a
    # tuple): numba's parfor array analysis confused the temporaries of such unpacking with
    # those of the inlined steps ("Dimension mismatch").
    model_id, params, n_sub = model.model_id, model.params, model.n_sub
    length_m, time_s = model.length_m, model.time_s
    limits = np.array([model.divergence_sigma, model.edit_sigma])  # measurement_update
    q_form, q_value = model.q_form, model.q_value
    t_s, y, sigma = problem.t_s, problem.measurements, problem.measurement_sigma
    initiator, transponder, kind = problem.initiator, problem.transponder, problem.observable_kind
    est_idx, est_coef = problem.estimated_index, problem.estimated_coef
    con_idx, con_coef = problem.considered_index, problem.considered_coef
    x0, P0, C0 = problem.x0, problem.P0, problem.C0
    B, b0, truth = problem.B, problem.b0, problem.truth
    true_params = problem.true_parameters
    slot = model.dynamic_parameter_index
    cr_est, cr_con = problem.dynamic_estimated_index, problem.dynamic_considered_index
    err, sig, resid = outputs.errors, outputs.sigmas, outputs.residuals
    nis, nees = outputs.nis, outputs.nees
    status, fail_epoch = outputs.status, outputs.fail_epoch
    n_runs = y.shape[0]
    n_epochs = t_s.shape[0] - 1
    n = x0.shape[1]
    n_sc = truth.shape[0]
    q = B.shape[0]
    scale = np.empty(6)
    scale[:3] = length_m
    scale[3:] = length_m / time_s
    # the estimates' frame turns at frame_rate_rad_s (the light-time range needs it)
    frame_rate_rad_s = model.frame_rate_rad_s
    ratio = np.empty((6, 6))  # Phi_si = S Phi_nd S^-1
    for i in range(6):
        for j in range(6):
            ratio[i, j] = scale[i] / scale[j]
    n_cr = 0  # counted, not or-ed from False: a literal False compiled a second integrator
    for s in range(n_sc):
        if cr_est[s] >= 0 or cr_con[s] >= 0:
            n_cr += 1
    with_cr = n_cr > 0  # some spacecraft has a dynamic parameter (Cr)
    # the paper's shape: full groups take the side-by-side path (estimation/group_update.py)
    side_by_side = side_by_side_shape(n, n_sc, q, with_cr, est_idx, con_idx)
    per_group = max(1, min(RUN_LANES, LANES // n_sc))
    n_groups = max((n_runs + per_group - 1) // per_group, n_threads)
    n_groups = min(n_runs, (n_groups + n_threads - 1) // n_threads * n_threads)
    for grp in numba.prange(n_groups):
        r0 = n_runs * grp // n_groups
        nr = n_runs * (grp + 1) // n_groups - r0
        xs = np.empty((nr, n))
        Ps = np.empty((nr, n, n))
        Cs = np.empty((nr, n, q))
        Phi = np.empty((nr, n_sc, 6, 6))
        Psi = np.zeros((nr, n_sc, 6))
        active = np.ones(nr, dtype=np.bool_)
        group = (xs, Ps, Cs, Phi, active, Psi)
        book = (status, fail_epoch)
        dynamics = (model_id, params[r0 : r0 + nr], n_sub, scale, ratio, slot, cr_est, cr_con, b0)
        lanes = (
            np.empty(48 * LANES),
            np.empty((13, 48 * LANES)),
            np.zeros(LANE_SCRATCH_SIZE),
            np.empty(((nr * n_sc + LANES - 1) // LANES, LANES, params.shape[2])),
        )
        T = np.empty((6, 6))
        Qs = np.empty((n_sc, 3))
        V = np.empty(6)
        data = (y, sigma, resid, nis)
        links = (initiator, transponder, kind, est_idx, est_coef, con_idx, con_coef, cr_est, cr_con)
        hidx = np.empty(H_DYN + est_idx.shape[1], dtype=np.int64)
        hval = np.empty(H_DYN + est_idx.shape[1])
        cidx = np.empty(con_idx.shape[1], dtype=np.int64)
        cval = np.empty(con_idx.shape[1])
        work = (hidx, hval, cidx, cval, np.empty(n), np.empty(n), np.empty(q), T, V)
        es = np.zeros((nr, n))
        nees_work = (
            np.empty((n, n, nr)),
            np.empty((n, nr)),
            np.empty((n, nr)),
            np.empty(nr),
            np.empty(consistency.nees_fixed_work_size(n, nr)),  # flat: a fixed shape's
        )
        by_lanes = side_by_side and nr == GROUP_LANES
        group_lanes = (np.zeros(GROUP_WORK_SIZE), np.empty(GROUP_LANES, dtype=np.int64))
        _start_runs(r0, x0, P0, C0, xs, Ps, Cs, status, fail_epoch)
        if by_lanes:
            pack_covariances(Ps, group_lanes[0])
        n_active = nr
        for k in range(n_epochs + 1):
            if k > 0:
                t0 = t_s[k - 1] / time_s  # nondimensional
                t1 = t_s[k] / time_s
                _propagate_group(dynamics, t0, t1, xs, Phi, Psi, active, truth, k, lanes, with_cr)
                process_noise_terms(Qs, q_value, q_form, t_s[k] - t_s[k - 1])
                dt_ref = t_s[k] - t_s[0]
                n_active -= _update_runs(
                    group,
                    Qs,
                    B,
                    b0,
                    data,
                    r0,
                    k,
                    links,
                    dt_ref,
                    frame_rate_rad_s,
                    limits,
                    work,
                    book,
                    with_cr,
                    group_lanes,
                    by_lanes,
                )
            _record_errors(xs, Ps, active, truth, true_params, r0, k, es, err, sig)
            n_active -= _record_nees(Ps, es, active, r0, k, nees, status, fail_epoch, nees_work)
            if n_active == 0:
                break
        _blank_failed_runs(r0, nr, status, fail_epoch, err, sig, resid, nis, nees)


# ---------------------------------------------------------------------------------------------
# The typed problem (estimation/problem.py), unpacked into the kernel in one place
# ---------------------------------------------------------------------------------------------


class _KernelModel(NamedTuple):
    """:class:`FilterModel` as the kernel takes it."""

    model_id: int
    params: np.ndarray  # (R, n_sc, p): each (run, spacecraft) trajectory's kernel_params
    frame_rate_rad_s: float
    length_m: float
    time_s: float
    n_sub: int
    q_form: int
    q_value: np.ndarray
    divergence_sigma: float
    edit_sigma: float
    dynamic_parameter_index: int


#: :class:`FilterProblem` as the kernel takes it: a namedtuple (which numba unboxes) of its
#: fields, in its order, derived from the dataclass so that the two cannot drift apart.
_KernelProblem = NamedTuple(
    "_KernelProblem", [(f.name, np.ndarray) for f in dataclasses.fields(FilterProblem)]
)
#: :class:`FilterOutputs` as the kernel takes it (its fields, in its order).
_KernelOutputs = NamedTuple(
    "_KernelOutputs", [(f.name, np.ndarray) for f in dataclasses.fields(FilterOutputs)]
)


def _kernel_arguments(
    model: FilterModel, problem: FilterProblem, outputs: FilterOutputs
) -> tuple[_KernelModel, _KernelProblem, _KernelOutputs]:
    """The one place the typed records become the kernel's plain arrays and numbers.

    Every array reaches the kernel C-contiguous and writeable (copied if not: a slice, a
    Fortran-ordered fancy index, a read-only broadcast view): numba compiles one machine-code
    version per layout, so any other layout would cost a second compile of the kernel (about
    a minute) for the same numbers. Outputs that needed a copy are copied back by
    :func:`run_filter`.
    """
    est_idx, est_coef = parameter_terms(problem.estimated_index, problem.estimated_coef)
    con_idx, con_coef = parameter_terms(problem.considered_index, problem.considered_coef)
    kernel_model = _KernelModel(
        model_id=int(model.model_id),
        params=_kernel_array(model.trajectory_params(problem.n_runs, problem.truth.shape[0])),
        frame_rate_rad_s=float(model.frame_rate_rad_s),
        length_m=float(model.length_unit_m),
        time_s=float(model.time_unit_s),
        n_sub=int(model.substeps),
        q_form=model.process_noise_form.kernel_code,
        q_value=_kernel_array(np.asarray(model.process_noise, dtype=float)),
        divergence_sigma=float(model.residual_limit_sigma),
        edit_sigma=float(model.residual_edit_sigma),
        dynamic_parameter_index=int(model.dynamic_parameter_index),
    )
    fields = {name: getattr(problem, name) for name in _KernelProblem._fields}
    for name in (
        "initiator",
        "transponder",
        "observable_kind",
        "dynamic_estimated_index",
        "dynamic_considered_index",
    ):
        fields[name] = np.asarray(fields[name], dtype=np.int64)
    fields.update(
        estimated_index=est_idx,
        estimated_coef=est_coef,
        considered_index=con_idx,
        considered_coef=con_coef,
    )
    fields = {name: _kernel_array(value) for name, value in fields.items()}
    kernel_outputs = _KernelOutputs(
        **{f: _kernel_array(getattr(outputs, f)) for f in _KernelOutputs._fields}
    )
    return kernel_model, _KernelProblem(**fields), kernel_outputs


def _kernel_array(a: np.ndarray) -> np.ndarray:
    """``a`` itself when C-contiguous, writeable and (if floating) float64, else such a copy."""
    a = np.asarray(a)
    dtype = np.float64 if a.dtype.kind == "f" else None
    return np.require(a, dtype=dtype, requirements=("C_CONTIGUOUS", "WRITEABLE"))


def run_filter(
    model: FilterModel,
    problem: FilterProblem,
    outputs: FilterOutputs,
    *,
    n_threads: int | None = None,
) -> None:
    """Run the filter for every run of ``problem`` over epochs ``t_s[1:]``, writing into
    ``outputs`` (in place).

    Parameters
    ----------
    model : FilterModel
        The dynamics and measurement model, process noise, divergence threshold.
    problem : FilterProblem
        Grid, measurements, link ends, parameter terms, a-priori estimate and truth.
    outputs : FilterOutputs
        Preallocated (:meth:`FilterOutputs.allocate`) for the shapes of ``problem``.
    n_threads : int, optional
        Numba threads to split the runs for (default: ``numba.get_num_threads()``); results
        do not depend on it.

    Raises
    ------
    InputError
        When ``outputs`` does not match ``problem`` (shapes, int8 status, int64 fail_epoch) or
        ``model.process_noise`` has not one value per spacecraft.

    Notes
    -----
    Any layout of the per-run arrays works (e.g. slices of larger arrays, as
    ``campaign.monte_carlo.run_campaign`` passes them with ``runs``); the work runs on
    ``numba`` threads. The kernels use numpy's error model: a division by zero (an estimate at
    a primary's centre, a link whose ends coincide) gives inf/NaN, which flags the run
    (integration failed or diverged) instead of raising.
    """
    model.check(problem)
    outputs.check(problem)
    kind = np.asarray(problem.observable_kind)
    known = (OBS_RANGE, OBS_RANGE_RATE, OBS_RANGE_LIGHT_TIME)
    if not np.all(np.isin(kind, known)):
        raise InputError(
            f"observable_kind must be OBS_RANGE ({OBS_RANGE}), OBS_RANGE_RATE "
            f"({OBS_RANGE_RATE}) or OBS_RANGE_LIGHT_TIME ({OBS_RANGE_LIGHT_TIME}) for each "
            f"observable, got {kind.tolist()}"
        )
    if problem.n_runs == 0:
        return
    kernel_model, kernel_problem, kernel_outputs = _kernel_arguments(model, problem, outputs)
    _run_filter_kernel(
        kernel_model,
        kernel_problem,
        kernel_outputs,
        numba.get_num_threads() if n_threads is None else int(n_threads),
    )
    for name in _KernelOutputs._fields:  # the outputs the kernel wrote into a copy of
        given, written = getattr(outputs, name), getattr(kernel_outputs, name)
        if written is not given:
            given[...] = written
