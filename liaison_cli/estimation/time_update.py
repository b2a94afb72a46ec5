"""The filter's covariance time update: ``P <- Phi P Phi^T``, ``C <- Phi C`` for the batched
kernel (estimation/batch_filter.py), with the columns of the dynamic parameters (a
spacecraft's Cr, estimated or considered).

The full transition matrix of the filter state ``[spacecraft states, estimated parameters]``
(and of the consider vector beside it) is ``Phi = (I + E) D``: ``D`` block-diagonal (each
spacecraft's 6 x 6 STM, 1 for every parameter), ``E`` zero but for each dynamic parameter's
column ``psi = d x_s / d Cr_s`` in its spacecraft's rows. ``E D = E`` because a parameter's
row of ``D`` is a row of the identity, and the products of two such ``E`` vanish, so
``Phi M Phi^T = (I + E) (D M D^T) (I + E)^T``: :func:`block_time_update` applies ``D``,
:func:`dynamic_parameter_update` then ``I + E`` as a row and a column operation per parameter
(for a considered one on the augmented ``[[P, C], [C^T, B]]``, which gives the consider
filter's ``Phi P Phi^T + Phi C Psi^T + Psi C^T Phi^T + Psi B Psi^T`` and ``C <- Phi C + Psi B``;
docs/design/filters.md, "Dynamic parameters").

:func:`block_time_update`, which the filter kernel calls for every run at every epoch, is
inline="always" (numba inlines it into the kernel: a call would bind each array argument with
an atomic reference count; docs/design/numba.md, "Reference counts"); the kernel calls
:func:`dynamic_parameter_update` only when some spacecraft has a Cr.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True, inline="always")
def _block_rows_times_stm(Phi, s, M, j, V):
    """``M[6 s : 6 s + 6, j] <- Phi[s] M[6 s : 6 s + 6, j]``; ``V`` (6,) workspace."""
    o = 6 * s
    for i in range(6):
        v = 0.0
        for m in range(6):
            v += Phi[s, i, m] * M[o + m, j]
        V[i] = v
    for i in range(6):
        M[o + i, j] = V[i]


@numba.njit(cache=True, inline="always")
def block_time_update(P, C, Phi, n_sc, T, V):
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
            _block_rows_times_stm(Phi, s, P, j, V)
        for j in range(q):
            _block_rows_times_stm(Phi, s, C, j, V)
    for i in range(n):
        for j in range(i + 1, n):
            P[j, i] = P[i, j]


@numba.njit(cache=True)
def dynamic_parameter_update(P, C, B, psi, estimated, considered, u):
    """Apply ``I + E`` (module doc) to ``P`` (n, n) and ``C`` (n, q) after
    :func:`block_time_update`: spacecraft ``s``'s Cr column ``psi[s]`` (6,) (SI: m and m/s per
    unit Cr) couples its block to its estimated parameter at state index ``estimated[s]`` or
    to its considered one at consider index ``considered[s]`` (-1: none; ``B`` (q, q) the
    consider covariance). ``u`` (n,) workspace. The upper triangle is mirrored after (the
    row and the column operations round differently)."""
    n = P.shape[0]
    q = C.shape[1]
    applied = False
    for s in range(estimated.shape[0]):
        o = 6 * s
        j = estimated[s]
        c = considered[s]
        applied = applied or j >= 0 or c >= 0
        if j >= 0:  # row j (a parameter's) is unchanged by the row operation
            for i in range(6):
                f = psi[s, i]
                for col in range(n):
                    P[o + i, col] += f * P[j, col]
                for col in range(q):
                    C[o + i, col] += f * C[j, col]
            for i in range(6):
                f = psi[s, i]
                for row in range(n):
                    P[row, o + i] += f * P[row, j]
        elif c >= 0:  # the augmented row of consider parameter c: [C[:, c]^T, B[c, :]]
            for col in range(n):
                u[col] = C[col, c]
            for i in range(6):
                f = psi[s, i]
                for col in range(n):
                    P[o + i, col] += f * u[col]
                for col in range(q):
                    C[o + i, col] += f * B[c, col]
            for i in range(6):
                f = psi[s, i]
                for row in range(n):
                    P[row, o + i] += f * C[row, c]
    if applied:  # the row and column operations round differently: keep P exactly symmetric
        for i in range(n):
            for k in range(i + 1, n):
                P[k, i] = P[i, k]
