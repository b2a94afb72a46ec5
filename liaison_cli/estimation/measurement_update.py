"""One scalar measurement of the filter kernel (estimation/batch_filter.py): its predicted value
and sparse partials from the one measurement model (measurements/kernels.py), its consider
terms, and the Joseph-form consider update of a run's estimate and covariance; the kernel's
per-run path calls them for every run, the side-by-side path of estimation/group_update.py for
each run of a group before its lanes' update.
"""

from __future__ import annotations

import numba
import numpy as np

from liaison_cli.measurements import kernels as measurement_kernels

#: Observable kinds of the kernel: the codes of measurements/kernels.py, which
#: ``measurements.observables.ObservableSpec.code`` derives from the scenario.
OBS_RANGE = measurement_kernels.RANGE
OBS_RANGE_RATE = measurement_kernels.RANGE_RATE
OBS_RANGE_LIGHT_TIME = measurement_kernels.RANGE_LIGHT_TIME

#: Nonzero state partials of one measurement (range-rate), before its parameters.
H_DYN = 12
#: What :func:`measurement_update` did with a measurement: applied it, refused it (the run
#: diverged), or rejected it by residual editing (FilterModel.residual_edit_sigma).
UPDATE_DONE = 0
UPDATE_REFUSED = 1
UPDATE_EDITED = 2


# What a run calls every epoch is inline="always" (these, time_update, process_noise, the
# measurement kernels): a call binds each array argument with an atomic reference count on
# entry and exit (docs/design/numba.md, "Reference counts"). Same results, bit for bit.
@numba.njit(cache=True, inline="always")
def all_finite(x):
    """True if every element of the 1-D array ``x`` is finite."""
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@numba.njit(cache=True, error_model="numpy", inline="always")
def measurement_partial(x, a, b, kind, frame_rate_rad_s, est_idx, est_coef, dt_ref, hidx, hval):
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


@numba.njit(cache=True, inline="always")
def consider_terms(con_idx, con_coef, dt_ref, b0, cidx, cval):
    """The consider parameters' terms of one measurement (as :func:`measurement_partial`'s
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


@numba.njit(cache=True, inline="always")
def update_verdict(S, nu, limits):
    """What a scalar update does with the pre-fit residual ``nu`` of innovation variance ``S``
    (``limits = [divergence_sigma, edit_sigma]``): ``UPDATE_REFUSED`` when S is not a positive
    finite number or ``|nu| > divergence_sigma sqrt(S)``; ``UPDATE_EDITED`` when ``|nu| >
    edit_sigma sqrt(S)``; else ``UPDATE_DONE``. (The per-run update and the side-by-side one
    of estimation/group_update.py both ask it.)"""
    if not (S > 0.0) or not np.isfinite(S):
        return UPDATE_REFUSED
    if abs(nu) > limits[0] * np.sqrt(S):
        return UPDATE_REFUSED
    if abs(nu) > limits[1] * np.sqrt(S):
        return UPDATE_EDITED
    return UPDATE_DONE


# No fastmath={"contract"} here: with it, the kernel compiled fresh and the same kernel loaded
# from numba's cache contracted different products into FMAs, so a first run and every later
# run differed by ~1e-8 relative (tests/unit/estimation/test_kernel_determinism.py).
@numba.njit(cache=True, error_model="numpy", inline="always")
def measurement_update(x, P, C, B, nu, R, cidx, cval, nc, hidx, hval, nh, limits, u, Kg, hC):
    """Scalar Joseph-form consider update of ``x``, ``P``, ``C`` (in place) with the pre-fit
    residual ``nu``, the sparse partials ``H`` (``hidx, hval, nh``) and ``N`` (``cidx, cval,
    nc``; ``nc = 0``: nothing considered) and noise variance ``R``; ``u``, ``Kg`` (n,), ``hC``
    (q,) workspace. (Arrays, not tuples of them: unpacking a tuple costs reference counts on
    every call, measurably in this innermost call.)

    With ``u = P H^T + C N^T``, ``S = H P H^T + 2 H C N^T + N B N^T + R`` and ``K = u / S``, the
    Joseph form ``(I - K H) P (I - K H)^T - (I - K H) C N^T K^T - K N C^T (I - K H)^T +
    K (N B N^T + R) K^T`` expands to ``P - K u^T - u K^T + S K K^T`` (for any gain K: the
    form keeps its first-order insensitivity to gain errors); ``C <- (I - K H) C - K N B``.
    ``limits = [divergence_sigma, edit_sigma]`` (2,). Returns ``(S, code)``: ``UPDATE_DONE``;
    ``UPDATE_REFUSED``, nothing updated, when S is not a positive finite number or ``|nu| >
    divergence_sigma sqrt(S)``; ``UPDATE_EDITED``, nothing updated, when ``|nu| > edit_sigma
    sqrt(S)`` (residual editing: the measurement is rejected, the run goes on).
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
    code = update_verdict(S, nu, limits)
    if code != UPDATE_DONE:
        return S, code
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
    return S, UPDATE_DONE
