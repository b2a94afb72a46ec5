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
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from liaison_cli.dynamics.propagate import Dynamics, propagate
from liaison_cli.errors import InputError
from liaison_cli.frames import CanonicalUnits
from liaison_cli.measurements.crosslink import (
    predict_range,
    predict_range_light_time,
    predict_range_rate,
)
from liaison_cli.measurements.simulate import Observable, ObservableSpec

#: Component names of one spacecraft's state, in state order.
STATE_COMPONENTS = ("x", "y", "z", "vx", "vy", "vz")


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


def state_names(spacecraft: Sequence[str]) -> tuple[str, ...]:
    """Return ``("<sc>.x", ..., "<sc>.vz")`` for each spacecraft, in state order."""
    return tuple(f"{sc}.{c}" for sc in spacecraft for c in STATE_COMPONENTS)


@dataclass(frozen=True, slots=True, kw_only=True)
class ObservationArc:
    """The measurement model linearised along the truth: all the Gramian, CRLB and observation
    effectiveness need.

    Attributes
    ----------
    spacecraft : tuple[str, ...]
        Names, in state order (6 states each).
    observable_names : tuple[str, ...]
        ``(m,)`` e.g. ``"LUMIO-LPF.range"``.
    observables : tuple[Observable, ...]
        ``(m,)`` what each observable measures.
    t_s : np.ndarray
        ``(K + 1,)`` s; ``t_s[0]`` is the epoch ``t_0`` of the initial state, ``t_s[1:]`` the
        measurement epochs.
    states : np.ndarray
        ``(n_spacecraft, K + 1, 6)`` truth, m and m/s, in the dynamics frame.
    stms : np.ndarray
        ``(n_spacecraft, K + 1, 6, 6)`` ``Phi(t_k, t_0)`` per spacecraft, SI.
    partials : np.ndarray
        ``(K, m, n)`` ``dh_j / dx(t_k)``, ``n = 6 n_spacecraft`` (per m and per m/s).
    sigma : np.ndarray
        ``(K, m)`` measurement noise 1-sigma, units of each observable.
    available : np.ndarray
        ``(K, m)`` bool, True where observable ``j`` is measured at ``t_k``.
    units : CanonicalUnits
        The dynamics model's units (for :attr:`Normalisation.NONDIMENSIONAL`).
    prior_sigma : np.ndarray
        ``(n,)`` a-priori 1-sigma of each state, m and m/s (for :attr:`Normalisation.A_PRIORI`).
    """

    spacecraft: tuple[str, ...]
    observable_names: tuple[str, ...]
    observables: tuple[Observable, ...]
    t_s: np.ndarray
    states: np.ndarray
    stms: np.ndarray
    partials: np.ndarray
    sigma: np.ndarray
    available: np.ndarray
    units: CanonicalUnits
    prior_sigma: np.ndarray

    @property
    def state_names(self) -> tuple[str, ...]:
        return state_names(self.spacecraft)

    @property
    def n_states(self) -> int:
        return 6 * len(self.spacecraft)

    def sensitivities(self) -> np.ndarray:
        """Return ``G_k = H_k Phi(t_k, t_0)``, ``(K, m, n)``: measurements per initial state."""
        G = np.empty_like(self.partials)
        for s in range(len(self.spacecraft)):
            block = slice(6 * s, 6 * s + 6)
            G[..., block] = np.einsum("kjc,kcd->kjd", self.partials[..., block], self.stms[s, 1:])
        return G

    def step_transitions(self) -> np.ndarray:
        """Return ``Phi(t_k, t_{k-1})`` per spacecraft, ``(n_spacecraft, K, 6, 6)``, SI.

        ``Phi(t_k, t_0) Phi(t_{k-1}, t_0)^-1``, the inverse taken in the model's internal units
        (better conditioned than SI, where the columns differ by the time unit).
        """
        nd = self.units.stm_from_si(self.stms)
        prev, curr = nd[:, :-1], nd[:, 1:]
        # Phi_k Phi_{k-1}^-1 = (Phi_{k-1}^-T Phi_k^T)^T
        step = np.swapaxes(
            np.linalg.solve(np.swapaxes(prev, -1, -2), np.swapaxes(curr, -1, -2)), -1, -2
        )
        return self.units.stm_to_si(step)


def linearise_along_truth(
    dynamics: Dynamics,
    initial_states_si: np.ndarray,
    t_s: np.ndarray,
    *,
    spacecraft: Sequence[str],
    observable_names: Sequence[str],
    specs: Sequence[ObservableSpec],
    sigma: np.ndarray,
    available: np.ndarray,
    prior_sigma: np.ndarray,
) -> ObservationArc:
    """Return the measurement model linearised along the truth (:class:`ObservationArc`).

    Parameters
    ----------
    dynamics
        The force model (dynamics/propagate.py); its STMs come from :func:`propagate`.
    initial_states_si
        ``(n_spacecraft, 6)`` truth at ``t_s[0]``, m and m/s.
    t_s
        ``(K + 1,)`` s: the initial epoch, then the measurement epochs.
    spacecraft, observable_names, specs
        Names, and ``(m,)`` observable specs (ends index ``spacecraft``).
    sigma, available
        ``(K, m)`` noise 1-sigma and availability of each observable at ``t_s[1:]``.
    prior_sigma
        ``(6 n_spacecraft,)`` a-priori 1-sigma of the states, m and m/s.
    """
    t = np.asarray(t_s, dtype=float)
    prop = propagate(dynamics, np.asarray(initial_states_si, dtype=float), t, with_stm=True)
    states, stms = prop.states, prop.stms
    n_sc, K, m = states.shape[0], t.size - 1, len(specs)
    if len(spacecraft) != n_sc or len(observable_names) != m:
        raise InputError(
            f"got {n_sc} initial states for {len(spacecraft)} spacecraft names and {m} specs "
            f"for {len(observable_names)} observable names; give one name for each"
        )
    sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (K, m)).copy()
    available = np.broadcast_to(np.asarray(available, dtype=bool), (K, m)).copy()
    partials = np.zeros((K, m, 6 * n_sc))
    frame_rate_rad_s = 1.0 / dynamics.units.time_s
    for j, spec in enumerate(specs):
        a, b = states[spec.initiator, 1:], states[spec.transponder, 1:]
        if spec.observable is Observable.RANGE_RATE:
            p = predict_range_rate(a, b)
        elif spec.light_time:
            p = predict_range_light_time(a, b, frame_rate_rad_s=frame_rate_rad_s)
        else:
            p = predict_range(a, b)
        partials[:, j, 6 * spec.initiator : 6 * spec.initiator + 6] += p.partials_a
        partials[:, j, 6 * spec.transponder : 6 * spec.transponder + 6] += p.partials_b
    return ObservationArc(
        spacecraft=tuple(spacecraft),
        observable_names=tuple(observable_names),
        observables=tuple(spec.observable for spec in specs),
        t_s=t,
        states=states,
        stms=stms,
        partials=partials,
        sigma=sigma,
        available=available,
        units=dynamics.units,
        prior_sigma=np.asarray(prior_sigma, dtype=float).copy(),
    )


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
        ``t_0`` (paper eq. "Neqn"); ``i`` gives ``H_k Phi(t_k, t_i)`` (a local Gramian).
    """
    G = arc.sensitivities()
    col, row = _scales(arc, normalisation)
    mask = arc.available.copy()
    if observables is not None:
        keep = np.zeros(mask.shape[1], dtype=bool)
        keep[list(observables)] = True
        mask &= keep[None, :]
    if epochs is not None:
        selected = np.zeros(mask.shape[0], dtype=bool)
        selected[epochs] = True
        mask &= selected[:, None]
    rows = G[mask] * row[mask][:, None]
    if reference_index != 0:
        rows = rows @ _inverse_block_stm(arc, reference_index)
    return rows * col[None, :]


def _inverse_block_stm(arc: ObservationArc, index: int) -> np.ndarray:
    """Return the block-diagonal ``Phi(t_index, t_0)^-1`` ``(n, n)``, SI (inverted in ND)."""
    n = arc.n_states
    out = np.zeros((n, n))
    for s in range(len(arc.spacecraft)):
        nd = arc.units.stm_from_si(arc.stms[s, index])
        out[6 * s : 6 * s + 6, 6 * s : 6 * s + 6] = arc.units.stm_to_si(np.linalg.inv(nd))
    return out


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
        ``(n,)`` of ``N``, largest first (units of ``normalisation``).
    right_singular_vectors : np.ndarray
        ``(n, n)``; column ``i`` belongs to ``singular_values[i]``.
    condition_number : float
        ``s_max / s_min`` (inf when ``s_min`` is 0).
    unobservability_index : float
        ``1 / s_min`` (Krener & Ide 2009; paper section "Observability").
    ranking : tuple[str, ...]
        States from most to least observable (:func:`rank_states`).
    """

    normalisation: Normalisation
    observable_names: tuple[str, ...]
    n_measurements: int
    singular_values: np.ndarray
    right_singular_vectors: np.ndarray
    condition_number: float
    unobservability_index: float
    ranking: tuple[str, ...]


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


def metrics_from_matrix(
    O: np.ndarray,
    names: Sequence[str],
    *,
    normalisation: Normalisation,
    observable_names: Sequence[str] = (),
) -> ObservabilityMetrics:
    """Return the metrics of ``N = O^T O`` from the SVD of ``O`` ``(n_rows, n)``."""
    n = O.shape[1]
    if O.shape[0] == 0:
        s = np.zeros(n)
        V = np.eye(n)
    else:
        # full V only when there are fewer rows than states (then U is small anyway)
        _, s_o, Vt = np.linalg.svd(O, full_matrices=O.shape[0] < n)
        s = np.zeros(n)
        s[: s_o.size] = s_o**2
        V = Vt.T
    with np.errstate(divide="ignore"):
        condition = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
        unobservability = float(1.0 / s[-1]) if s[-1] > 0 else float("inf")
    return ObservabilityMetrics(
        normalisation=normalisation,
        observable_names=tuple(observable_names),
        n_measurements=int(O.shape[0]),
        singular_values=s,
        right_singular_vectors=V,
        condition_number=condition,
        unobservability_index=unobservability,
        ranking=rank_states(V, names),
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
        ``(W, n)`` largest first; zeros where a window holds too few measurements.
    condition_number, unobservability_index : np.ndarray
        ``(W,)``; inf where the window's Gramian is singular.
    """

    window_s: float
    step_s: float
    normalisation: Normalisation
    t_start_s: np.ndarray
    n_measurements: np.ndarray
    singular_values: np.ndarray
    condition_number: np.ndarray
    unobservability_index: np.ndarray


def local_observability(
    arc: ObservationArc,
    *,
    window_s: float,
    step_s: float,
    normalisation: Normalisation = Normalisation.NONDIMENSIONAL,
    observables: Sequence[int] | None = None,
) -> LocalObservability:
    """Return the Gramian metrics over windows of ``window_s`` starting every ``step_s`` (s).

    Windows must fit in the arc; starts are the arc epochs nearest to ``t_0 + i step_s``.
    Cost: one SVD of a ``(rows in window, n)`` matrix per window.
    """
    if not (window_s > 0 and step_s > 0):
        raise InputError(f"window_s and step_s must be positive, got {window_s}, {step_s}")
    t = arc.t_s
    t_meas = t[1:]
    last_start = t[-1] - window_s
    if last_start < t[0] - 1e-9:
        raise InputError(
            f"window_s = {window_s:g} s is longer than the arc ({t[-1] - t[0]:g} s); "
            "choose a shorter window"
        )
    targets = np.arange(t[0], last_start + 1e-9, step_s)
    starts = np.unique(np.clip(np.searchsorted(t, targets - 1e-9), 0, t.size - 1))
    n = arc.n_states
    W = starts.size
    singular = np.zeros((W, n))
    cond = np.full(W, np.inf)
    unobs = np.full(W, np.inf)
    counts = np.zeros(W, dtype=np.int64)
    G = arc.sensitivities()
    col, row = _scales(arc, normalisation)
    mask = arc.available.copy()
    if observables is not None:
        keep = np.zeros(mask.shape[1], dtype=bool)
        keep[list(observables)] = True
        mask &= keep[None, :]
    # every available row once, with its epoch; a window is then a contiguous slice
    epoch_of_row = np.nonzero(mask)[0]
    rows_all = G[mask] * row[mask][:, None]
    first = np.searchsorted(t_meas[epoch_of_row], t[starts], side="right")
    last = np.searchsorted(t_meas[epoch_of_row], t[starts] + window_s + 1e-9, side="right")
    for w, i in enumerate(starts):
        rows = rows_all[first[w] : last[w]] @ _inverse_block_stm(arc, int(i)) * col[None, :]
        counts[w] = rows.shape[0]
        if rows.shape[0] == 0:
            continue
        m = metrics_from_matrix(rows, arc.state_names, normalisation=normalisation)
        singular[w], cond[w], unobs[w] = (
            m.singular_values,
            m.condition_number,
            m.unobservability_index,
        )
    return LocalObservability(
        window_s=float(window_s),
        step_s=float(step_s),
        normalisation=normalisation,
        t_start_s=t[starts].copy(),
        n_measurements=counts,
        singular_values=singular,
        condition_number=cond,
        unobservability_index=unobs,
    )
