"""The observability Gramian of the crosslink measurements along the truth: its SVD, condition
number, unobservability index and state ranking, over the whole arc or over sliding windows.

Legend (paper section "Observability", docs/design/observability.md): ``Phi_k`` =
``Phi(t_k, t_0)``, the STM of the stacked state (block diagonal, one 6x6 block per spacecraft,
from the one propagator); ``H_k`` the ``(m, n)`` measurement partials at ``t_k``; ``G_k = H_k
Phi_k`` the sensitivity of the measurements at ``t_k`` to the state at ``t_0``; the stacked
``O = [G_1; G_2; ...]`` (available measurements only) is the observability matrix and
``N = O^T O = sum_k Phi_k^T H_k^T H_k Phi_k`` the Gramian (paper eq. "Neqn").  ``N``'s singular
values are the squares of ``O``'s, so they are computed from ``O``: with condition numbers near
1e12-1e17, forming ``N`` first would spend all the digits of double precision.

States are named ``<spacecraft>.<x|y|z|vx|vy|vz>``; SI at the boundary, with the scaling of
the chosen :class:`Normalisation` applied only inside the metrics.

Long arcs (docs/design/long-arcs.md): no STM over the arc is ever inverted. The step
transitions ``Phi(t_k, t_{k-1})`` come from propagating each interval from the truth with an
identity STM, transitions between two epochs are products of steps, and every metric reports
the numerical rank of ``O`` next to its condition number: a Gramian singular at working
precision has an infinite condition number and says why, instead of raising.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from liaison_cli.analysis.arc import ObservationArc
from liaison_cli.errors import InputError
from liaison_cli.measurements.observables import Observable


class Normalisation(enum.Enum):
    """How states and measurements are scaled before the SVD (docs/design/observability.md).

    The singular values, condition number and ranking of a Gramian depend on the units of its
    states and measurements; the paper does not state its choice.
    """

    #: CRTBP units: states divided by ``(L, L, L, V, V, V)`` (frames.CanonicalUnits), range by
    #: ``L`` and range-rate by ``V``. Reproduces the paper's condition numbers and ranking.
    NONDIMENSIONAL = "nondimensional"
    #: m, m/s for states; m and m/s for range and range-rate.
    SI = "si"
    #: SI states, each measurement divided by its noise sigma: the Fisher information of the
    #: initial state, ``sum Phi^T H^T R^-1 H Phi``.
    NOISE_WEIGHTED = "noise_weighted"
    #: States divided by their a-priori 1-sigma, measurements by their noise sigma: the
    #: information relative to the prior (singular values > 1 are directions the data beat the
    #: prior on); unit-free.
    A_PRIORI = "a_priori"


# ---------------------------------------------------------------------------------------------
# Gramian and its metrics
# ---------------------------------------------------------------------------------------------


def _scales(arc: ObservationArc, normalisation: Normalisation) -> tuple[np.ndarray, np.ndarray]:
    """Return the column (state) scale ``(n,)`` and row (measurement) scale ``(K, m)``.

    A normalised sensitivity is ``G_kj * row_kj * col``: a state in units of ``col``, a
    measurement in units of ``1 / row``.
    """
    n_sc = len(arc.spacecraft)
    ones_rows = np.ones_like(arc.sigma)
    match normalisation:
        case Normalisation.SI:
            return np.ones(arc.n_states), ones_rows
        case Normalisation.NONDIMENSIONAL:
            unit = np.array(
                [
                    arc.units.length_m if obs is Observable.RANGE else arc.units.velocity_m_s
                    for obs in arc.observables
                ]
            )
            return np.tile(arc.units.state_scale, n_sc), ones_rows / unit
        case Normalisation.NOISE_WEIGHTED:
            return np.ones(arc.n_states), 1.0 / arc.sigma
        case Normalisation.A_PRIORI:
            return arc.prior_sigma.copy(), 1.0 / arc.sigma
    raise InputError(f"unknown normalisation {normalisation!r}")


def _measurement_mask(
    arc: ObservationArc, observables: Sequence[int] | None, epochs: slice | np.ndarray | None = None
) -> np.ndarray:
    """Return ``(K, m)``: available measurements of the chosen observables and epochs."""
    mask = arc.available.copy()
    if observables is not None:
        keep = np.zeros(mask.shape[1], dtype=bool)
        keep[list(observables)] = True
        mask &= keep[None, :]
    if epochs is not None:
        selected = np.zeros(mask.shape[0], dtype=bool)
        selected[epochs] = True
        mask &= selected[:, None]
    return mask


def observability_matrix(
    arc: ObservationArc,
    normalisation: Normalisation = Normalisation.NONDIMENSIONAL,
    *,
    observables: Sequence[int] | None = None,
    epochs: slice | np.ndarray | None = None,
    reference_index: int = 0,
) -> np.ndarray:
    """Return the stacked, normalised sensitivities ``O`` ``(n_rows, n)``; ``N = O^T O``.

    Parameters
    ----------
    arc
        The linearised model.
    normalisation
        Scaling of states and measurements (:class:`Normalisation`).
    observables
        Indices of the observables to use (default: all).
    epochs
        Measurement epochs to use (indices into ``arc.t_s[1:]``; default: all).
    reference_index
        Index into ``arc.t_s`` of the epoch whose state the rows are sensitive to: 0 for
        ``t_0`` (paper eq. "Neqn", the propagator's ``Phi(t_k, t_0)``); ``i`` gives
        ``H_k Phi(t_k, t_i)`` (a local Gramian), ``Phi(t_k, t_i)`` the product of the step
        transitions between the two epochs (:func:`transitions_from`).
    """
    col, row = _scales(arc, normalisation)
    mask = _measurement_mask(arc, observables, epochs)
    if reference_index == 0:
        G = arc.sensitivities()
    else:
        chain = transitions_from(arc, reference_index)[:, 1:]  # (n_sc, K, 6, 6)
        G = np.empty_like(arc.partials)
        for s in range(len(arc.spacecraft)):
            block = slice(6 * s, 6 * s + 6)
            G[..., block] = np.einsum("kjc,kcd->kjd", arc.partials[..., block], chain[s])
    rows = G[mask] * row[mask][:, None]
    return rows * col[None, :]


def transitions_from(arc: ObservationArc, index: int) -> np.ndarray:
    """Return ``Phi(t_k, t_index)`` for every arc epoch, ``(n_spacecraft, K + 1, 6, 6)``, SI.

    Forward (``k > index``) a product of the step transitions, backward a product of their
    SVD pseudo-inverses, taken in the model's units (a step of one measurement interval is
    far from singular there; in SI its columns differ by the time unit squared); no
    transition over the arc is inverted.
    """
    K = arc.t_s.size - 1
    if not 0 <= index <= K:
        raise InputError(f"index must be an epoch of the arc, 0 to {K}, got {index}")
    steps = np.ascontiguousarray(arc.steps)
    inverse = steps[:, :0]
    if index:  # pseudo-inverted in the model's units: in SI the columns differ by T^2
        nd = arc.units.stm_from_si(steps[:, :index])
        inverse = np.ascontiguousarray(arc.units.stm_to_si(np.linalg.pinv(nd)))
    out = np.empty((steps.shape[0], K + 1, 6, 6))
    _chain_kernel(steps, inverse, index, out)
    return out


@numba.njit(cache=True)
def _chain_kernel(steps, inverse, index, out):
    """``out[s, k] = Phi(t_k, t_index)`` from ``steps[s, k-1] = Phi(t_k, t_{k-1})`` and
    ``inverse[s, k] = Phi(t_{k+1}, t_k)^+`` (``k < index``)."""
    n_sc, K = steps.shape[0], steps.shape[1]
    for s in range(n_sc):
        out[s, index] = np.eye(6)
        for k in range(index + 1, K + 1):
            _matmul6(steps[s, k - 1], out[s, k - 1], out[s, k])
        for k in range(index - 1, -1, -1):
            _matmul6(inverse[s, k], out[s, k + 1], out[s, k])


@numba.njit(cache=True, inline="always")
def _matmul6(a, b, c):
    """``c = a @ b`` for 6x6 matrices (explicit loops: no BLAS call per tiny product)."""
    for i in range(6):
        for j in range(6):
            v = 0.0
            for k in range(6):
                v += a[i, k] * b[k, j]
            c[i, j] = v


def gramian(
    arc: ObservationArc,
    normalisation: Normalisation = Normalisation.NONDIMENSIONAL,
    *,
    observables: Sequence[int] | None = None,
) -> np.ndarray:
    """Return ``N = sum_k Phi_k^T H_k^T H_k Phi_k`` ``(n, n)`` (paper eq. "Neqn"), normalised.

    Units: those of ``normalisation``; SI gives per m^2, per (m/s)^2 and their products times
    the measurement unit squared.
    """
    O = observability_matrix(arc, normalisation, observables=observables)
    return O.T @ O


@dataclass(frozen=True, slots=True, kw_only=True)
class ObservabilityMetrics:
    """SVD metrics of a Gramian.

    Attributes
    ----------
    normalisation : Normalisation
    observable_names : tuple[str, ...]
        The observables whose measurements it sums.
    n_measurements : int
        Scalar measurements summed.
    singular_values : np.ndarray
        ``(n,)`` of ``N``, largest first (units of ``normalisation``); NaN when undefined.
    right_singular_vectors : np.ndarray
        ``(n, n)``; column ``i`` belongs to ``singular_values[i]`` (NaN when undefined).
    rank : int
        Numerical rank of ``N``: the singular values of ``O`` above ``max(n_rows, n) eps
        s_max(O)`` (the rule of ``numpy.linalg.matrix_rank``; Press et al., *Numerical
        Recipes*, section 2.6). 0 when undefined.
    rank_tolerance : float
        That threshold as a fraction of ``N``'s largest singular value,
        ``(max(n_rows, n) eps)^2`` (dimensionless): singular values of ``N`` below it are
        rounding.
    condition_number : float
        ``s_max / s_min`` at full rank; inf when ``rank < n`` (singular at working precision:
        the smallest singular values are rounding, their ratio is no property of the
        problem); NaN when undefined.
    unobservability_index : float
        ``1 / s_min`` (Krener & Ide 2009; paper section "Observability"); inf or NaN as the
        condition number.
    ranking : tuple[str, ...]
        States from most to least observable (:func:`rank_states`); state order when
        undefined.
    reason : str
        Why the metrics are not all finite ("" at full rank): no measurement, the rank
        deficiency, or non-finite sensitivities (an STM that overflowed).
    """

    normalisation: Normalisation
    observable_names: tuple[str, ...]
    n_measurements: int
    singular_values: np.ndarray
    right_singular_vectors: np.ndarray
    condition_number: float
    unobservability_index: float
    ranking: tuple[str, ...]
    rank: int = 0
    rank_tolerance: float = float("nan")
    reason: str = ""


def rank_states(right_singular_vectors: np.ndarray, names: Sequence[str]) -> tuple[str, ...]:
    """Return the states from most to least observable.

    The rule (docs/design/observability.md): each state belongs to the right singular vector
    in which its absolute component is largest, and the states are ordered by the singular
    value of that vector, largest first; states of one vector are ordered by their component,
    largest first. Every state appears once. (It reproduces the paper's ranking exactly; the
    greedy column-by-column rule differs from it in two places.)

    Parameters
    ----------
    right_singular_vectors
        ``(n, n)`` columns ordered by decreasing singular value.
    names
        ``(n,)`` state names.
    """
    V = np.abs(np.asarray(right_singular_vectors, dtype=float))
    home = np.argmax(V, axis=1)  # the singular vector each state lies along most
    order = sorted(range(V.shape[0]), key=lambda j: (home[j], -V[j, home[j]]))
    return tuple(names[j] for j in order)


@dataclass(frozen=True, slots=True)
class _Spectrum:
    """Singular values of ``N`` from those of a matrix ``O`` (or of its R factor)."""

    singular_values: np.ndarray  # (n,) of N
    right_singular_vectors: np.ndarray  # (n, n)
    rank: int
    rank_tolerance: float
    condition_number: float
    unobservability_index: float
    reason: str


def _spectrum(O: np.ndarray, n_rows: int) -> _Spectrum:
    """Return the spectrum of ``N = O^T O`` for ``O`` ``(r, n)`` standing for ``n_rows``
    measurement rows (``O`` may be their R factor, with the same singular values)."""
    n = O.shape[1]
    eps = np.finfo(float).eps
    rel = float(max(n_rows, n) * eps)
    nan = float("nan")
    if n_rows == 0 or O.shape[0] == 0:
        return _Spectrum(np.zeros(n), np.eye(n), 0, rel**2, np.inf, np.inf, "no measurement")
    if not np.all(np.isfinite(O)):
        return _Spectrum(
            np.full(n, nan),
            np.full((n, n), nan),
            0,
            rel**2,
            nan,
            nan,
            "undefined: non-finite sensitivities (an STM or partial overflowed)",
        )
    try:
        # full V only when there are fewer rows than states (then U is small anyway)
        _, s_o, Vt = np.linalg.svd(O, full_matrices=O.shape[0] < n)
    except np.linalg.LinAlgError as exc:  # LAPACK's iteration did not converge
        reason = f"undefined: the SVD failed ({exc})"
        return _Spectrum(np.full(n, nan), np.full((n, n), nan), 0, rel**2, nan, nan, reason)
    s = np.zeros(n)
    s[: s_o.size] = s_o**2
    rank = int(np.sum(s_o > rel * s_o[0])) if s_o[0] > 0 else 0
    if rank == n:
        return _Spectrum(s, Vt.T, rank, rel**2, float(s[0] / s[-1]), float(1.0 / s[-1]), "")
    reason = (
        f"singular at working precision: rank {rank} of {n} (singular values of N below "
        f"{rel**2:.2g} of the largest are rounding)"
    )
    return _Spectrum(s, Vt.T, rank, rel**2, np.inf, np.inf, reason)


def metrics_from_matrix(
    O: np.ndarray,
    names: Sequence[str],
    *,
    normalisation: Normalisation,
    observable_names: Sequence[str] = (),
    n_rows: int | None = None,
) -> ObservabilityMetrics:
    """Return the metrics of ``N = O^T O`` from the SVD of ``O`` ``(n_rows, n)``.

    ``n_rows`` is the number of measurement rows ``O`` stands for, when it is their R factor
    (the rank tolerance depends on it); default ``O.shape[0]``. Never raises on a singular or
    non-finite ``O``: :class:`ObservabilityMetrics` says so.
    """
    rows = int(O.shape[0] if n_rows is None else n_rows)
    sp = _spectrum(np.asarray(O, dtype=float), rows)
    ranking = (
        rank_states(sp.right_singular_vectors, names)
        if np.all(np.isfinite(sp.right_singular_vectors))
        else tuple(names)
    )
    return ObservabilityMetrics(
        normalisation=normalisation,
        observable_names=tuple(observable_names),
        n_measurements=rows,
        singular_values=sp.singular_values,
        right_singular_vectors=sp.right_singular_vectors,
        condition_number=sp.condition_number,
        unobservability_index=sp.unobservability_index,
        ranking=ranking,
        rank=sp.rank,
        rank_tolerance=sp.rank_tolerance,
        reason=sp.reason,
    )


def observability_metrics(
    arc: ObservationArc,
    normalisation: Normalisation = Normalisation.NONDIMENSIONAL,
    *,
    observables: Sequence[int] | None = None,
) -> ObservabilityMetrics:
    """Return the SVD, condition number, unobservability index and ranking of the arc's Gramian.

    Parameters
    ----------
    arc
        The linearised model (every available measurement of ``observables`` is summed).
    normalisation
        :class:`Normalisation`; the paper's numbers are reproduced by ``NONDIMENSIONAL``.
    observables
        Indices of the observables to include (default: all).
    """
    chosen = range(len(arc.observable_names)) if observables is None else observables
    O = observability_matrix(arc, normalisation, observables=observables)
    return metrics_from_matrix(
        O,
        arc.state_names,
        normalisation=normalisation,
        observable_names=[arc.observable_names[j] for j in chosen],
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class LocalObservability:
    """Gramian metrics over sliding windows ``[t_start, t_start + window_s]``.

    Each window's Gramian is ``sum_k Phi(t_k, t_start)^T H_k^T H_k Phi(t_k, t_start)`` over the
    measurements inside it: the observability of the state at the window's start.

    Attributes
    ----------
    window_s, step_s : float
        Window length and spacing of the window starts, s.
    normalisation : Normalisation
    t_start_s : np.ndarray
        ``(W,)`` window starts, s (epochs of ``arc.t_s``).
    n_measurements : np.ndarray
        ``(W,)`` scalar measurements in each window.
    singular_values : np.ndarray
        ``(W, n)`` largest first; zeros where a window holds no measurement, NaN where its
        sensitivities are not finite.
    condition_number, unobservability_index : np.ndarray
        ``(W,)``; inf where the window's Gramian is singular at working precision (``rank <
        n``, e.g. too few measurements), NaN where undefined.
    rank : np.ndarray
        ``(W,)`` int numerical rank of each window's Gramian (the rule of
        :class:`ObservabilityMetrics`, with the window's number of rows).
    """

    window_s: float
    step_s: float
    normalisation: Normalisation
    t_start_s: np.ndarray
    n_measurements: np.ndarray
    singular_values: np.ndarray
    condition_number: np.ndarray
    unobservability_index: np.ndarray
    rank: np.ndarray | None = None


def local_observability(
    arc: ObservationArc,
    *,
    window_s: float,
    step_s: float,
    normalisation: Normalisation = Normalisation.NONDIMENSIONAL,
    observables: Sequence[int] | None = None,
) -> LocalObservability:
    """Return the Gramian metrics over windows of ``window_s`` starting every ``step_s`` (s).

    Windows must fit in the arc; starts are the arc epochs nearest to ``t_0 + i step_s``, and
    a window holds the measurements at ``t_start < t_k <= t_start + window_s``.

    Notes
    -----
    No STM is inverted: the window starts and ends cut the arc into blocks ``(b_j, b_j+1]``;
    within a block the rows ``H_k Phi(t_k, t_bj)`` chain the step transitions, and their R
    factor ``R_j`` (QR) keeps their singular values. A window from ``b_a`` to ``b_c`` then has
    ``O = [R_j Phi(t_bj, t_ba)]`` over its blocks (``Phi(t_bj, t_ba)`` the product of the
    blocks' end-to-end transitions), a few dozen rows, whose SVD gives the window's metrics.
    Each measurement row is processed once whatever the overlap of the windows.
    """
    if not (window_s > 0 and step_s > 0):
        raise InputError(f"window_s and step_s must be positive, got {window_s}, {step_s}")
    t = arc.t_s
    last_start = t[-1] - window_s
    if last_start < t[0] - 1e-9:
        raise InputError(
            f"window_s = {window_s:g} s is longer than the arc ({t[-1] - t[0]:g} s); "
            "choose a shorter window"
        )
    targets = np.arange(t[0], last_start + 1e-9, step_s)
    starts = np.unique(np.clip(np.searchsorted(t, targets - 1e-9), 0, t.size - 1))
    ends = np.searchsorted(t, t[starts] + window_s + 1e-9, side="right") - 1
    n, n_sc = arc.n_states, len(arc.spacecraft)
    W = starts.size
    col, row = _scales(arc, normalisation)
    mask = _measurement_mask(arc, observables)
    boundaries = np.unique(np.concatenate([starts, ends])).astype(np.int64)
    G = np.zeros_like(arc.partials)
    ends_T = np.empty((max(boundaries.size - 1, 0), n_sc, 6, 6))
    _block_sensitivities(
        np.ascontiguousarray(arc.steps), np.ascontiguousarray(arc.partials), boundaries, G, ends_T
    )
    # every available row once, in epoch order, with the block it belongs to
    epoch_of_row = np.nonzero(mask)[0] + 1  # arc index of each row's epoch
    rows_all = G[mask] * row[mask][:, None]
    cut = np.searchsorted(epoch_of_row, boundaries, side="right")  # rows up to each boundary
    R_blocks = []
    for j in range(boundaries.size - 1):
        block_rows = rows_all[cut[j] : cut[j + 1]]
        if block_rows.shape[0] > n:
            block_rows = np.linalg.qr(block_rows, mode="r")
        R_blocks.append(block_rows)
    counts = np.diff(cut)
    first = np.searchsorted(boundaries, starts)
    last = np.searchsorted(boundaries, ends)
    singular = np.zeros((W, n))
    cond = np.full(W, np.inf)
    unobs = np.full(W, np.inf)
    rank = np.zeros(W, dtype=np.int64)
    n_rows = np.zeros(W, dtype=np.int64)
    for w in range(W):
        B = np.broadcast_to(np.eye(6), (n_sc, 6, 6))
        parts = []
        for j in range(first[w], last[w]):
            Rj = R_blocks[j]
            if Rj.shape[0]:
                parts.append(np.einsum("rsc,scd->rsd", Rj.reshape(-1, n_sc, 6), B).reshape(-1, n))
            B = np.einsum("scd,sde->sce", ends_T[j], B)
        n_rows[w] = counts[first[w] : last[w]].sum()
        O = np.concatenate(parts) * col[None, :] if parts else np.zeros((0, n))
        sp = _spectrum(O, int(n_rows[w]))
        singular[w], cond[w], unobs[w], rank[w] = (
            sp.singular_values,
            sp.condition_number,
            sp.unobservability_index,
            sp.rank,
        )
    return LocalObservability(
        window_s=float(window_s),
        step_s=float(step_s),
        normalisation=normalisation,
        t_start_s=t[starts].copy(),
        n_measurements=n_rows,
        singular_values=singular,
        condition_number=cond,
        unobservability_index=unobs,
        rank=rank,
    )


@numba.njit(cache=True)
def _block_sensitivities(steps, partials, boundaries, G, ends_T):
    """Rows ``G[k-1] = H_k blockdiag(Phi(t_k, t_bj))`` for the arc epochs ``k`` of each block
    ``(b_j, b_j+1]`` and ``ends_T[j] = Phi(t_bj+1, t_bj)`` per spacecraft, chaining the steps
    ``steps[s, k-1] = Phi(t_k, t_k-1)`` (epochs outside every block are left untouched)."""
    n_sc = steps.shape[0]
    m = partials.shape[1]
    M = np.empty((n_sc, 6, 6))
    tmp = np.empty((6, 6))
    for j in range(boundaries.size - 1):
        for s in range(n_sc):
            M[s] = np.eye(6)
        for k in range(boundaries[j] + 1, boundaries[j + 1] + 1):
            for s in range(n_sc):
                _matmul6(steps[s, k - 1], M[s], tmp)
                M[s] = tmp
                for jo in range(m):
                    for d in range(6):
                        v = 0.0
                        for c in range(6):
                            v += partials[k - 1, jo, 6 * s + c] * M[s, c, d]
                        G[k - 1, jo, 6 * s + d] = v
        ends_T[j] = M
