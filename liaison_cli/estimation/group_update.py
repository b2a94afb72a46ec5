"""The time and measurement updates of a full group of the filter kernel with its runs side by
side: the covariance algebra of ``batch_filter._update_runs`` for the paper's shape (two
spacecraft, 12 states, no estimated or considered parameter, no Cr), run SIMD across the
group's ``GROUP_LANES`` runs.

The per-run path (``block_time_update``, ``add_process_noise``, ``measurement_update``) runs
scalar: numba runs LLVM's loop vectoriser but not its SLP vectoriser, so only a loop can become
SIMD, and the loops of a 12 x 12 product are either too short (fully unrolled first, then
scalar) or not innermost. Here the group's covariances live in one flat workspace ``W`` for
the whole arc (copied out after every update; the STMs copied in every epoch), entry ``c`` of
run (lane) ``l`` at ``c * GROUP_LANES + l``, and every product
is written as a loop over the lanes whose body is a fully unrolled row of six or twelve terms
at constant offsets: the lane loop is then innermost, too long a body to unroll, free of
aliasing (one array, constant offsets), and LLVM vectorises it, four runs per 256-bit vector.
(A lane loop with a one-term body, as the first try had it, is unrolled and stays scalar;
docs/design/numba.md, "The covariance algebra side by side".)

Every lane does the arithmetic of the per-run path in the same order, so the results are the
same bit for bit (tests/unit/estimation/test_group_update.py; the kernel's outputs of the
paper's scenarios); a lane whose measurement is missing, edited or refused keeps its
covariance by a select, not by a zero gain. The kernel takes this path for a group of exactly
``GROUP_LANES`` runs of the shape above (:func:`side_by_side_shape`) and the per-run path for
anything else, so a campaign's results do not depend on its chunk size.
"""

from __future__ import annotations

import numba
import numpy as np

from liaison_cli.estimation.measurement_update import (
    UPDATE_EDITED,
    UPDATE_REFUSED,
    all_finite,
    measurement_partial,
    update_verdict,
)
from liaison_cli.estimation.status import STATUS_DIVERGED, STATUS_INTEGRATION_FAILED, STATUS_OK

#: Runs side by side (the filter kernel's ``RUN_LANES``).
GROUP_LANES = 4
_L = GROUP_LANES
_N = 12  # two spacecraft, no parameter
# Workspace entries (each GROUP_LANES wide, lane innermost):
_P = 0  # covariance (i, j) at _P + 12 i + j
_F = _P + _N * _N  # STM of spacecraft s (i, m) at _F + 36 s + 6 i + m
_T = _F + 72  # the block product Phi_s P[s, s2] (i, j) at _T + 6 i + j
_H = _T + 36  # measurement partials, in the order of hidx (k < nh <= 12)
_U = _H + _N  # u = P H^T
_K = _U + _N  # gain
_S = _K + _N  # innovation variance
_G = _S + 1  # 1.0: the lane's measurement is applied; 0.0: the lane keeps its covariance
_NU = _G + 1  # pre-fit residual
#: Length of the workspace ``W`` of :func:`update_group`.
GROUP_WORK_SIZE = (_NU + 1) * _L


@numba.njit(cache=True, inline="always")
def side_by_side_shape(n, n_sc, q, with_cr, est_idx, con_idx):
    """True if the filter problem has the shape the side-by-side path serves: 12 states of two
    spacecraft, no consider parameter, no Cr, and no parameter term in any measurement
    (``est_idx``, ``con_idx`` (m, e) of FilterProblem, all negative)."""
    if n != _N or n_sc != 2 or q != 0 or with_cr:
        return False
    for jo in range(est_idx.shape[0]):
        for e in range(est_idx.shape[1]):
            if est_idx[jo, e] >= 0:
                return False
        for e in range(con_idx.shape[1]):
            if con_idx[jo, e] >= 0:
                return False
    return True


_LANES = {"cache": True, "error_model": "numpy", "inline": "always"}


@numba.njit(**_LANES)
def _block_product(W, s, s2):
    """``T = Phi_s P[s block, s2 block]`` for every lane (``block_time_update``'s first product)."""
    o = 6 * s
    o2 = 6 * s2
    for i in range(6):
        f = _F + 36 * s + 6 * i
        for lane in range(_L):
            f0 = W[(f + 0) * _L + lane]
            f1 = W[(f + 1) * _L + lane]
            f2 = W[(f + 2) * _L + lane]
            f3 = W[(f + 3) * _L + lane]
            f4 = W[(f + 4) * _L + lane]
            f5 = W[(f + 5) * _L + lane]
            for j in range(6):
                c = o2 + j
                W[(_T + 6 * i + j) * _L + lane] = (
                    f0 * W[(_P + _N * o + c) * _L + lane]
                    + f1 * W[(_P + _N * (o + 1) + c) * _L + lane]
                    + f2 * W[(_P + _N * (o + 2) + c) * _L + lane]
                    + f3 * W[(_P + _N * (o + 3) + c) * _L + lane]
                    + f4 * W[(_P + _N * (o + 4) + c) * _L + lane]
                    + f5 * W[(_P + _N * (o + 5) + c) * _L + lane]
                )


@numba.njit(**_LANES)
def _block_store(W, s, s2):
    """``P[s block, s2 block] = T Phi_s2^T`` for every lane (its upper triangle only where
    ``s2 == s``: ``block_time_update``'s second product; the lower one is mirrored after)."""
    o = 6 * s
    o2 = 6 * s2
    for i in range(6):
        for lane in range(_L):
            t0 = W[(_T + 6 * i + 0) * _L + lane]
            t1 = W[(_T + 6 * i + 1) * _L + lane]
            t2 = W[(_T + 6 * i + 2) * _L + lane]
            t3 = W[(_T + 6 * i + 3) * _L + lane]
            t4 = W[(_T + 6 * i + 4) * _L + lane]
            t5 = W[(_T + 6 * i + 5) * _L + lane]
            for j in range(6):
                g = _F + 36 * s2 + 6 * j
                v = (
                    t0 * W[(g + 0) * _L + lane]
                    + t1 * W[(g + 1) * _L + lane]
                    + t2 * W[(g + 2) * _L + lane]
                    + t3 * W[(g + 3) * _L + lane]
                    + t4 * W[(g + 4) * _L + lane]
                    + t5 * W[(g + 5) * _L + lane]
                )
                at = (_P + _N * (o + i) + o2 + j) * _L + lane
                W[at] = v if (s2 != s or j >= i) else W[at]


@numba.njit(**_LANES)
def _mirror_upper(W):
    """``P[j, i] = P[i, j]`` for ``j > i``, every lane."""
    for i in range(_N):
        for j in range(i + 1, _N):
            for lane in range(_L):
                W[(_P + _N * j + i) * _L + lane] = W[(_P + _N * i + j) * _L + lane]


@numba.njit(**_LANES)
def _time_update(W, Qs):
    """``P <- Phi P Phi^T + Q`` for every lane: ``block_time_update`` (blocks (0, 0), (0, 1),
    (1, 1), each read before any is written) and ``add_process_noise``, in their order."""
    _block_product(W, 0, 0)
    _block_store(W, 0, 0)
    _block_product(W, 0, 1)
    _block_store(W, 0, 1)
    _block_product(W, 1, 1)
    _block_store(W, 1, 1)
    _mirror_upper(W)
    for s in range(2):
        qpp, qpv, qvv = Qs[s, 0], Qs[s, 1], Qs[s, 2]
        if qpp == 0.0 and qpv == 0.0 and qvv == 0.0:
            continue
        o = 6 * s
        for i in range(3):
            for lane in range(_L):
                W[(_P + _N * (o + i) + o + i) * _L + lane] += qpp
                W[(_P + _N * (o + i) + o + 3 + i) * _L + lane] += qpv
                W[(_P + _N * (o + 3 + i) + o + i) * _L + lane] += qpv
                W[(_P + _N * (o + 3 + i) + o + 3 + i) * _L + lane] += qvv


@numba.njit(**_LANES)
def _innovation(W, hidx, nh, R):
    """``u = P H^T``, ``S = H P H^T + R`` for every lane (``measurement_update``'s sums, in its
    order; the consider terms it adds are zero here). ``u``'s twelve sums advance one partial at
    a time, a loop over the lanes with the twelve products as its body, so that no sum waits on
    another's loads (2.1x faster than twelve sums one after the other; still scalar code: LLVM
    unrolls the four lanes; ``c`` is clamped to the state's indices, which they are)."""
    for i in range(_N):
        for lane in range(_L):
            W[(_U + i) * _L + lane] = 0.0
    for k in range(nh):
        c = min(max(hidx[k], 0), _N - 1)
        for lane in range(_L):
            hk = W[(_H + k) * _L + lane]
            W[(_U + 0) * _L + lane] += W[(_P + _N * 0 + c) * _L + lane] * hk
            W[(_U + 1) * _L + lane] += W[(_P + _N * 1 + c) * _L + lane] * hk
            W[(_U + 2) * _L + lane] += W[(_P + _N * 2 + c) * _L + lane] * hk
            W[(_U + 3) * _L + lane] += W[(_P + _N * 3 + c) * _L + lane] * hk
            W[(_U + 4) * _L + lane] += W[(_P + _N * 4 + c) * _L + lane] * hk
            W[(_U + 5) * _L + lane] += W[(_P + _N * 5 + c) * _L + lane] * hk
            W[(_U + 6) * _L + lane] += W[(_P + _N * 6 + c) * _L + lane] * hk
            W[(_U + 7) * _L + lane] += W[(_P + _N * 7 + c) * _L + lane] * hk
            W[(_U + 8) * _L + lane] += W[(_P + _N * 8 + c) * _L + lane] * hk
            W[(_U + 9) * _L + lane] += W[(_P + _N * 9 + c) * _L + lane] * hk
            W[(_U + 10) * _L + lane] += W[(_P + _N * 10 + c) * _L + lane] * hk
            W[(_U + 11) * _L + lane] += W[(_P + _N * 11 + c) * _L + lane] * hk
    for lane in range(_L):
        hph = 0.0
        for k in range(nh):
            hph += W[(_H + k) * _L + lane] * W[(_U + hidx[k]) * _L + lane]
        W[_S * _L + lane] = hph + 2.0 * 0.0 + 0.0 + R


@numba.njit(**_LANES)
def _joseph(W):
    """``P <- P - K u^T - u K^T + S K K^T`` (``measurement_update``'s Joseph form, upper
    triangle, then mirrored) for every lane whose ``_G`` entry is 1.0; the others keep P."""
    for lane in range(_L):
        S = W[_S * _L + lane]
        for i in range(_N):
            W[(_K + i) * _L + lane] = W[(_U + i) * _L + lane] / S
    for i in range(_N):
        for lane in range(_L):
            ki = W[(_K + i) * _L + lane]
            ui = W[(_U + i) * _L + lane]
            ski = W[_S * _L + lane] * ki
            on = W[_G * _L + lane] != 0.0
            for j in range(_N):
                at = (_P + _N * i + j) * _L + lane
                old = W[at]
                v = (
                    old
                    - ki * W[(_U + j) * _L + lane]
                    - ui * W[(_K + j) * _L + lane]
                    + ski * W[(_K + j) * _L + lane]
                )
                W[at] = v if (on and j >= i) else old
    _mirror_upper(W)


@numba.njit(cache=True, error_model="numpy")
def update_group(group, Qs, data, r0, k, links, dt_ref, frame_rate_rad_s, limits, hw, W, failed):
    """``batch_filter._update_runs`` for a full group of the side-by-side shape (module doc):
    the same arguments but ``hw = (hidx, hval)``, ``W`` (``GROUP_WORK_SIZE``,) the lanes'
    workspace and ``failed`` (GROUP_LANES,) int64, out: ``RunStatus.OK``, or the status a run
    failed with at this epoch (``INTEGRATION_FAILED``, ``DIVERGED``; its active flag in
    ``group[4]`` is left for the caller's ``_fail_run``).

    ``W`` holds the group's covariances from one epoch to the next (:func:`pack_covariances`
    once, at the start); they are copied out to ``group[1]`` after the update, every epoch, for
    the errors' sigmas and a failed run's checks, so the two agree at every epoch for every
    run still active."""
    xs, Ps, Phi, active = group[0], group[1], group[3], group[4]
    y, sigma, resid, nis = data[0], data[1], data[2], data[3]
    initiator, transponder, kind = links[0], links[1], links[2]
    est_idx, est_coef = links[3], links[4]
    hidx, hval = hw[0], hw[1]
    for rr in range(_L):
        failed[rr] = STATUS_OK
        if active[rr] and not all_finite(xs[rr]):
            failed[rr] = STATUS_INTEGRATION_FAILED
    for rr in range(_L):
        for s in range(2):
            for i in range(6):
                for m in range(6):
                    W[(_F + 36 * s + 6 * i + m) * _L + rr] = Phi[rr, s, i, m]
    _time_update(W, Qs)
    for jo in range(y.shape[2]):
        nh = 0
        R = sigma[k - 1, jo] * sigma[k - 1, jo]
        # the observable's link ends and parameter rows once, not per lane
        a, b, kind_jo = 6 * initiator[jo], 6 * transponder[jo], kind[jo]
        est_idx_jo, est_coef_jo = est_idx[jo], est_coef[jo]
        for rr in range(_L):
            W[_G * _L + rr] = 0.0
            if not active[rr] or failed[rr] != STATUS_OK:
                continue
            r = r0 + rr
            meas = y[r, k - 1, jo]
            if not np.isfinite(meas):
                resid[r, k - 1, jo] = np.nan
                nis[r, k - 1, jo] = np.nan
                continue
            h, nh = measurement_partial(
                xs[rr], a, b, kind_jo, frame_rate_rad_s, est_idx_jo, est_coef_jo, dt_ref, hidx, hval
            )
            for i in range(nh):
                W[(_H + i) * _L + rr] = hval[i]
            W[_NU * _L + rr] = meas - h
            W[_G * _L + rr] = 1.0
        if nh == 0:  # no run has this measurement
            continue
        _innovation(W, hidx, nh, R)
        for rr in range(_L):
            if W[_G * _L + rr] == 0.0:
                continue
            r = r0 + rr
            S = W[_S * _L + rr]
            nu = W[_NU * _L + rr]
            code = update_verdict(S, nu, limits)
            if code == UPDATE_REFUSED:
                failed[rr] = STATUS_DIVERGED
                W[_G * _L + rr] = 0.0
                continue
            resid[r, k - 1, jo] = nu
            if code == UPDATE_EDITED:
                nis[r, k - 1, jo] = np.nan
                W[_G * _L + rr] = 0.0
            else:
                nis[r, k - 1, jo] = nu * nu / S
        _joseph(W)
        for rr in range(_L):
            if W[_G * _L + rr] != 0.0:
                nu = W[_NU * _L + rr]
                for i in range(_N):
                    xs[rr, i] += W[(_K + i) * _L + rr] * nu
    for rr in range(_L):
        if active[rr] and failed[rr] != STATUS_INTEGRATION_FAILED:
            for i in range(_N):
                for j in range(_N):
                    Ps[rr, i, j] = W[(_P + _N * i + j) * _L + rr]


@numba.njit(cache=True, error_model="numpy")
def pack_covariances(Ps, W):
    """Copy the group's covariances ``Ps`` (GROUP_LANES, 12, 12) into ``W`` (the start of a
    group: :func:`update_group` then keeps them there)."""
    for rr in range(_L):
        for i in range(_N):
            for j in range(_N):
                W[(_P + _N * i + j) * _L + rr] = Ps[rr, i, j]
