"""The fast filter kernel against a straightforward reference, and its propagator lanes.

``_run_filter_reference`` below is the first implementation of ``batch_filter.run_filter``
(one run per thread, one spacecraft at a time through ``integrate_fixed``, the dense Joseph
form of estimation/kalman.py, full matrix products). The fast kernel reorders the arithmetic
(SIMD lanes, grouped stage sums, upper triangles, sparse partials), so it agrees with the
reference to rounding, not bit for bit. (The reference takes the problem as 30 positional
arrays, as ``run_filter`` once did; ``_run_fast`` gives the same problem to today's typed
``run_filter(FilterModel, FilterProblem, FilterOutputs)``.) What "to rounding" means is set by
the filter itself: moving every a-priori estimate by one ulp changes the reference's own
outputs as much as the two kernels differ (on these two-hour arcs sigmas by 1e-10 to 2e-9
relative; over the 14-day paper arc by up to 3e-6, errors by 2 % of their sigmas: the filter
amplifies last-bit differences). Each equivalence test measures that floor and allows ten times it.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from liaison_cli.dynamics import lanes as lk
from liaison_cli.dynamics import propagate as prop
from liaison_cli.dynamics.crtbp import CRTBP_MODEL_ID
from liaison_cli.estimation import batch_filter as bf
from liaison_cli.estimation.parameters import parameter_terms
from liaison_cli.estimation.problem import FilterModel, FilterOutputs, FilterProblem
from liaison_cli.estimation.process_noise import (
    Q_FORM_CONTINUOUS,
    Q_FORM_PAPER,
    ProcessNoiseForm,
)
from liaison_cli.measurements.simulate import (
    Observable,
    ObservableSpec,
    run_seeds,
    simulate_measurements,
    true_observables,
)

SIGMA_RANGE_M = 2.98  # paper Table radioparam, PN ranging
SIGMA_RANGE_RATE_M_S = 1e-4

# ---------------------------------------------------------------------------------------------
# The reference kernel (the first implementation, kept verbatim apart from its name and its
# link ends' names, initiator / transponder, once obs_a / obs_b)
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _reference_cholesky_nees(P, e, L, z):
    """Return e^T P^-1 e by Cholesky (L, z workspace), or -1.0 if P is not positive definite."""
    n = P.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = P[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if not s > 0.0:
                    return -1.0
                L[i, i] = np.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    total = 0.0
    for i in range(n):
        s = e[i]
        for k in range(i):
            s -= L[i, k] * z[k]
        z[i] = s / L[i, i]
        total += z[i] * z[i]
    return total


@numba.njit(cache=True, parallel=True)
def _run_filter_reference(
    model_id,
    params,
    length_m,
    time_s,
    t_s,
    y,
    sigma,
    initiator,
    transponder,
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
):
    """The first ``run_filter``: same arguments and outputs (see batch_filter.run_filter)."""
    n_runs = y.shape[0]
    n_epochs = t_s.shape[0] - 1
    n_obs = y.shape[2]
    n = x0.shape[1]
    n_sc = truth.shape[0]
    n_dyn = 6 * n_sc
    q = B.shape[0]
    vel_unit = length_m / time_s
    scale = np.empty(6)
    scale[:3] = length_m
    scale[3:] = vel_unit
    for r in numba.prange(n_runs):
        x = x0[r].copy()
        P = P0.copy()
        C = C0.copy()
        Phi = np.empty((n_sc, 6, 6))
        M = np.empty((n, n))
        CM = np.empty((n, q))
        yy = np.empty(42)
        K = np.empty((16, 42))
        y_new = np.empty(42)
        work = np.empty(42)
        acc = np.empty(3)
        dadr = np.zeros((3, 3))
        dadv = np.zeros((3, 3))
        H = np.zeros(n)
        g = np.empty(n)
        cN = np.empty(n)
        Kg = np.empty(n)
        w = np.empty(n)
        d = np.empty(n)
        hC = np.empty(q)
        e = np.empty(n)
        L = np.zeros((n, n))
        z = np.empty(n)
        status[r] = bf.STATUS_OK
        fail_epoch[r] = -1
        for k in range(n_epochs + 1):
            if k > 0:
                t0 = t_s[k - 1] / time_s
                t1 = t_s[k] / time_s
                dt = t_s[k] - t_s[k - 1]
                for s in range(n_sc):
                    for i in range(6):
                        yy[i] = x[6 * s + i] / scale[i]
                    for i in range(36):
                        yy[6 + i] = 0.0
                    for i in range(6):
                        yy[6 + 7 * i] = 1.0
                    prop.integrate_fixed(
                        model_id, params, yy, t0, t1, n_sub, True, K, y_new, work, acc, dadr, dadv
                    )
                    for i in range(6):
                        x[6 * s + i] = yy[i] * scale[i]
                        for j in range(6):
                            Phi[s, i, j] = yy[6 + 6 * i + j] * scale[i] / scale[j]
                if not np.all(np.isfinite(x)):
                    status[r] = bf.STATUS_INTEGRATION_FAILED
                    fail_epoch[r] = k
                    break
                for i in range(n):
                    for j in range(n):
                        M[i, j] = P[i, j]
                    for j in range(q):
                        CM[i, j] = C[i, j]
                for s in range(n_sc):
                    o = 6 * s
                    for i in range(6):
                        for j in range(n):
                            v = 0.0
                            for m in range(6):
                                v += Phi[s, i, m] * P[o + m, j]
                            M[o + i, j] = v
                        for j in range(q):
                            v = 0.0
                            for m in range(6):
                                v += Phi[s, i, m] * C[o + m, j]
                            CM[o + i, j] = v
                for i in range(n):
                    for j in range(n):
                        P[i, j] = M[i, j]
                    for j in range(q):
                        C[i, j] = CM[i, j]
                for s in range(n_sc):
                    o = 6 * s
                    for i in range(n):
                        for j in range(6):
                            v = 0.0
                            for m in range(6):
                                v += M[i, o + m] * Phi[s, j, m]
                            P[i, o + j] = v
                for s in range(n_sc):
                    o = 6 * s
                    if q_form == Q_FORM_PAPER:
                        s2 = q_value[s] * q_value[s]
                        qpp, qpv, qvv = dt**4 * s2 / 3.0, dt**3 * s2 / 2.0, dt**2 * s2
                    else:
                        qpp, qpv, qvv = (
                            q_value[s] * dt**3 / 3.0,
                            q_value[s] * dt**2 / 2.0,
                            q_value[s] * dt,
                        )
                    for i in range(3):
                        P[o + i, o + i] += qpp
                        P[o + i, o + 3 + i] += qpv
                        P[o + 3 + i, o + i] += qpv
                        P[o + 3 + i, o + 3 + i] += qvv
                for jo in range(n_obs):
                    meas = y[r, k - 1, jo]
                    if not np.isfinite(meas):
                        resid[r, k - 1, jo] = np.nan
                        nis[r, k - 1, jo] = np.nan
                        continue
                    a = 6 * initiator[jo]
                    b = 6 * transponder[jo]
                    for i in range(n):
                        H[i] = 0.0
                    dr0 = x[a] - x[b]
                    dr1 = x[a + 1] - x[b + 1]
                    dr2 = x[a + 2] - x[b + 2]
                    rho = np.sqrt(dr0 * dr0 + dr1 * dr1 + dr2 * dr2)
                    u0, u1, u2 = dr0 / rho, dr1 / rho, dr2 / rho
                    if obs_kind[jo] == bf.OBS_RANGE:
                        h = rho
                        H[a], H[a + 1], H[a + 2] = u0, u1, u2
                        H[b], H[b + 1], H[b + 2] = -u0, -u1, -u2
                    else:
                        w0 = x[a + 3] - x[b + 3]
                        w1 = x[a + 4] - x[b + 4]
                        w2 = x[a + 5] - x[b + 5]
                        h = u0 * w0 + u1 * w1 + u2 * w2
                        p0, p1, p2 = (w0 - h * u0) / rho, (w1 - h * u1) / rho, (w2 - h * u2) / rho
                        H[a], H[a + 1], H[a + 2] = p0, p1, p2
                        H[b], H[b + 1], H[b + 2] = -p0, -p1, -p2
                        H[a + 3], H[a + 4], H[a + 5] = u0, u1, u2
                        H[b + 3], H[b + 4], H[b + 5] = -u0, -u1, -u2
                    ie = obs_est[jo]
                    if ie >= 0:
                        h += x[ie]
                        H[ie] = 1.0
                    ic = obs_con[jo]
                    nbn = 0.0
                    if ic >= 0:
                        h += b0[ic]
                        nbn = B[ic, ic]
                    R = sigma[k - 1, jo] * sigma[k - 1, jo]
                    nu = meas - h
                    hph = 0.0
                    hcn = 0.0
                    for i in range(n):
                        v = 0.0
                        for j in range(n):
                            v += P[i, j] * H[j]
                        g[i] = v
                        cN[i] = C[i, ic] if ic >= 0 else 0.0
                    for i in range(n):
                        hph += H[i] * g[i]
                        hcn += H[i] * cN[i]
                    S = hph + 2.0 * hcn + nbn + R
                    if not (S > 0.0) or not np.isfinite(S):
                        status[r] = bf.STATUS_DIVERGED
                        fail_epoch[r] = k
                        break
                    resid[r, k - 1, jo] = nu
                    nis[r, k - 1, jo] = nu * nu / S
                    if abs(nu) > divergence_sigma * np.sqrt(S):
                        status[r] = bf.STATUS_DIVERGED
                        fail_epoch[r] = k
                        break
                    for i in range(n):
                        Kg[i] = (g[i] + cN[i]) / S
                    for i in range(n):
                        for j in range(n):
                            M[i, j] = P[i, j] - Kg[i] * g[j]
                    for i in range(n):
                        v = 0.0
                        for j in range(n):
                            v += M[i, j] * H[j]
                        w[i] = v
                        d[i] = cN[i] - Kg[i] * hcn
                    for i in range(n):
                        for j in range(n):
                            P[i, j] = (
                                M[i, j]
                                - w[i] * Kg[j]
                                - d[i] * Kg[j]
                                - Kg[i] * d[j]
                                + (nbn + R) * Kg[i] * Kg[j]
                            )
                    for i in range(n):
                        for j in range(i):
                            v = 0.5 * (P[i, j] + P[j, i])
                            P[i, j] = v
                            P[j, i] = v
                    if q > 0:
                        for j in range(q):
                            v = 0.0
                            for i in range(n):
                                v += H[i] * C[i, j]
                            hC[j] = v
                        for i in range(n):
                            for j in range(q):
                                nb = B[ic, j] if ic >= 0 else 0.0
                                C[i, j] -= Kg[i] * (hC[j] + nb)
                    for i in range(n):
                        x[i] += Kg[i] * nu
                if status[r] != bf.STATUS_OK:
                    break
            for i in range(n_dyn):
                e[i] = x[i] - truth[i // 6, k, i % 6]
            for i in range(n_dyn, n):
                e[i] = x[i] - true_params[r, i - n_dyn]
            for i in range(n):
                err[r, k, i] = e[i]
                sig[r, k, i] = np.sqrt(P[i, i]) if P[i, i] >= 0.0 else np.nan
            nees[r, k] = _reference_cholesky_nees(P, e, L, z)
            if nees[r, k] < 0.0:
                status[r] = bf.STATUS_DIVERGED
                fail_epoch[r] = k
                break
        if status[r] != bf.STATUS_OK:
            start = fail_epoch[r]
            for kk in range(start, n_epochs + 1):
                for i in range(n):
                    err[r, kk, i] = np.nan
                    sig[r, kk, i] = np.nan
                nees[r, kk] = np.nan
                if kk >= 1:
                    for jo in range(n_obs):
                        resid[r, kk - 1, jo] = np.nan
                        nis[r, kk - 1, jo] = np.nan


# ---------------------------------------------------------------------------------------------
# Problems
# ---------------------------------------------------------------------------------------------

_OUTPUTS = ("err", "sig", "resid", "nis", "nees", "status", "fail")


def _problem(
    earth_moon,
    paper_states,
    *,
    runs=5,
    hours=2.0,
    mode="ekf",
    range_rate=False,
    gaps=False,
    q_form=Q_FORM_PAPER,
    q_value=0.0,
    n_sub=1,
    bias_m=0.0,
    seed=3,
):
    """Arguments of the reference kernel (a dict, in order) for a paper-like arc: truth without
    dynamics error, LUMIO-LPF range (and range-rate) every 60 s, a-priori estimates drawn from
    P0."""
    units = earth_moon.units
    t = np.arange(0.0, hours * 3600.0 + 1.0, 60.0)
    truth = prop.propagate(earth_moon, units.state_to_si(paper_states), t).states
    specs = [ObservableSpec(initiator=0, transponder=1, observable=Observable.RANGE)]
    sig_obs = [SIGMA_RANGE_M]
    if range_rate:
        specs.append(ObservableSpec(initiator=0, transponder=1, observable=Observable.RANGE_RATE))
        sig_obs.append(SIGMA_RANGE_RATE_M_S)
    m = len(specs)
    obs = true_observables(specs, truth[:, 1:])
    available = np.ones_like(obs, bool)
    if gaps:
        available[10:25, 0] = False  # a range gap
        available[::3, m - 1] = False  # the last observable every third epoch only
    bias = np.zeros(m)
    bias[0] = bias_m
    y = simulate_measurements(obs, np.array(sig_obs), bias, available, run_seeds(seed, runs))
    sd = np.array([1e3] * 3 + [1e-2] * 3 + [1e3] * 3 + [1e-2] * 3)
    rng = np.random.default_rng(seed)
    x0 = truth[:, 0].reshape(-1) + rng.normal(size=(runs, 12)) * sd
    P0 = np.diag(sd**2)
    obs_est, obs_con = np.full(m, -1), np.full(m, -1)
    C0, B, b0 = np.zeros((12, 0)), np.zeros((0, 0)), np.zeros(0)
    true_params = np.zeros((runs, 0))
    if mode == "estimated":
        x0 = np.concatenate([x0, np.zeros((runs, 1))], axis=1)
        P0 = np.diag(np.concatenate([sd**2, [10.0**2]]))
        obs_est[0] = 12
        true_params = np.full((runs, 1), bias_m)
        C0 = np.zeros((13, 0))  # (n, q)
    elif mode == "considered":
        C0, B, b0 = np.zeros((12, 1)), np.array([[10.0**2]]), np.array([0.5])
        obs_con[0] = 0
    n = x0.shape[1]
    K = t.size - 1
    return {
        "model_id": earth_moon.model_id,
        "params": earth_moon.kernel_params,
        "length_m": units.length_m,
        "time_s": units.time_s,
        "t_s": t,
        "y": y,
        "sigma": np.tile(sig_obs, (K, 1)),
        "initiator": np.zeros(m, np.int64),
        "transponder": np.ones(m, np.int64),
        "obs_kind": np.array([bf.OBS_RANGE, bf.OBS_RANGE_RATE][:m], np.int64),
        "obs_est": obs_est,
        "obs_con": obs_con,
        "x0": x0,
        "P0": P0,
        "C0": C0,
        "B": B,
        "b0": b0,
        "q_value": np.full(2, q_value),
        "q_form": q_form,
        "n_sub": n_sub,
        "truth": truth,
        "true_params": true_params,
        "divergence_sigma": 1e3,
        "err": np.full((runs, K + 1, n), -7.0),
        "sig": np.full((runs, K + 1, n), -7.0),
        "resid": np.full((runs, K, m), -7.0),
        "nis": np.full((runs, K, m), -7.0),
        "nees": np.full((runs, K + 1), -7.0),
        "status": np.full(runs, 9, np.int8),
        "fail": np.full(runs, -9, np.int64),
    }


def _fresh_outputs(problem):
    out = dict(problem)
    for k in _OUTPUTS:
        out[k] = problem[k].copy()
    return out


def _run(kernel, problem, *extra):
    out = _fresh_outputs(problem)
    kernel(*out.values(), *extra)
    return out


_FORMS = {form.kernel_code: form for form in ProcessNoiseForm}


def _typed(p):
    """The reference's arguments ``p`` as run_filter's FilterModel, FilterProblem and
    FilterOutputs (the same arrays: outputs written into ``p``'s)."""
    model = FilterModel(
        model_id=p["model_id"],
        kernel_params=p["params"],
        length_unit_m=p["length_m"],
        time_unit_s=p["time_s"],
        frame_rate_rad_s=1.0 / p["time_s"],
        substeps=p["n_sub"],
        process_noise_form=_FORMS[p["q_form"]],
        process_noise=p["q_value"],
        residual_limit_sigma=p["divergence_sigma"],
    )
    est_idx, est_coef = parameter_terms(p["obs_est"])
    con_idx, con_coef = parameter_terms(p["obs_con"])
    problem = FilterProblem(
        t_s=p["t_s"],
        measurements=p["y"],
        measurement_sigma=p["sigma"],
        initiator=p["initiator"],
        transponder=p["transponder"],
        observable_kind=p["obs_kind"],
        estimated_index=est_idx,
        estimated_coef=est_coef,
        considered_index=con_idx,
        considered_coef=con_coef,
        x0=p["x0"],
        P0=p["P0"],
        C0=p["C0"],
        B=p["B"],
        b0=p["b0"],
        truth=p["truth"],
        true_parameters=p["true_params"],
    )
    outputs = FilterOutputs(
        errors=p["err"],
        sigmas=p["sig"],
        residuals=p["resid"],
        nis=p["nis"],
        nees=p["nees"],
        status=p["status"],
        fail_epoch=p["fail"],
    )
    return model, problem, outputs


def _call_fast(p, n_threads=None):
    """run_filter on the reference's arguments ``p``, in place."""
    bf.run_filter(*_typed(p), n_threads=n_threads)


def _run_fast(problem, n_threads=None):
    """The fast kernel's outputs on ``problem`` (fresh output arrays)."""
    out = _fresh_outputs(problem)
    _call_fast(out, n_threads)
    return out


def _differences(a, b):
    """Largest differences of outputs ``a`` from ``b``: sigmas relative, errors and residuals in
    units of their sigmas, NEES and NIS absolute (over the entries finite in ``b``)."""
    sigma = np.broadcast_to(b["sigma"][None], b["resid"].shape)

    def worst(x):
        return float(np.max(x)) if x.size else 0.0

    ok, okr = np.isfinite(b["err"]), np.isfinite(b["resid"])
    return {
        "sig": worst(np.abs(a["sig"] - b["sig"])[ok] / b["sig"][ok]),
        "err": worst(np.abs(a["err"] - b["err"])[ok] / b["sig"][ok]),
        "nees": worst(np.abs(a["nees"] - b["nees"])[np.isfinite(b["nees"])]),
        "nis": worst(np.abs(a["nis"] - b["nis"])[okr]),
        "resid": worst(np.abs(a["resid"] - b["resid"])[okr] / sigma[okr]),
    }


#: Below these the differences are rounding whatever the floor (an all-NaN or one-epoch case).
_ABS = {"sig": 1e-10, "err": 1e-7, "nees": 1e-5, "nis": 1e-6, "resid": 1e-6}
#: Caps whatever the floor: the brief's "agree to ~1e-9", on these two-hour arcs.
_CAP = {"sig": 1e-8, "err": 1e-5, "nees": 1e-3, "nis": 1e-4, "resid": 1e-4}


def _check_equivalent(problem):
    """Run the reference, the reference with every a-priori estimate one ulp away (the
    rounding floor) and the fast kernel: identical statuses, failure epochs and NaN patterns,
    differences within ten times the floor (plus ``_ABS``) and within ``_CAP``. Returns the
    fast kernel's and the reference's outputs."""
    ref = _run(_run_filter_reference, problem)
    moved = dict(problem)
    moved["x0"] = np.nextafter(problem["x0"], np.inf)
    floor = _differences(_run(_run_filter_reference, moved), ref)
    fast = _run_fast(problem)
    np.testing.assert_array_equal(fast["status"], ref["status"])
    np.testing.assert_array_equal(fast["fail"], ref["fail"])
    for k in ("err", "sig", "resid", "nis", "nees"):
        np.testing.assert_array_equal(np.isnan(fast[k]), np.isnan(ref[k]), err_msg=k)
    diff = _differences(fast, ref)
    for k, v in diff.items():
        assert v <= 10.0 * floor[k] + _ABS[k], (k, v, floor[k])
        assert v <= _CAP[k], (k, v)
    return fast, ref


# ---------------------------------------------------------------------------------------------
# The filter kernel
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "case",
    [
        {"mode": "ekf"},
        {"mode": "ekf", "q_value": 1e-9, "n_sub": 3},
        {"mode": "estimated", "bias_m": 10.0, "range_rate": True, "gaps": True, "q_value": 1e-9},
        {
            "mode": "considered",
            "bias_m": 5.0,
            "range_rate": True,
            "q_form": Q_FORM_CONTINUOUS,
            "q_value": 1e-12,
        },
    ],
    ids=["ekf", "ekf-noise-substeps", "estimated-rangerate-gaps", "considered-continuous"],
)
def test_fast_kernel_agrees_with_reference(earth_moon, paper_states, case):
    """Two hours from the a-priori epoch (LPF at periselene), five runs (groups of 3 and 2 on
    two threads): every output agrees with the reference to rounding, statuses identical.
    (Measured: within three times the floor; sigmas 1e-10 to 5e-9 relative, the larger with
    the 0.1 mm/s range-rate, whose information amplifies last-bit differences most.)"""
    _, ref = _check_equivalent(_problem(earth_moon, paper_states, **case))
    assert np.all(ref["status"] == bf.STATUS_OK)


def test_failures_agree_with_reference(earth_moon, paper_states):
    """Per-run failures inside one group: an integration failure at the first epoch (a run
    whose a-priori LPF estimate is not finite), a divergence mid-arc (one corrupted
    measurement), and healthy runs around them that carry on unaffected."""
    problem = _problem(earth_moon, paper_states, runs=7)
    problem["x0"][1, 6] = np.nan
    problem["y"][4, 40, 0] += 1e7
    fast, ref = _check_equivalent(problem)
    expected = [bf.STATUS_OK] * 7
    expected[1] = bf.STATUS_INTEGRATION_FAILED
    expected[4] = bf.STATUS_DIVERGED
    np.testing.assert_array_equal(ref["status"], expected)
    np.testing.assert_array_equal(ref["fail"], [-1, 1, -1, -1, 41, -1, -1])
    assert np.isnan(fast["err"][4, 41:]).all() and np.isfinite(fast["err"][4, :41]).all()


def test_non_positive_definite_prior_fails_every_run_at_epoch_zero(earth_moon, paper_states):
    problem = _problem(earth_moon, paper_states, runs=3, hours=0.5)
    problem["P0"] = problem["P0"].copy()
    problem["P0"][4, 4] = -1.0
    fast, ref = _check_equivalent(problem)
    assert np.all(ref["status"] == bf.STATUS_DIVERGED) and np.all(ref["fail"] == 0)
    assert np.isnan(fast["err"]).all() and np.isnan(fast["resid"]).all()


def test_grouping_and_layout_do_not_change_results(earth_moon, paper_states):
    """Bit-identical outputs whatever the thread count (hence grouping), whether runs come one
    call at a time, and for non-contiguous inputs and outputs (slices of larger arrays)."""
    problem = _problem(earth_moon, paper_states, runs=9, hours=1.0, mode="estimated", bias_m=3.0)
    base = _run_fast(problem, n_threads=2)
    for n_threads in (1, 3, 8):
        other = _run_fast(problem, n_threads)
        for k in _OUTPUTS:
            np.testing.assert_array_equal(other[k], base[k], err_msg=f"{k}, {n_threads} threads")
    one_by_one = _fresh_outputs(problem)
    for r in range(9):
        args = dict(one_by_one)
        for k in ("y", "x0", "true_params", *_OUTPUTS):
            args[k] = one_by_one[k][r : r + 1]
        _call_fast(args)
    for k in _OUTPUTS:
        np.testing.assert_array_equal(one_by_one[k], base[k], err_msg=k)
    strided = dict(problem)
    wide = {}
    for k in ("y", "x0", "true_params", *_OUTPUTS):
        wide[k] = np.repeat(problem[k], 2, axis=0)  # runs at even rows: non-contiguous views
        strided[k] = wide[k][::2]
    assert not strided["y"].flags.c_contiguous
    _call_fast(strided)
    for k in _OUTPUTS:
        np.testing.assert_array_equal(wide[k][::2], base[k], err_msg=k)


# ---------------------------------------------------------------------------------------------
# The propagator lanes
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _one_step_scalar(model_id, params, states, h, n_steps, with_stm):
    """integrate_fixed from each of ``states`` (m, 6) over ``h``, STM from the identity."""
    n = 42 if with_stm else 6
    out = np.empty((states.shape[0], n))
    K = np.empty((13, n))
    y_new = np.empty(n)
    work = np.empty(n)
    acc = np.empty(3)
    dadr = np.zeros((3, 3))
    dadv = np.zeros((3, 3))
    for b in range(states.shape[0]):
        y = np.zeros(n)
        y[:6] = states[b]
        if with_stm:
            for i in range(6):
                y[6 + 7 * i] = 1.0
        prop.integrate_fixed(
            model_id, params, y, 0.0, h, n_steps, with_stm, K, y_new, work, acc, dadr, dadv
        )
        out[b] = y
    return out


@numba.njit(cache=True)
def _one_step_lanes(model_id, params, states, h, n_steps, with_stm):
    """integrate_fixed_lanes over ``h`` from each of ``states`` (m, 6), LANES at a time."""
    L = lk.LANES
    n = 42 if with_stm else 6
    m = states.shape[0]
    out = np.empty((m, n))
    y = np.empty(n * L)
    K = np.empty((13, n * L))
    S = np.zeros(lk.LANE_SCRATCH_SIZE)
    lane_params = np.empty((L, params.shape[0]))
    for lane in range(L):
        lane_params[lane] = params
    for b0 in range(0, m, L):
        for lane in range(L):
            src = min(b0 + lane, m - 1)
            for i in range(n):
                y[i * L + lane] = 0.0
            for i in range(6):
                y[i * L + lane] = states[src, i]
            if with_stm:
                for i in range(6):
                    y[(6 + 7 * i) * L + lane] = 1.0
        lk.integrate_fixed_lanes(model_id, lane_params, y, 0.0, h, n_steps, with_stm, False, K, S)
        for lane in range(min(L, m - b0)):
            for i in range(n):
                out[b0 + lane, i] = y[i * L + lane]
    return out


@pytest.fixture(scope="module")
def orbit_states(earth_moon, paper_states):
    """Both paper orbits every 10 minutes over 12 hours (LPF: one revolution from periselene)."""
    t = np.arange(0.0, 12 * 3600.0 + 1.0, 600.0) / earth_moon.units.time_s
    states = prop.propagate_nd(earth_moon, paper_states, t).states
    return states.reshape(-1, 6)


@pytest.mark.parametrize("with_stm", [True, False])
@pytest.mark.parametrize("n_steps", [1, 3])
def test_lanes_propagator_agrees_with_integrate_fixed(earth_moon, orbit_states, with_stm, n_steps):
    """One 60 s interval from states all along both orbits: the lanes kernel's state and STM
    agree with integrate_fixed to rounding (measured: states 7e-15 relative, STMs 5e-13 of
    their largest entry, ~20 at the LPF periselene in nondimensional units; the DOP853
    weights' cancellations amplify the regrouped stage sums' last bits)."""
    h = 60.0 / earth_moon.units.time_s
    params = earth_moon.kernel_params
    ref = _one_step_scalar(earth_moon.model_id, params, orbit_states, h, n_steps, with_stm)
    got = _one_step_lanes(earth_moon.model_id, params, orbit_states, h, n_steps, with_stm)
    scale = np.abs(orbit_states).max(axis=1, keepdims=True)
    assert np.all(np.abs(got[:, :6] - ref[:, :6]) <= 5e-14 * scale)
    if with_stm:
        stm, stm_ref = got[:, 6:], ref[:, 6:]
        assert np.all(np.abs(stm - stm_ref) <= 3e-12 * np.abs(stm_ref).max(axis=1, keepdims=True))


def test_lanes_fallback_evaluates_like_the_crtbp_lanes_kernel(earth_moon, orbit_states):
    """The lane-by-lane fallback (any model, through model_acceleration) and the vectorised
    CRTBP kernel give the same derivatives (states and STMs)."""
    L = lk.LANES
    rng = np.random.default_rng(5)
    S_fast = np.zeros(lk.LANE_SCRATCH_SIZE)
    for i in range(6):
        S_fast[i * L : (i + 1) * L] = orbit_states[rng.choice(len(orbit_states), L), i]
    S_fast[6 * L : 42 * L] = rng.standard_normal(36 * L)
    S_slow = S_fast.copy()
    params = np.tile(earth_moon.kernel_params, (L, 1))  # (LANES, p)
    S_fast[lk._LANE_MU : lk._LANE_MU + L] = params[:, 0]  # as _lanes_stage stages it
    lk._crtbp_derivatives_lanes(S_fast, True)
    lk._derivatives_lanes_one_by_one(CRTBP_MODEL_ID, 0.0, S_slow, params, True)
    out = slice(lk._LANE_OUT, lk._LANE_OUT + 42 * L)
    np.testing.assert_allclose(S_fast[out], S_slow[out], rtol=1e-13, atol=1e-12)


@numba.njit(cache=True)
def _lanes_step_with_params(model_id, lane_params, states, h, n_steps):
    """One integrate_fixed_lanes call from ``states`` (LANES, 6), STMs from the identity, lane
    ``l`` with ``lane_params[l]``; returns (LANES, 42)."""
    L = lk.LANES
    y = np.zeros(42 * L)
    for lane in range(L):
        for i in range(6):
            y[i * L + lane] = states[lane, i]
            y[(6 + 7 * i) * L + lane] = 1.0
    K = np.empty((13, 42 * L))
    S = np.zeros(lk.LANE_SCRATCH_SIZE)
    lk.integrate_fixed_lanes(model_id, lane_params, y, 0.0, h, n_steps, True, False, K, S)
    out = np.empty((L, 42))
    for lane in range(L):
        for i in range(42):
            out[lane, i] = y[i * L + lane]
    return out


def test_lanes_carry_their_own_parameters(earth_moon, orbit_states):
    """A batch whose lanes carry different mass ratios equals, lane by lane and bit for bit,
    the batch where every lane carries that lane's mass ratio, and, to rounding, a separate
    propagation with each mass ratio (integrate_fixed of a CrtbpSystem of that mu)."""
    L = lk.LANES
    mus = earth_moon.mass_ratio * (1.0 + 0.05 * np.arange(L))  # 0.0122 .. 0.0164
    states = orbit_states[:: max(1, len(orbit_states) // L)][:L]
    h, n_steps = 3600.0 / earth_moon.units.time_s, 2
    mixed = _lanes_step_with_params(CRTBP_MODEL_ID, mus[:, None].copy(), states, h, n_steps)
    for lane, mu in enumerate(mus):
        same = _lanes_step_with_params(CRTBP_MODEL_ID, np.full((L, 1), mu), states, h, n_steps)
        np.testing.assert_array_equal(mixed[lane], same[lane], err_msg=f"lane {lane}")
        alone = _one_step_scalar(
            CRTBP_MODEL_ID, np.array([mu]), states[lane : lane + 1], h, n_steps, True
        )[0]
        # tolerances of test_lanes_propagator_agrees_with_integrate_fixed
        assert np.all(np.abs(mixed[lane, :6] - alone[:6]) <= 5e-14 * np.abs(states[lane]).max())
        assert np.all(np.abs(mixed[lane, 6:] - alone[6:]) <= 3e-12 * np.abs(alone[6:]).max())
    # the mass ratios matter: neighbouring lanes' values differ by far more than rounding
    other = _lanes_step_with_params(CRTBP_MODEL_ID, np.full((L, 1), mus[0]), states, h, n_steps)
    assert np.abs(other[1:, :6] - mixed[1:, :6]).max() > 1e-6


def test_filter_kernel_takes_one_parameter_row_per_spacecraft(earth_moon, paper_states):
    """kernel_params (n_sc, p) reaches each spacecraft's trajectories: with the truth's mu in
    both rows the outputs are bit for bit those of the shared (p,) row; with another mu for
    spacecraft 1 only, its estimate moves (the filter's model no longer matches the truth)."""
    problem = _problem(earth_moon, paper_states, runs=3, hours=1.0)
    base = _run_fast(problem, n_threads=1)
    rows = dict(problem)
    rows["params"] = np.tile(earth_moon.kernel_params, (2, 1))
    same = _run_fast(rows, n_threads=1)
    for k in _OUTPUTS:
        np.testing.assert_array_equal(same[k], base[k], err_msg=k)
    wrong = dict(problem)
    wrong["params"] = np.array([[earth_moon.mass_ratio], [1.01 * earth_moon.mass_ratio]])
    moved = _run_fast(wrong, n_threads=1)
    assert not np.array_equal(moved["err"][:, -1, 6:12], base["err"][:, -1, 6:12])
