"""Filter consistency: the normalised estimation error squared (NEES) of the filter kernel,
by Cholesky, several covariances at once (docs/design/long-arcs.md on an indefinite P)."""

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
