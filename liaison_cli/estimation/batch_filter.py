"""The batched navigation filter kernel: EKF, estimated-bias EKF and Schmidt-Kalman filter over
a measurement grid, all Monte Carlo runs at once (numba, parallel over groups of runs).

State layout: ``x = [spacecraft 0 (6), spacecraft 1 (6), ..., estimated parameters (p)]`` in SI
(m, m/s, and the parameters' units); consider parameters ``c`` (q) with constant covariance
``B`` and a-priori value ``b0``, cross-covariance ``C`` (n, q). Each spacecraft's estimate is
propagated with its own 6x6 STM by the one propagator's fixed-step DOP853 kernel, the
``dynamics.propagate.LANES``-wide version (``integrate_fixed_lanes``): the runs of a group and
their spacecraft share its SIMD lanes. The covariance time update uses the block-diagonal STM
(upper triangles, mirrored) and the state-noise-compensation Q (estimation/process_noise.py
forms); scalar measurements are processed one at a time with the Joseph-form consider update
of estimation/kalman.py (identical algebra, expanded as a symmetric rank-two update with the
sparse measurement partial; docs/design/filters.md), which is the EKF update when q = 0.
"""

from __future__ import annotations

import numba
import numpy as np

from liaison_cli.dynamics.propagate import LANE_SCRATCH_SIZE, LANES, integrate_fixed_lanes
from liaison_cli.measurements import kernels as measurement_kernels

#: Observable kinds of the kernel: the codes of measurements/kernels.py, which
#: ``measurements.observables.ObservableSpec.code`` derives from the scenario.
OBS_RANGE = measurement_kernels.RANGE
OBS_RANGE_RATE = measurement_kernels.RANGE_RATE
OBS_RANGE_LIGHT_TIME = measurement_kernels.RANGE_LIGHT_TIME

STATUS_OK = 0
STATUS_INTEGRATION_FAILED = 1
STATUS_DIVERGED = 2

Q_FORM_PAPER = 0  # Q_vel = sigma^2 dt^2 (Hill 2008, the paper's Q_m); sigma in m/s^2
Q_FORM_CONTINUOUS = 1  # Q_vel = q dt (continuous white acceleration); q in m^2/s^3

_H_DYN = 12  # nonzero state partials of one measurement (range-rate), before its parameters
#: Most runs in one group of the kernel (their NEES factorisations run interleaved).
RUN_LANES = 4


@numba.njit(cache=True, error_model="numpy")
def _nees_lanes(P, e, L, d, z, out):
    """``out[l] = e[l]^T P[l]^-1 e[l]`` for the ``nl`` covariances ``P`` (nl, n, n) (lower
    triangles used) and errors ``e`` (nl, n), by Cholesky; -1.0 where ``P[l]`` is not positive
    definite.

    The factorisations run interleaved, lane innermost: each is one long dependency chain, so
    side by side they keep the floating-point units busy. Workspace: ``L`` (n, n, >= nl) the
    factors, ``d`` (n, >= nl) the reciprocals of their diagonals, ``z`` (n, >= nl) the forward
    substitutions; ``out`` (>= nl,).
    """
    nl, n = P.shape[0], P.shape[1]
    for lane in range(nl):
        out[lane] = 0.0
    for i in range(n):
        for j in range(i + 1):
            for lane in range(nl):
                s = P[lane, i, j]
                for k in range(j):
                    s -= L[i, k, lane] * L[j, k, lane]
                if i == j:
                    if not s > 0.0:
                        out[lane] = -1.0
                    L[i, i, lane] = np.sqrt(s)
                    d[i, lane] = 1.0 / L[i, i, lane]
                else:
                    L[i, j, lane] = s * d[j, lane]
    for i in range(n):
        for lane in range(nl):
            s = e[lane, i]
            for k in range(i):
                s -= L[i, k, lane] * z[k, lane]
            z[i, lane] = s * d[i, lane]
    for lane in range(nl):
        if out[lane] == 0.0:
            total = 0.0
            for i in range(n):
                total += z[i, lane] * z[i, lane]
            out[lane] = total


@numba.njit(cache=True)
def _time_update(P, C, Phi, n_sc, T, V):
    """``P <- Phi P Phi^T`` and ``C <- Phi C`` for the block-diagonal ``Phi`` (n_sc, 6, 6); the
    parameters' rows are unchanged. Upper triangle of P computed, then mirrored. ``T`` (6, 6)
    and ``V`` (6,) workspace. (Rows of Phi and T are read into locals once: no reloading
    after every store, which the compiler cannot rule out aliasing with.)"""
    n = P.shape[0]
    q = C.shape[1]
    n_dyn = 6 * n_sc
    for s in range(n_sc):
        o = 6 * s
        for s2 in range(s, n_sc):
            o2 = 6 * s2
            # T = Phi_s P[s block, s2 block]
            for i in range(6):
                f0, f1, f2 = Phi[s, i, 0], Phi[s, i, 1], Phi[s, i, 2]
                f3, f4, f5 = Phi[s, i, 3], Phi[s, i, 4], Phi[s, i, 5]
                for j in range(6):
                    c = o2 + j
                    T[i, j] = (
                        f0 * P[o, c]
                        + f1 * P[o + 1, c]
                        + f2 * P[o + 2, c]
                        + f3 * P[o + 3, c]
                        + f4 * P[o + 4, c]
                        + f5 * P[o + 5, c]
                    )
            # P[s block, s2 block] = T Phi_s2^T (upper triangle only on the diagonal block)
            for i in range(6):
                t0, t1, t2 = T[i, 0], T[i, 1], T[i, 2]
                t3, t4, t5 = T[i, 3], T[i, 4], T[i, 5]
                for j in range(i if s2 == s else 0, 6):
                    P[o + i, o2 + j] = (
                        t0 * Phi[s2, j, 0]
                        + t1 * Phi[s2, j, 1]
                        + t2 * Phi[s2, j, 2]
                        + t3 * Phi[s2, j, 3]
                        + t4 * Phi[s2, j, 4]
                        + t5 * Phi[s2, j, 5]
                    )
        # parameter columns of P and all columns of C: rows of block s times Phi_s
        for j in range(n_dyn, n):
            for i in range(6):
                v = 0.0
                for m in range(6):
                    v += Phi[s, i, m] * P[o + m, j]
                V[i] = v
            for i in range(6):
                P[o + i, j] = V[i]
        for j in range(q):
            for i in range(6):
                v = 0.0
                for m in range(6):
                    v += Phi[s, i, m] * C[o + m, j]
                V[i] = v
            for i in range(6):
                C[o + i, j] = V[i]
    for i in range(n):
        for j in range(i + 1, n):
            P[j, i] = P[i, j]


@numba.njit(cache=True)
def _process_noise(Qs, q_value, q_form, dt):
    """State noise compensation per spacecraft (Q_FORM_* forms) over ``dt``: ``Qs[s]`` is
    ``(qpp, qpv, qvv)``, the position, cross and velocity terms of every axis."""
    for s in range(Qs.shape[0]):
        if q_form == Q_FORM_PAPER:
            s2 = q_value[s] * q_value[s]
            Qs[s, 0], Qs[s, 1], Qs[s, 2] = dt**4 * s2 / 3.0, dt**3 * s2 / 2.0, dt**2 * s2
        else:
            Qs[s, 0], Qs[s, 1], Qs[s, 2] = (
                q_value[s] * dt**3 / 3.0,
                q_value[s] * dt**2 / 2.0,
                q_value[s] * dt,
            )


@numba.njit(cache=True)
def _add_process_noise(P, Qs):
    """Add the state noise compensation ``Qs`` (n_sc, 3) of :func:`_process_noise` to P."""
    for s in range(Qs.shape[0]):
        qpp, qpv, qvv = Qs[s, 0], Qs[s, 1], Qs[s, 2]
        if qpp == 0.0 and qpv == 0.0 and qvv == 0.0:
            continue
        o = 6 * s
        for i in range(3):
            P[o + i, o + i] += qpp
            P[o + i, o + 3 + i] += qpv
            P[o + 3 + i, o + i] += qpv
            P[o + 3 + i, o + 3 + i] += qvv


@numba.njit(cache=True)
def _all_finite(x):
    """True if every element of the 1-D array ``x`` is finite."""
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def _measurement_partial(x, a, b, kind, frame_rate_rad_s, est_idx, est_coef, dt_ref, hidx, hval):
    """Predicted value ``h(x)`` of the observable ``kind`` (``OBS_*``) between the initiator's
    state block ``a`` and the transponder's ``b``, plus its estimated parameters' terms, and
    its nonzero partials: ``H[hidx[k]] = hval[k]`` for ``k < nh``. Returns ``(h, nh)``.

    The observable and its partials are the one measurement model's
    (``measurements.kernels.observe``; ``frame_rate_rad_s``: the states' frame rotation rate,
    rad/s, for the light-time range); a range has no velocity partials, so its six zeros are
    left out of ``H``. Parameter term ``e`` (``est_idx[e] >= 0``) has the partial
    ``est_coef[e, 0] + est_coef[e, 1] dt_ref`` (``dt_ref``: time since the a-priori epoch, s)
    and adds partial times ``x[est_idx[e]]`` to ``h``: a constant bias (1, 0), a clock offset
    on a range (1, 0), a clock drift on a range (0, 1) or on a range-rate (1, 0)."""
    h = measurement_kernels.observe(kind, x[a : a + 6], x[b : b + 6], frame_rate_rad_s, hval)
    if kind == OBS_RANGE:
        for i in range(3):
            hidx[i] = a + i
            hidx[3 + i] = b + i
            hval[3 + i] = hval[6 + i]
        nh = 6
    else:
        for i in range(6):
            hidx[i] = a + i
            hidx[6 + i] = b + i
        nh = 12
    for e in range(est_idx.shape[0]):
        ie = est_idx[e]
        if ie >= 0:
            p = est_coef[e, 0] + est_coef[e, 1] * dt_ref
            h += p * x[ie]
            hidx[nh] = ie
            hval[nh] = p
            nh += 1
    return h, nh


@numba.njit(cache=True)
def _consider_terms(con_idx, con_coef, dt_ref, b0, cidx, cval):
    """The consider parameters' terms of one measurement (as :func:`_measurement_partial`'s
    estimated ones): ``N[cidx[a]] = cval[a]`` for ``a < nc``. Returns ``(N b0, nc)``."""
    nc = 0
    nb = 0.0
    for e in range(con_idx.shape[0]):
        ic = con_idx[e]
        if ic >= 0:
            p = con_coef[e, 0] + con_coef[e, 1] * dt_ref
            nb += p * b0[ic]
            cidx[nc] = ic
            cval[nc] = p
            nc += 1
    return nb, nc


@numba.njit(cache=True)
def _covariance_broken(P):
    """True if a variance is not positive or an entry is not finite: the covariance is lost
    (a diverged filter), not merely indefinite by rounding."""
    n = P.shape[0]
    for i in range(n):
        if not P[i, i] > 0.0:
            return True
        for j in range(n):
            if not np.isfinite(P[i, j]):
                return True
    return False


# No fastmath={"contract"} here: with it, the kernel compiled fresh and the same kernel loaded
# from numba's cache contracted different products into FMAs, so a first run and every later
# run differed by ~1e-8 relative (tests/unit/estimation/test_kernel_determinism.py).
@numba.njit(cache=True, error_model="numpy")
def _measurement_update(
    x, P, C, B, meas, h, R, cidx, cval, nc, hidx, hval, nh, divergence_sigma, u, Kg, hC
):
    """Scalar Joseph-form consider update of ``x``, ``P``, ``C`` (in place) with the sparse
    partials ``H`` (``hidx, hval, nh``) and ``N`` (``cidx, cval, nc``; ``nc = 0``: nothing
    considered) and noise variance ``R``.

    With ``u = P H^T + C N^T``, ``S = H P H^T + 2 H C N^T + N B N^T + R`` and ``K = u / S``, the
    Joseph form ``(I - K H) P (I - K H)^T - (I - K H) C N^T K^T - K N C^T (I - K H)^T +
    K (N B N^T + R) K^T`` expands to ``P - K u^T - u K^T + S K K^T`` (for any gain K: the
    form keeps its first-order insensitivity to gain errors); ``C <- (I - K H) C - K N B``.
    Returns ``(nu, S, ok)``: ``ok`` is False, and nothing is updated, when S is not a positive
    finite number or ``|nu| > divergence_sigma sqrt(S)``.
    """
    n = P.shape[0]
    q = C.shape[1]
    nbn = 0.0
    for a in range(nc):
        for b in range(nc):
            nbn += cval[a] * cval[b] * B[cidx[a], cidx[b]]
    hph = 0.0
    hcn = 0.0
    for i in range(n):
        v = 0.0
        for k in range(nh):
            v += P[i, hidx[k]] * hval[k]
        u[i] = v
    for k in range(nh):
        hph += hval[k] * u[hidx[k]]
        if nc > 0:
            cn = 0.0
            for a in range(nc):
                cn += C[hidx[k], cidx[a]] * cval[a]
            hcn += hval[k] * cn
    for a in range(nc):
        for i in range(n):
            u[i] += C[i, cidx[a]] * cval[a]
    S = hph + 2.0 * hcn + nbn + R
    nu = meas - h
    if not (S > 0.0) or not np.isfinite(S):
        return nu, S, False
    if abs(nu) > divergence_sigma * np.sqrt(S):
        return nu, S, False
    for i in range(n):
        Kg[i] = u[i] / S
    for i in range(n):
        ki = Kg[i]
        ui = u[i]
        ski = S * ki
        for j in range(i, n):
            v = P[i, j] - ki * u[j] - ui * Kg[j] + ski * Kg[j]
            P[i, j] = v
            P[j, i] = v
    if q > 0:
        for j in range(q):
            v = 0.0
            for k in range(nh):
                v += hval[k] * C[hidx[k], j]
            for a in range(nc):
                v += cval[a] * B[cidx[a], j]
            hC[j] = v
        for i in range(n):
            for j in range(q):
                C[i, j] -= Kg[i] * hC[j]
    for i in range(n):
        x[i] += Kg[i] * nu
    return nu, S, True


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _run_filter_kernel(
    model_id,
    params,
    length_m,
    time_s,
    t_s,
    y,
    sigma,
    obs_a,
    obs_b,
    obs_kind,
    obs_est,
    obs_est_coef,
    obs_con,
    obs_con_coef,
    x0,
    P0,
    C0,
    B,
    b0,
    q_value,
    q_form,
    n_sub,
    truth,
    true_params,
    divergence_sigma,
    err,
    sig,
    resid,
    nis,
    nees,
    status,
    fail_epoch,
    n_threads,
):
    """The numba kernel of :func:`run_filter` (its arguments with the parameter terms as
    ``(m, E)`` indices and ``(m, E, 2)`` coefficients, then the thread count).

    Runs are split into groups of at most ``min(RUN_LANES, LANES // n_sc)`` runs, as many groups
    as a multiple of ``n_threads`` when there are that many runs (threads get equal shares);
    the groups run in parallel and the (run, spacecraft) trajectories of a group share the SIMD
    lanes of the propagator. The grouping does not change any result: runs are independent,
    every lane is integrated alike.
    """
    n_runs = y.shape[0]
    n_epochs = t_s.shape[0] - 1
    n_obs = y.shape[2]
    n = x0.shape[1]
    n_sc = truth.shape[0]
    n_dyn = 6 * n_sc
    q = B.shape[0]
    vel_unit = length_m / time_s
    # the estimates are in the dynamics' rotating frame, turning at 1 / time_s (light-time range)
    frame_rate_rad_s = 1.0 / time_s
    scale = np.empty(6)
    scale[:3] = length_m
    scale[3:] = vel_unit
    ratio = np.empty((6, 6))  # Phi_si = S Phi_nd S^-1
    for i in range(6):
        for j in range(6):
            ratio[i, j] = scale[i] / scale[j]
    per_group = max(1, min(RUN_LANES, LANES // n_sc))
    n_groups = max((n_runs + per_group - 1) // per_group, n_threads)
    n_groups = min(n_runs, (n_groups + n_threads - 1) // n_threads * n_threads)
    for grp in numba.prange(n_groups):
        r0 = n_runs * grp // n_groups
        nr = n_runs * (grp + 1) // n_groups - r0
        n_traj = nr * n_sc
        n_batches = (n_traj + LANES - 1) // LANES
        xs = np.empty((nr, n))
        Ps = np.empty((nr, n, n))
        Cs = np.empty((nr, n, q))
        Phi = np.empty((nr, n_sc, 6, 6))
        active = np.ones(nr, dtype=np.bool_)
        Y = np.empty(42 * LANES)
        Kst = np.empty((13, 42 * LANES))
        S = np.zeros(LANE_SCRATCH_SIZE)
        T = np.empty((6, 6))
        Qs = np.empty((n_sc, 3))
        V = np.empty(6)
        hidx = np.empty(_H_DYN + obs_est.shape[1], dtype=np.int64)
        hval = np.empty(_H_DYN + obs_est.shape[1])
        cidx = np.empty(obs_con.shape[1], dtype=np.int64)
        cval = np.empty(obs_con.shape[1])
        u = np.empty(n)
        Kg = np.empty(n)
        hC = np.empty(q)
        es = np.zeros((nr, n))
        LL = np.empty((n, n, nr))
        dL = np.empty((n, nr))
        zL = np.empty((n, nr))
        nees_out = np.empty(nr)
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
        n_active = nr
        for k in range(n_epochs + 1):
            if k > 0:
                # -- propagation: (run, spacecraft) pairs side by side in the lanes, nondimensional
                t0 = t_s[k - 1] / time_s
                t1 = t_s[k] / time_s
                for bt in range(n_batches):
                    for lane in range(LANES):
                        qq = bt * LANES + lane
                        rr = qq // n_sc
                        s = qq % n_sc
                        use = False
                        if qq < n_traj:
                            use = active[rr]
                        for i in range(6):
                            if use:
                                Y[i * LANES + lane] = xs[rr, 6 * s + i] / scale[i]
                            else:  # an idle lane: any finite state will do
                                Y[i * LANES + lane] = truth[0, k - 1, i] / scale[i]
                        for i in range(36):
                            Y[(6 + i) * LANES + lane] = 0.0
                        for i in range(6):
                            Y[(6 + 7 * i) * LANES + lane] = 1.0
                    integrate_fixed_lanes(model_id, params, Y, t0, t1, n_sub, True, Kst, S)
                    for lane in range(LANES):
                        qq = bt * LANES + lane
                        if qq >= n_traj:
                            break
                        rr = qq // n_sc
                        s = qq % n_sc
                        if not active[rr]:
                            continue
                        for i in range(6):
                            xs[rr, 6 * s + i] = Y[i * LANES + lane] * scale[i]
                            for j in range(6):
                                Phi[rr, s, i, j] = Y[(6 + 6 * i + j) * LANES + lane] * ratio[i, j]
                _process_noise(Qs, q_value, q_form, t_s[k] - t_s[k - 1])
                for rr in range(nr):
                    if not active[rr]:
                        continue
                    r = r0 + rr
                    x = xs[rr]
                    P = Ps[rr]
                    C = Cs[rr]
                    if not _all_finite(x):
                        status[r] = STATUS_INTEGRATION_FAILED
                        fail_epoch[r] = k
                        active[rr] = False
                        n_active -= 1
                        continue
                    # -- time update
                    _time_update(P, C, Phi[rr], n_sc, T, V)
                    _add_process_noise(P, Qs)
                    # -- measurement updates, one scalar at a time
                    dt_ref = t_s[k] - t_s[0]
                    for jo in range(n_obs):
                        meas = y[r, k - 1, jo]
                        if not np.isfinite(meas):
                            resid[r, k - 1, jo] = np.nan
                            nis[r, k - 1, jo] = np.nan
                            continue
                        h, nh = _measurement_partial(
                            x,
                            6 * obs_a[jo],
                            6 * obs_b[jo],
                            obs_kind[jo],
                            frame_rate_rad_s,
                            obs_est[jo],
                            obs_est_coef[jo],
                            dt_ref,
                            hidx,
                            hval,
                        )
                        nb, nc = _consider_terms(
                            obs_con[jo], obs_con_coef[jo], dt_ref, b0, cidx, cval
                        )
                        h += nb
                        R = sigma[k - 1, jo] * sigma[k - 1, jo]
                        nu, S_nu, ok = _measurement_update(
                            x,
                            P,
                            C,
                            B,
                            meas,
                            h,
                            R,
                            cidx,
                            cval,
                            nc,
                            hidx,
                            hval,
                            nh,
                            divergence_sigma,
                            u,
                            Kg,
                            hC,
                        )
                        if not ok:
                            status[r] = STATUS_DIVERGED
                            fail_epoch[r] = k
                            active[rr] = False
                            n_active -= 1
                            break
                        resid[r, k - 1, jo] = nu
                        nis[r, k - 1, jo] = nu * nu / S_nu
            # -- record errors, sigmas and NEES after this epoch's updates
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
            _nees_lanes(Ps, es, LL, dL, zL, nees_out)  # failed runs' lanes: computed, unused
            for rr in range(nr):
                if not active[rr]:
                    continue
                r = r0 + rr
                if nees_out[rr] < 0.0:
                    # Cholesky of P failed. After days without measurements (an outage, a
                    # long prediction) P is indefinite by rounding alone while the filter is
                    # fine, and the next update restores it: only a non-positive variance or
                    # a non-finite entry is a diverged run; otherwise NEES is undefined here.
                    if _covariance_broken(Ps[rr]):
                        nees[r, k] = nees_out[rr]
                        status[r] = STATUS_DIVERGED
                        fail_epoch[r] = k
                        active[rr] = False
                        n_active -= 1
                    else:
                        nees[r, k] = np.nan
                else:
                    nees[r, k] = nees_out[rr]
            if n_active == 0:
                break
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


def parameter_terms(
    index: np.ndarray, coef: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Return the kernel's ``(m, E)`` parameter indices and ``(m, E, 2)`` coefficients.

    ``index`` is ``(m,)`` (one parameter per observable, -1: none) or ``(m, E)``; ``coef``
    ``(m, E, 2)`` gives each term's partial ``coef[..., 0] + coef[..., 1] (t - t_0)`` (None:
    constant partials of 1, additive biases).
    """
    idx = np.asarray(index, dtype=np.int64)
    if idx.ndim == 1:
        idx = idx[:, None]
    if coef is None:
        coef = np.zeros((*idx.shape, 2))
        coef[..., 0] = 1.0
    coef = np.asarray(coef, dtype=float)
    if coef.shape != (*idx.shape, 2):
        raise ValueError(
            f"parameter coefficients of shape {coef.shape}, expected {(*idx.shape, 2)}"
        )
    return np.ascontiguousarray(idx), np.ascontiguousarray(coef)


def run_filter(
    model_id,
    params,
    length_m,
    time_s,
    t_s,
    y,
    sigma,
    obs_a,
    obs_b,
    obs_kind,
    obs_est,
    obs_con,
    x0,
    P0,
    C0,
    B,
    b0,
    q_value,
    q_form,
    n_sub,
    truth,
    true_params,
    divergence_sigma,
    err,
    sig,
    resid,
    nis,
    nees,
    status,
    fail_epoch,
    *,
    obs_est_coef=None,
    obs_con_coef=None,
    n_threads=None,
):
    """Run the filter for every run over epochs ``t_s[1:]``, writing into the output arrays.

    Parameters
    ----------
    model_id, params, length_m, time_s
        The dynamics model (``dynamics.propagate``: ``model_id``, ``kernel_params``) and its
        canonical units (m, s).
    t_s
        ``(K+1,)`` epochs, s; ``t_s[0]`` is the a-priori epoch.
    y
        ``(R, K, m)`` measurements per run at ``t_s[1:]`` (NaN: none).
    sigma
        ``(K, m)`` measurement noise sigmas.
    obs_a, obs_b, obs_kind
        ``(m,)`` per observable: the spacecraft at its two ends and its kind (``OBS_*``).
    obs_est, obs_con
        Per observable, the state indices of its estimated parameters and the indices of its
        consider parameters: ``(m,)`` (one each at most, -1: none) or ``(m, E)``; with
        ``obs_est_coef`` / ``obs_con_coef`` ``(m, E, 2)`` their partials (:func:`parameter_terms`;
        default 1: constant additive biases). A clock drift on a range has the partial
        ``t - t_s[0]``.
    x0
        ``(R, n)`` a-priori estimates.
    P0, C0, B, b0
        ``(n, n)`` a-priori covariance, ``(n, q)`` state-consider cross-covariance, ``(q, q)``
        consider covariance and ``(q,)`` consider a-priori values.
    q_value, q_form
        ``(n_sc,)`` process noise per spacecraft, in the units of ``q_form`` (``Q_FORM_*``).
    n_sub
        Fixed DOP853 steps per epoch interval.
    truth, true_params
        ``(n_sc, K+1, 6)`` true states (SI) and ``(R, p)`` true estimated parameters.
    divergence_sigma
        A residual beyond this many sigmas of its innovation flags the run diverged.
    err, sig, resid, nis, nees, status, fail_epoch
        Outputs (preallocated, written in place): ``err`` and ``sig`` ``(R, K+1, n)``
        estimate minus truth and ``sqrt(diag P)`` after each epoch's updates; ``resid`` and
        ``nis`` ``(R, K, m)`` pre-fit residuals and their normalised squares; ``nees``
        ``(R, K+1)`` over all estimated states; ``status`` ``(R,)`` int8 (``STATUS_*``);
        ``fail_epoch`` ``(R,)`` the epoch where a run failed (-1 if none). A failed run's
        outputs are NaN from that epoch on.
    n_threads
        Numba threads to split the runs for (default: ``numba.get_num_threads()``); results
        do not depend on it.

    Notes
    -----
    Any layout of the per-run arrays works (e.g. slices of larger arrays, as
    ``campaign.monte_carlo.run_campaign`` passes them); the work runs on ``numba`` threads.
    The kernels use numpy's error model: a division by zero (an estimate at a primary's
    centre, a link whose ends coincide) gives inf/NaN, which flags the run (integration failed
    or diverged) instead of raising.
    """
    est_idx, est_coef = parameter_terms(obs_est, obs_est_coef)
    con_idx, con_coef = parameter_terms(obs_con, obs_con_coef)
    _run_filter_kernel(
        model_id,
        params,
        length_m,
        time_s,
        t_s,
        y,
        sigma,
        obs_a,
        obs_b,
        obs_kind,
        est_idx,
        est_coef,
        con_idx,
        con_coef,
        x0,
        P0,
        C0,
        B,
        b0,
        q_value,
        q_form,
        n_sub,
        truth,
        true_params,
        divergence_sigma,
        err,
        sig,
        resid,
        nis,
        nees,
        status,
        fail_epoch,
        numba.get_num_threads() if n_threads is None else int(n_threads),
    )
