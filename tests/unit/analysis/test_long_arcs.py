"""Long arcs: step transitions without inverting cumulative STMs, and Gramian metrics that
report a numerical rank instead of raising (docs/design/long-arcs.md).

References: central differences of the propagated flow (no variational equations), the
cumulative STM of one adaptive propagation (an independent integration), the former quotient
``Phi_k Phi_{k-1}^-1`` where it is well conditioned, and matrices whose singular values are
known by construction.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from paper_values import LPF_STATE_ROT_ND, LUMIO_STATE_ROT_ND

from liaison_cli.analysis.arc import (
    linearise_along_truth,
    step_transitions_along,
)
from liaison_cli.analysis.crlb import posterior_crlb
from liaison_cli.analysis.observability import (
    Normalisation,
    local_observability,
    metrics_from_matrix,
    observability_matrix,
    observability_metrics,
    transitions_from,
)
from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.propagate import propagate, propagate_nd
from liaison_cli.measurements.simulate import Observable, ObservableSpec

RANGE = ObservableSpec(initiator=1, transponder=0, observable=Observable.RANGE)
DAY = 86400.0


def _arc(system, states_si, t_s):
    K = t_s.size - 1
    return linearise_along_truth(
        system,
        states_si,
        t_s,
        spacecraft=("LUMIO", "LPF"),
        observable_names=("LUMIO-LPF.range",),
        specs=[RANGE],
        sigma=np.full((K, 1), 3.0),
        available=np.ones((K, 1), dtype=bool),
        prior_sigma=np.tile([1e3] * 3 + [1e-2] * 3, 2),
    )


def _quotient(units, stms_si):
    """The former step transitions ``Phi_k Phi_{k-1}^-1`` (inverse in CRTBP units), and the
    condition number of each ``Phi_{k-1}``."""
    nd = units.stm_from_si(stms_si)
    prev, curr = nd[:, :-1], nd[:, 1:]
    step = np.swapaxes(
        np.linalg.solve(np.swapaxes(prev, -1, -2), np.swapaxes(curr, -1, -2)), -1, -2
    )
    return step, np.linalg.cond(prev)


@cache
def _paper_propagation(days: float, dt_s: float):
    system = CrtbpSystem.earth_moon()
    x0 = system.units.state_to_si(np.stack([LUMIO_STATE_ROT_ND, LPF_STATE_ROT_ND]))
    t = np.arange(0.0, days * DAY + 1.0, dt_s)
    return system, x0, t, propagate(system, x0, t, with_stm=True)


def test_step_transitions_match_central_differences_of_the_flow():
    """Each ``Phi(t_k, t_{k-1})`` (1 h steps over 2 days, LUMIO and LPF through two of LPF's
    periselene passes) against central differences of the propagated state over the same
    interval: perturb each CRTBP component by +-1e-7 (38 m, 0.1 mm/s), truncation O(h^2)
    and rounding O(eps / h) both near 1e-9 of the unit; ``Phi - I`` is 1e-3 to 10."""
    system, _, t, prop = _paper_propagation(2.0, 3600.0)
    units = system.units
    steps = units.stm_from_si(step_transitions_along(system, prop.states, t))
    h = 1e-7
    start = units.state_from_si(prop.states[:, :-1])  # (2, K, 6) nondimensional
    dx = np.concatenate([np.eye(6), -np.eye(6)]) * h  # (12, 6)
    perturbed = start[:, :, None, :] + dx  # (2, K, 12, 6)
    dt = units.time_from_si(3600.0)
    end = propagate_nd(system, perturbed, np.array([0.0, dt])).states[..., 1, :]
    fd = np.swapaxes((end[:, :, :6] - end[:, :, 6:]) / (2 * h), -1, -2)  # columns: d/dx_c
    np.testing.assert_allclose(steps, fd, rtol=0, atol=2e-7 * np.abs(steps).max())
    off_identity = np.abs(steps - np.eye(6)).max(axis=(-1, -2))
    assert off_identity.min() > 1e-3  # the test resolves the dynamics, not just the identity


def test_step_transitions_agree_with_the_quotient_where_it_is_well_conditioned():
    """On the paper's 14-day arc at 60 s the former ``Phi_k Phi_{k-1}^-1`` loses
    ``cond(Phi_{k-1})`` of its digits (up to 2e12 for LPF); where ``cond < 1e6`` the two agree
    to 1e-9 of the step's largest entry (solve's forward error ~ cond eps ~ 1e-10)."""
    system, _, t, prop = _paper_propagation(14.0, 60.0)
    units = system.units
    new = units.stm_from_si(step_transitions_along(system, prop.states, t))
    old, cond = _quotient(units, prop.stms)
    rel = np.abs(new - old).max(axis=(-1, -2)) / np.abs(new).max(axis=(-1, -2))
    well = cond < 1e6
    assert well[0].all() and well[1].sum() > 100  # all of LUMIO, LPF's first hours
    assert rel[well].max() < 1e-9
    assert cond[1].max() > 1e12  # where the quotient was left with ~1e-4 of its digits


def test_chained_steps_reproduce_the_cumulative_stm():
    """The product of the propagated steps against the one adaptive propagation's
    ``Phi(t_k, t_0)`` (two independent integrations), 14 days at 60 s: both forward, so the
    product keeps the relative accuracy the quotient cannot (1.8e-12 LUMIO, 7e-10 LPF)."""
    system, x0, t, prop = _paper_propagation(14.0, 60.0)
    arc = _arc(system, x0, t)
    chain = transitions_from(arc, 0)
    units = system.units
    a, b = units.stm_from_si(chain), units.stm_from_si(prop.stms)
    rel = np.linalg.norm(a - b, axis=(-1, -2)) / np.linalg.norm(b, axis=(-1, -2))
    assert rel[0].max() < 1e-10 and rel[1].max() < 1e-8


def test_backward_and_forward_transitions_from_an_epoch_are_inverses():
    """``Phi(t_k, t_i) Phi(t_i, t_k) = I``: from epoch i, backward products of the steps'
    pseudo-inverses against the forward products from epoch k (25 h, 1 h steps). Rounding
    bound of a product with an inverse: ``c eps cond(F) max|F|`` per entry, c = 100."""
    system, x0, t, _ = _paper_propagation(2.0, 3600.0)
    arc = _arc(system, x0, t)
    i, k = 30, 5
    nd = system.units.stm_from_si
    backward = nd(transitions_from(arc, i)[:, k])  # Phi(t_k, t_i)
    forward = nd(transitions_from(arc, k)[:, i])  # Phi(t_i, t_k)
    product = np.einsum("sab,sbc->sac", backward, forward)
    for s in range(2):
        bound = 100 * np.finfo(float).eps * np.linalg.cond(forward[s]) * np.abs(forward[s]).max()
        assert np.abs(product[s] - np.eye(6)).max() < bound


def test_rank_tolerance_and_reason_on_matrices_of_known_spectrum():
    """``O = U diag(s) V^T`` with chosen singular values: full rank gives the usual metrics;
    one singular value below ``max(rows, n) eps s_max`` gives rank n-1, an infinite condition
    number and the reason; no rows and non-finite rows never raise."""
    rng = np.random.default_rng(4)
    n, rows = 4, 50
    U, _ = np.linalg.qr(rng.standard_normal((rows, n)))
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    names = ("a", "b", "c", "d")
    kw = {"normalisation": Normalisation.SI}
    full = metrics_from_matrix(U @ np.diag([1.0, 1e-2, 1e-4, 1e-6]) @ V.T, names, **kw)
    assert full.rank == 4 and full.reason == ""
    assert full.condition_number == pytest.approx(1e12, rel=1e-6)  # N's: (1 / 1e-6)^2
    assert full.rank_tolerance == pytest.approx((rows * np.finfo(float).eps) ** 2)
    tol_o = rows * np.finfo(float).eps  # relative, on O's singular values: 1.1e-14
    singular = metrics_from_matrix(U @ np.diag([1.0, 1e-2, 1e-4, tol_o / 10]) @ V.T, names, **kw)
    assert singular.rank == 3
    assert singular.condition_number == np.inf and singular.unobservability_index == np.inf
    assert "rank 3 of 4" in singular.reason
    empty = metrics_from_matrix(np.zeros((0, n)), names, **kw)
    assert (empty.rank, empty.condition_number, empty.reason) == (0, np.inf, "no measurement")
    bad = metrics_from_matrix(np.full((rows, n), np.nan), names, **kw)
    assert np.isnan(bad.condition_number) and "non-finite" in bad.reason
    assert bad.ranking == names


@cache
def _year_arc():
    """The paper's initial states over 365 days at 1 h: LUMIO leaves its halo after ~26 days
    (docs/design/long-arcs.md) and its STM grows to 3e9 (CRTBP units)."""
    system, x0, t, prop = _paper_propagation(365.0, 3600.0)
    return system, prop, _arc(system, x0, t)


def test_a_year_long_arc_gives_steps_the_quotient_cannot():
    """At the end of the year the propagated steps still match central differences of the
    flow (as in the 2-day test), while the quotient is wrong by tens of percent."""
    system, prop, arc = _year_arc()
    units = system.units
    new = units.stm_from_si(arc.steps[:, -24:])
    old, _ = _quotient(units, prop.stms[:, -25:])
    h = 1e-7
    start = units.state_from_si(prop.states[:, -25:-1])
    dx = np.concatenate([np.eye(6), -np.eye(6)]) * h
    end = propagate_nd(
        system, start[:, :, None, :] + dx, np.array([0.0, units.time_from_si(3600.0)])
    ).states[..., 1, :]
    fd = np.swapaxes((end[:, :, :6] - end[:, :, 6:]) / (2 * h), -1, -2)
    for s in range(2):
        assert np.abs(new[s] - fd[s]).max() < 2e-7 * np.abs(new[s]).max()
    # LUMIO, escaped: the quotient misses its step by tens of percent
    assert np.abs(old[0] - fd[0]).max() > 0.1 * np.abs(new[0]).max()


def test_gramian_local_windows_and_crlb_of_a_year_degrade_without_raising():
    """The whole-year Gramian's condition number, 5e22 in CRTBP units, is past what a formed
    ``N`` could hold (1 / eps = 4.5e15) but within what O's SVD resolves for 8,760 rows
    (rank 12: O's smallest singular value is 1e-11 of its largest, above 8760 eps); the
    windows and the bound are computed, and every window's rank is reported."""
    _, _, arc = _year_arc()
    metrics = observability_metrics(arc, Normalisation.NONDIMENSIONAL)
    s = metrics.singular_values
    assert metrics.n_measurements == arc.t_s.size - 1 == 8760
    assert metrics.rank == np.sum(s > metrics.rank_tolerance * s[0]) == 12
    assert metrics.condition_number == pytest.approx(s[0] / s[-1]) and s[0] / s[-1] > 1e22
    local = local_observability(arc, window_s=DAY, step_s=10 * DAY)
    assert local.rank.shape == local.condition_number.shape == (37,)
    full = local.rank == 12
    assert full[0] and np.all(np.isfinite(local.condition_number[full]))
    assert np.all(local.condition_number[~full] == np.inf)
    P0 = np.diag(np.tile([1e6] * 3 + [1e-4] * 3, 2))
    bound = posterior_crlb(arc, initial_covariance=P0)
    assert np.all(np.isfinite(bound.sigmas))
    assert bound.sigmas[-1, 0] < bound.sigmas[0, 0]  # measured all year: LUMIO x is learnt


def test_local_window_equals_the_rows_referred_to_its_start_by_chained_steps():
    """A window's singular values from the block R factors equal those of the stacked rows
    ``H_k Phi(t_k, t_i)`` (observability_matrix with reference_index), 2 days at 10 min."""
    system, x0, _, _ = _paper_propagation(2.0, 600.0)
    t = np.arange(0.0, 2 * DAY + 1.0, 600.0)
    arc = _arc(system, x0, t)
    local = local_observability(arc, window_s=DAY, step_s=6 * 3600.0)
    for w, start in enumerate(local.t_start_s):
        i = int(np.searchsorted(t, start))
        inside = np.flatnonzero((t[1:] > start) & (t[1:] <= start + DAY + 1e-9))
        O = observability_matrix(arc, epochs=inside, reference_index=i)
        s = np.linalg.svd(O, compute_uv=False) ** 2
        np.testing.assert_allclose(local.singular_values[w], s, rtol=1e-7)
        assert local.n_measurements[w] == inside.size


def _adaptive_steps(monkeypatch, system, states, t):
    """The step transitions from the adaptive propagator alone (the lanes' path refused)."""
    from liaison_cli.analysis import arc as arc_module

    with monkeypatch.context() as m:
        m.setattr(arc_module, "_converged_fixed_steps", lambda *args: None)
        return step_transitions_along(system, states, t)


@pytest.mark.parametrize(("days", "dt_s"), [(14.0, 60.0), (2.0, 3600.0)])
def test_lanes_step_transitions_equal_the_adaptive_propagators(monkeypatch, days, dt_s):
    """The step transitions from the lanes integrator's fixed steps (1, 2, 4, 8 per interval
    until two counts agree, else adaptive) against the adaptive propagator's alone at the same
    tolerance (1e-13), the paper's arc at 60 s (every interval agrees by 2 steps) and at 1 h
    (LPF's periselene passes do not within 8: those intervals go adaptive): the same matrices
    to 1e-12 of their norm (an independent integration of each interval)."""
    from liaison_cli.analysis import arc as arc_module

    system, _, t, prop = _paper_propagation(days, dt_s)
    units = system.units
    lanes = units.stm_from_si(step_transitions_along(system, prop.states, t))
    adaptive = units.stm_from_si(_adaptive_steps(monkeypatch, system, prop.states, t))
    rel = np.linalg.norm(lanes - adaptive, axis=(-1, -2)) / np.linalg.norm(adaptive, axis=(-1, -2))
    assert rel.max() < 1e-12
    assert np.abs(adaptive - np.eye(6)).max() > 1e-3  # not the identity
    starts = prop.states[:, :-1].reshape(-1, 6)
    _, pending = arc_module._converged_fixed_steps(system, starts, dt_s, 1e-13)
    if dt_s == 60.0:
        assert pending.size == 0  # the fixed steps, not the fallback, made every one
    else:
        assert 0 < pending.size < starts.shape[0]  # some of each


def test_fixed_steps_that_do_not_agree_leave_the_interval_to_the_adaptive_propagator(monkeypatch):
    """A 5-day interval (LPF: ~10 orbits) does not converge within 8 fixed steps: the
    transitions are then the adaptive propagator's, bit for bit; a state at the Earth's centre
    (the CRTBP's singularity) gives NaN fixed-step STMs and is left pending, beside a state
    that converges; a fleet's parameter rows are refused by the lanes' entry point."""
    from liaison_cli.analysis import arc as arc_module
    from liaison_cli.dynamics.lanes import fixed_step_transitions
    from liaison_cli.errors import InputError

    system, x0, _, _ = _paper_propagation(2.0, 3600.0)
    t = np.array([0.0, 5 * DAY])
    states = propagate(system, x0, t).states
    _, pending = arc_module._converged_fixed_steps(system, states[:, 0], 5 * DAY, 1e-13)
    np.testing.assert_array_equal(pending, [0, 1])
    np.testing.assert_array_equal(
        step_transitions_along(system, states, t), _adaptive_steps(monkeypatch, system, states, t)
    )
    mu = float(system.kernel_params[0])
    at_earth = np.array([[-mu, 0.0, 0.0, 0.0, 0.0, 0.0]])
    stm = fixed_step_transitions(system.model_id, system.kernel_params, at_earth, 1e-3, 1)
    assert np.isnan(stm).all()
    both = system.units.state_to_si(np.concatenate([at_earth, LUMIO_STATE_ROT_ND[None, :]]))
    _, pending = arc_module._converged_fixed_steps(system, both, 60.0, 1e-13)
    np.testing.assert_array_equal(pending, [0])
    with pytest.raises(InputError, match="one kernel_params row"):
        fixed_step_transitions(system.model_id, np.ones((2, 1)), at_earth, 1e-3, 1)
