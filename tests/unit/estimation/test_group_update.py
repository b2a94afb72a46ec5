"""The side-by-side group update (estimation/group_update.py) against the kernel's per-run path
(``batch_filter._update_runs``), bit for bit: the same time update, process noise and Joseph
measurement updates, missing, edited and refused measurements, and failed runs alike.

Reference: ``_update_runs`` itself (the per-run path, tested against the first kernel in
test_batch_filter_speed_equivalence.py); the side-by-side path reorders no arithmetic, so every
output must be ``np.array_equal`` to it, not merely close.
"""

from __future__ import annotations

import numpy as np
import pytest

from liaison_cli.estimation import batch_filter as bf
from liaison_cli.estimation import group_update as gu
from liaison_cli.estimation.status import RunStatus

N_LANES = gu.GROUP_LANES
R0 = 2  # the group's first run in the campaign's arrays
K = 3  # the epoch updated
SIGMA_RANGE_M = 2.98  # paper Table radioparam, PN ranging
SIGMA_RANGE_RATE_M_S = 1e-4


def _case(seed: int):
    """A group of four runs of the paper's shape (two spacecraft, 12 states) one epoch into a
    campaign: estimates near an Earth-Moon geometry, positive definite covariances, STMs near
    the identity, a range (LUMIO -> Pathfinder) and a range-rate (the other way round)."""
    rng = np.random.default_rng(seed)
    n_runs = R0 + N_LANES + 1
    base = np.array(
        [4.4e8, 1.0e7, 2.0e7, 10.0, 50.0, -20.0, 3.8e8, 1.0e6, -2.0e6, 300.0, -900.0, 50.0]
    )
    xs = base + rng.normal(size=(N_LANES, 12)) * np.r_[[1e3] * 3, [0.1] * 3, [1e3] * 3, [0.1] * 3]
    A = rng.normal(size=(N_LANES, 12, 12)) * np.r_[[1e2] * 3, [1e-2] * 3, [1e2] * 3, [1e-2] * 3]
    Ps = A @ A.transpose(0, 2, 1) + np.diag(np.r_[[1e4] * 3, [1e-4] * 3, [1e4] * 3, [1e-4] * 3])
    Phi = np.eye(6) + 0.01 * rng.normal(size=(N_LANES, 2, 6, 6))
    Phi[..., :3, 3:] = 60.0 * np.eye(3) + rng.normal(size=(N_LANES, 2, 3, 3))
    d = xs[:, 6:9] - xs[:, 0:3]
    rho = np.linalg.norm(d, axis=1)
    rate = np.einsum("ri,ri->r", d, xs[:, 9:12] - xs[:, 3:6]) / rho
    y = np.full((n_runs, 5, 2), np.nan)
    y[R0 : R0 + N_LANES, K - 1, 0] = rho + SIGMA_RANGE_M * rng.normal(size=N_LANES)
    y[R0 : R0 + N_LANES, K - 1, 1] = rate + SIGMA_RANGE_RATE_M_S * rng.normal(size=N_LANES)
    sigma = np.empty((5, 2))
    sigma[:, 0] = SIGMA_RANGE_M
    sigma[:, 1] = SIGMA_RANGE_RATE_M_S
    links = (
        np.array([0, 1]),  # initiators
        np.array([1, 0]),  # transponders
        np.array([bf.OBS_RANGE, bf.OBS_RANGE_RATE]),
        np.full((2, 1), -1),
        np.zeros((2, 1, 2)),
        np.full((2, 1), -1),
        np.zeros((2, 1, 2)),
        np.full(2, -1),
        np.full(2, -1),
    )
    Qs = np.array([[1e-2, 1e-4, 1e-6], [2e-2, 0.0, 3e-6]])
    return {"xs": xs, "Ps": Ps, "Phi": Phi, "y": y, "sigma": sigma, "links": links, "Qs": Qs}


def _run(path, case, active, limits):
    """One epoch's update of the group by ``path`` (per run or side by side) on copies of
    ``case``; returns every array either writes."""
    n_runs = case["y"].shape[0]
    xs, Ps = case["xs"].copy(), case["Ps"].copy()
    act = np.array(active, dtype=np.bool_)
    group = (xs, Ps, np.empty((N_LANES, 12, 0)), case["Phi"].copy(), act, np.zeros((N_LANES, 2, 6)))
    resid = np.full((n_runs, 5, 2), -7.0)  # anything not written stays -7
    nis = np.full((n_runs, 5, 2), -7.0)
    data = (case["y"], case["sigma"], resid, nis)
    status = np.zeros(n_runs, dtype=np.int64)
    fail_epoch = np.full(n_runs, -1, dtype=np.int64)
    book = (status, fail_epoch)
    work = (
        np.empty(bf.H_DYN + 1, dtype=np.int64),
        np.empty(bf.H_DYN + 1),
        np.empty(1, dtype=np.int64),
        np.empty(1),
        np.empty(12),
        np.empty(12),
        np.empty(0),
        np.empty((6, 6)),
        np.empty(6),
    )
    lim = np.array(limits, dtype=np.float64)
    lanes = (np.zeros(gu.GROUP_WORK_SIZE), np.empty(N_LANES, dtype=np.int64))
    by_lanes = path == "side by side"
    if by_lanes:
        gu.pack_covariances(Ps, lanes[0])  # the kernel does so at the start of a group
    n_failed = bf._update_runs(
        group, case["Qs"], np.empty((0, 0)), np.empty(0), data, R0, K, case["links"], 180.0,
        0.0, lim, work, book, False, lanes, by_lanes,
    )  # fmt: skip
    return {"xs": xs, "Ps": Ps, "active": act, "resid": resid, "nis": nis, "status": status,
            "fail_epoch": fail_epoch, "n_failed": np.array(n_failed)}  # fmt: skip


def _assert_same(case, active, limits):
    a = _run("per run", case, active, limits)
    b = _run("side by side", case, active, limits)
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name
    return a


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_run_updated_is_bit_identical(seed):
    out = _assert_same(_case(seed), [True] * N_LANES, [1e6, 1e6])
    assert int(out["n_failed"]) == 0
    assert np.all(np.isfinite(out["nis"][R0 : R0 + N_LANES, K - 1]))
    # the update did something: the covariance shrank along the measured directions
    assert np.all(
        np.trace(out["Ps"], axis1=1, axis2=2) != np.trace(_case(seed)["Ps"], axis1=1, axis2=2)
    )


def test_missing_edited_refused_and_failed_runs_are_bit_identical():
    case = _case(3)
    case["y"][R0 + 1, K - 1, 0] = np.nan  # run 1: no range this epoch, a range-rate
    case["y"][R0 + 2, K - 1, 0] += 2e6  # run 2: the range edited out (~90 sigma of S)
    case["y"][R0 + 3, K - 1, 1] += 1e6  # run 3: the range-rate refused (beyond 1e4 sigma)
    out = _assert_same(case, [True] * N_LANES, [1e4, 5.0])
    assert np.isnan(out["nis"][R0 + 2, K - 1, 0]) and np.isfinite(out["resid"][R0 + 2, K - 1, 0])
    assert out["status"][R0 + 3] == int(RunStatus.DIVERGED) and int(out["n_failed"]) == 1
    case["xs"][0, 4] = np.nan  # run 0's propagation failed
    out = _assert_same(case, [True, False, True, True], [1e4, 5.0])  # run 1 stopped before
    assert out["status"][R0] == int(RunStatus.INTEGRATION_FAILED)
    assert out["resid"][R0 + 1, K - 1, 0] == -7.0  # a stopped run is not touched


def test_the_shape_test_takes_only_the_papers_shape():
    none = np.full((1, 1), -1)
    some = np.array([[0]])
    assert gu.side_by_side_shape(12, 2, 0, False, none, none)
    assert not gu.side_by_side_shape(13, 2, 0, False, none, none)  # an estimated bias
    assert not gu.side_by_side_shape(12, 2, 1, False, none, none)  # a considered one
    assert not gu.side_by_side_shape(12, 2, 0, True, none, none)  # a Cr
    assert not gu.side_by_side_shape(12, 2, 0, False, some, none)
    assert not gu.side_by_side_shape(18, 3, 0, False, none, none)
