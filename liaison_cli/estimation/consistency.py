"""Filter consistency: the normalised estimation error squared (NEES) of the filter kernel,
by Cholesky, several covariances at once (docs/design/long-arcs.md on an indefinite P), and the
test of a lost covariance.

Two forms of the same arithmetic: :func:`nees_lanes` for any state dimension and number of
covariances, and :func:`make_nees_fixed`, a function with the state dimension and the lane
count compile-time constants, about 1.45x as fast (1.6x called directly), which the filter
kernel uses for its full groups of the paper's shapes (:func:`nees_group`;
docs/design/numba.md). Both subtract the same
terms in the same order: the results are bit for bit the same.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy")
def nees_lanes(P, e, L, d, z, out):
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
def covariance_broken(P):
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


@numba.njit(cache=True)
def nees_fixed_work_size(n_states, n_lanes):
    """Length of the flat workspace of :func:`make_nees_fixed`'s function: the factors (n n),
    the reciprocal diagonals and the forward substitutions (n each) and an accumulator (1), a
    ``n_lanes`` copy of each."""
    return (n_states * n_states + 2 * n_states + 1) * n_lanes


def make_nees_fixed(n_states: int, n_lanes: int):
    """Return an njit ``nees(P, e, work, out)``: :func:`nees_lanes` for exactly ``n_lanes``
    covariances ``P`` (n_lanes, n, n) and errors ``e`` (n_lanes, n) of dimension ``n =
    n_states``, with ``work`` a flat ``(nees_fixed_work_size(n, n_lanes),)`` workspace and
    ``out`` (>= n_lanes,).

    The sizes are compile-time constants (numba freezes a closure's variables; its cache keys a
    closure by their values, so each specialisation has its own entry) and the workspace is one
    flat array, lane innermost (``L[i, k]`` of lane ``l`` at ``(i n + k) n_lanes + l``): every
    index is a constant offset, and the lane loops compile without the run-time index
    arithmetic and negative-index wraparound that :func:`nees_lanes` pays on every element.
    Each lane subtracts the same terms in the same order as in :func:`nees_lanes`, so the
    results are bit for bit the same (tests/unit/estimation/test_consistency.py).
    """
    NN = int(n_states)
    NL = int(n_lanes)
    o_d = NN * NN * NL  # reciprocals of the factors' diagonals
    o_z = o_d + NN * NL  # forward substitutions
    o_acc = o_z + NN * NL  # the running sum of each lane

    def nees_fixed(P, e, work, out):
        for lane in range(NL):
            out[lane] = 0.0
        for i in range(NN):
            for j in range(i + 1):
                for lane in range(NL):
                    work[o_acc + lane] = P[lane, i, j]
                for k in range(j):
                    for lane in range(NL):
                        work[o_acc + lane] -= (
                            work[(i * NN + k) * NL + lane] * work[(j * NN + k) * NL + lane]
                        )
                if i == j:
                    for lane in range(NL):
                        s = work[o_acc + lane]
                        if not s > 0.0:
                            out[lane] = -1.0
                        r = np.sqrt(s)
                        work[(i * NN + i) * NL + lane] = r
                        work[o_d + i * NL + lane] = 1.0 / r
                else:
                    for lane in range(NL):
                        work[(i * NN + j) * NL + lane] = (
                            work[o_acc + lane] * work[o_d + j * NL + lane]
                        )
        for i in range(NN):
            for lane in range(NL):
                work[o_acc + lane] = e[lane, i]
            for k in range(i):
                for lane in range(NL):
                    work[o_acc + lane] -= work[(i * NN + k) * NL + lane] * work[o_z + k * NL + lane]
            for lane in range(NL):
                work[o_z + i * NL + lane] = work[o_acc + lane] * work[o_d + i * NL + lane]
        for lane in range(NL):
            if out[lane] == 0.0:
                total = 0.0
                for i in range(NN):
                    total += work[o_z + i * NL + lane] * work[o_z + i * NL + lane]
                out[lane] = total

    # A name of its own for each size. numba names compiled code by the qualname and a
    # per-process counter and links callees by that name, so two sizes under one qualname
    # could take each other's code: a kernel loaded from the cache, compiled in a process
    # where the 12-state form got counter value v, called the 18-state form compiled fresh in
    # a process where that got v, and wrote past its workspace (``free(): invalid next size``
    # in tests/unit/estimation/test_consistency.py, Dec 25).
    nees_fixed.__name__ = nees_fixed.__qualname__ = f"nees_fixed_{NN}_states_{NL}_lanes"
    return numba.njit(cache=True, error_model="numpy")(nees_fixed)


#: The full group of the filter kernel (``batch_filter.RUN_LANES`` runs) and the state
#: dimensions with a compiled-size NEES: the paper's 12 states (two spacecraft) and 13 (its
#: estimated range bias). Each is one more small compiled function (about 0.5 s of a
#: cold compile); other shapes and smaller groups take :func:`nees_lanes`.
FIXED_NEES_LANES = 4
FIXED_NEES_STATES = (12, 13)
_nees_fixed_12 = make_nees_fixed(12, FIXED_NEES_LANES)
_nees_fixed_13 = make_nees_fixed(13, FIXED_NEES_LANES)


@numba.njit(cache=True, error_model="numpy", inline="always")
def nees_group(P, e, L, d, z, flat, out):
    """The NEES of a group of the filter kernel (``out``, as :func:`nees_lanes`), by the
    compiled-size form of its shape if there is one (``flat`` its workspace, at least
    ``nees_fixed_work_size(n, nl)`` long), else by :func:`nees_lanes` (``L``, ``d``, ``z``).
    The same bits either way."""
    nl, n = P.shape[0], P.shape[1]
    if nl == FIXED_NEES_LANES and n == 12:
        _nees_fixed_12(P, e, flat, out)
    elif nl == FIXED_NEES_LANES and n == 13:
        _nees_fixed_13(P, e, flat, out)
    else:
        nees_lanes(P, e, L, d, z, out)
