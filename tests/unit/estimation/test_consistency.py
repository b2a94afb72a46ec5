"""The filter kernel's NEES: the form with compile-time sizes (``make_nees_fixed``; the kernel's
shapes through ``nees_group``) against the run-time-sized ``nees_lanes`` bit for bit (the same
arithmetic in the same order, only the indexing differs), both against an independent solve in
numpy (``e @ solve(P, e)``), and the kernel's NEES step taking either form by the group's
shape."""

from __future__ import annotations

import numpy as np
import pytest

from liaison_cli.estimation import batch_filter as bf
from liaison_cli.estimation import consistency as cs


def _covariances(rng: np.random.Generator, lanes: int, n: int) -> np.ndarray:
    """``lanes`` random SPD (n, n) matrices with SI-like scales: position-like entries of km^2,
    velocity-like ones of (mm/s)^2 (a well-conditioned core ``A A^T + n I`` scaled by ``D``)."""
    A = rng.standard_normal((lanes, n, n))
    core = A @ np.swapaxes(A, 1, 2) + n * np.eye(n)
    scale = np.where(np.arange(n) % 6 < 3, 1e3, 1e-3)
    return core * scale[:, None] * scale[None, :]


def _errors(rng: np.random.Generator, P: np.ndarray) -> np.ndarray:
    """Errors drawn from each ``P``: their NEES are chi-square-like numbers of order n."""
    return np.einsum("lij,lj->li", np.linalg.cholesky(P), rng.standard_normal(P.shape[:2]))


def _nees_generic(P: np.ndarray, e: np.ndarray) -> np.ndarray:
    nl, n = P.shape[0], P.shape[1]
    out = np.full(nl, np.nan)
    cs.nees_lanes(P, e, np.empty((n, n, nl)), np.empty((n, nl)), np.empty((n, nl)), out)
    return out


def _nees_fixed(P: np.ndarray, e: np.ndarray) -> np.ndarray:
    nl, n = P.shape[0], P.shape[1]
    out = np.full(nl, np.nan)
    cs.make_nees_fixed(n, nl)(P, e, np.full(cs.nees_fixed_work_size(n, nl), np.nan), out)
    return out


def _numpy_nees(P: np.ndarray, e: np.ndarray) -> np.ndarray:
    return np.array([e[lane] @ np.linalg.solve(P[lane], e[lane]) for lane in range(P.shape[0])])


def _nees_group(P: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, bool]:
    """``nees_group``'s NEES and whether it took a compiled-size form (wrote its flat
    workspace, left ``nees_lanes``' untouched)."""
    nl, n = P.shape[0], P.shape[1]
    L, d, z = np.full((n, n, nl), np.nan), np.full((n, nl), np.nan), np.full((n, nl), np.nan)
    flat = np.full(cs.nees_fixed_work_size(n, nl), np.nan)
    out = np.full(nl, np.nan)
    cs.nees_group(P, e, L, d, z, flat, out)
    fixed = not np.isnan(flat).all()
    assert fixed == np.isnan(L).all()
    return out, fixed


@pytest.mark.parametrize("n", cs.FIXED_NEES_STATES)
@pytest.mark.parametrize("seed", range(4))
def test_kernel_shapes_nees_is_the_run_time_sized_one_bit_for_bit_and_numpys(seed, n):
    """A full group (4 lanes) of 12 or 13 states takes its compiled-size form, which equals
    ``nees_lanes`` exactly and the numpy solve to 1e-12 relative; a lane whose P is not
    positive definite is -1.0 in both (seeds 1, 3: lane ``seed``), the other lanes
    unaffected."""
    rng = np.random.default_rng(seed)
    P = _covariances(rng, cs.FIXED_NEES_LANES, n)
    e = _errors(rng, P)
    bad = seed if seed % 2 else -1
    if bad >= 0:
        P[bad, 7, 7] = -P[bad, 7, 7]
    grouped, took_fixed = _nees_group(P, e)
    assert took_fixed
    generic = _nees_generic(P, e)
    assert np.array_equal(grouped, generic)
    assert np.array_equal(_nees_fixed(P, e), generic)
    good = [lane for lane in range(P.shape[0]) if lane != bad]
    np.testing.assert_allclose(grouped[good], _numpy_nees(P[good], e[good]), rtol=1e-12, atol=0)
    if bad >= 0:
        assert grouped[bad] == -1.0


@pytest.mark.parametrize(("n", "lanes"), [(12, 3), (12, 1), (14, 4), (6, 4)])
def test_other_groups_take_the_run_time_sized_nees(n, lanes):
    """Smaller groups and other state dimensions: ``nees_lanes``, numpy's NEES to 1e-12."""
    rng = np.random.default_rng(10 * n + lanes)
    P = _covariances(rng, lanes, n)
    e = _errors(rng, P)
    grouped, took_fixed = _nees_group(P, e)
    assert not took_fixed
    np.testing.assert_allclose(grouped, _numpy_nees(P, e), rtol=1e-12, atol=0.0)


@pytest.mark.parametrize(("n", "lanes"), [(6, 1), (13, 2), (14, 3), (18, 4)])
def test_any_fixed_shape_is_the_run_time_sized_nees_bit_for_bit(n, lanes):
    """The factory for other sizes (estimated biases or Cr: 13, 14; three spacecraft: 18) and
    fewer lanes: the same bits as ``nees_lanes``, and numpy's NEES to 1e-12."""
    rng = np.random.default_rng(100 * n + lanes)
    P = _covariances(rng, lanes, n)
    e = _errors(rng, P)
    fixed = _nees_fixed(P, e)
    assert np.array_equal(fixed, _nees_generic(P, e))
    np.testing.assert_allclose(fixed, _numpy_nees(P, e), rtol=1e-12, atol=0.0)


def _record(Ps, es, active):
    """The kernel's NEES step (``batch_filter._record_nees``) on one group at epoch 0."""
    nr, n = es.shape
    nees = np.full((nr, 1), np.nan)
    status = np.zeros(nr, dtype=np.int8)
    fail_epoch = np.full(nr, -1, dtype=np.int64)
    lanes = (
        np.empty((n, n, nr)),
        np.empty((n, nr)),
        np.empty((n, nr)),
        np.empty(nr),
        np.empty(cs.nees_fixed_work_size(n, nr)),
    )
    failed = bf._record_nees(Ps, es, active, 0, 0, nees, status, fail_epoch, lanes)
    return nees[:, 0], status, failed


@pytest.mark.parametrize("nr", [4, 3, 1])
def test_the_kernel_step_gives_numpys_nees_for_full_and_smaller_groups(nr):
    """A full group of 12 states (a compiled-size form) and smaller ones (``nees_lanes``):
    the active runs' NEES is numpy's; an inactive run's lane, garbage (NaN) as a failed run's
    covariance is, neither changes the others nor is written; a lost covariance (a negative
    variance) fails its run with -1.0."""
    rng = np.random.default_rng(nr)
    n = cs.FIXED_NEES_STATES[0]
    Ps = _covariances(rng, nr, n)
    es = _errors(rng, Ps)
    active = np.ones(nr, dtype=np.bool_)
    expected = _numpy_nees(Ps, es)
    nees, status, failed = _record(Ps, es, active)
    np.testing.assert_allclose(nees, expected, rtol=1e-12, atol=0.0)
    assert failed == 0 and np.all(status == bf.STATUS_OK)
    if nr > 1:
        garbage = Ps.copy()
        garbage[0] = np.nan
        active[0] = False
        nees_rest, _, failed = _record(garbage, es, active)
        assert failed == 0 and np.isnan(nees_rest[0])
        assert np.array_equal(nees_rest[1:], nees[1:])
        lost = Ps.copy()
        lost[nr - 1, 3, 3] = -1.0
        active[:] = True
        nees_lost, status, failed = _record(lost, es, active)
        assert failed == 1 and status[nr - 1] == bf.STATUS_DIVERGED and nees_lost[nr - 1] == -1.0
        assert np.array_equal(nees_lost[: nr - 1], nees[: nr - 1])


def test_the_kernel_groups_are_the_fixed_forms_lanes():
    """The fixed form serves full groups only if a full group is ``FIXED_NEES_LANES`` runs."""
    assert bf.RUN_LANES == cs.FIXED_NEES_LANES
