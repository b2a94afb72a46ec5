"""The posterior Cramér-Rao lower bound (PCRLB) along the truth, and the filter efficiency.

Legend: ``J_k`` the Fisher information of the state at ``t_k``, ``Phi_k = Phi(t_k, t_{k-1})``,
``Q_k`` the process noise added over ``(t_{k-1}, t_k]``, ``H_k`` the partials of the
measurements at ``t_k`` (available ones only), ``R_k`` their noise covariance (diagonal).

Tichavský, Muravchik & Nehorai (1998), "Posterior Cramér-Rao bounds for discrete-time nonlinear
filtering", IEEE Trans. Signal Processing 46(5), 1386-1396, eq. (21) for additive Gaussian
noise, with the Jacobians evaluated along the truth (one trajectory, no dynamics error)::

    J_0 = P_0^-1,    J_k = (Phi_k J_{k-1}^-1 Phi_k^T + Q_k)^-1 + H_k^T R_k^-1 H_k.

By the matrix inversion lemma this is the Kalman covariance recursion on the truth, which is
how it is computed here (``P_k = J_k^-1``; Joseph-form scalar updates, as in
estimation/kalman.py), so that no information matrix of condition number 1e12 is inverted.
docs/design/observability.md gives the derivation and the cost (about 1 s for 20,160 epochs).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from liaison_cli.analysis.accumulate import EfficiencyAccumulator
from liaison_cli.analysis.arc import (
    ObservationArc,
)
from liaison_cli.analysis.statistics import arc_rms
from liaison_cli.errors import InputError


@dataclass(frozen=True, slots=True, kw_only=True)
class CrlbResult:
    """The bound along the arc.

    Attributes
    ----------
    t_s : np.ndarray
        ``(K + 1,)`` s; ``t_s[0]`` is the a-priori epoch.
    state_names : tuple[str, ...]
        ``(n,)`` dynamical states ``<sc>.<component>``, then any parameters.
    covariance : np.ndarray
        ``(K + 1, n, n)`` ``J_k^-1`` after the measurements at ``t_k`` (SI products);
        ``covariance[0] = P_0``.
    predicted_variance : np.ndarray
        ``(K, n)`` diagonal of ``Phi_k J_{k-1}^-1 Phi_k^T + Q_k``, before the measurements at
        ``t_k``.
    unmeasured_variance : np.ndarray
        ``(K + 1, n)`` diagonal of the covariance propagated from ``P_0`` with no measurement.
    """

    t_s: np.ndarray
    state_names: tuple[str, ...]
    covariance: np.ndarray
    predicted_variance: np.ndarray
    unmeasured_variance: np.ndarray

    @property
    def sigmas(self) -> np.ndarray:
        """``(K + 1, n)`` bound 1-sigma of each state (m, m/s, parameter units)."""
        return np.sqrt(np.clip(np.diagonal(self.covariance, axis1=-2, axis2=-1), 0.0, None))

    def spacecraft_bounds(self, n_spacecraft: int) -> tuple[np.ndarray, np.ndarray]:
        """Return the 3-D position (m) and velocity (m/s) bounds, each ``(n_spacecraft, K + 1)``:
        ``sqrt(trace)`` of each spacecraft's position and velocity blocks."""
        var = np.diagonal(self.covariance, axis1=-2, axis2=-1)[:, : 6 * n_spacecraft]
        var = np.clip(var, 0.0, None).reshape(var.shape[0], n_spacecraft, 2, 3).sum(axis=-1)
        return np.sqrt(var[:, :, 0].T), np.sqrt(var[:, :, 1].T)


def covariance_recursion(
    transitions: np.ndarray,
    partials: np.ndarray,
    noise_variance: np.ndarray,
    initial_covariance: np.ndarray,
    process_noise: np.ndarray | None = None,
    *,
    measured: np.ndarray | None = None,
    t_s: np.ndarray | None = None,
    state_names: Sequence[str] | None = None,
) -> CrlbResult:
    """Return the PCRLB of a linear(ised) model: ``P_k = J_k^-1`` of the module's recursion.

    Parameters
    ----------
    transitions
        ``(K, n, n)`` ``Phi(t_k, t_{k-1})``.
    partials
        ``(K, m, n)`` measurement partials ``H_k`` (one row per scalar observable).
    noise_variance
        ``(K, m)`` measurement noise variance (units of the observable, squared).
    initial_covariance
        ``(n, n)`` ``P_0 = J_0^-1``.
    process_noise
        ``(n, n)`` or ``(K, n, n)`` ``Q_k``, or None for none.
    measured
        ``(K, m)`` bool: which measurements happen (default: all).
    t_s, state_names
        Labels for the result (default: epoch indices, ``s0, s1, ...``).

    Notes
    -----
    Each scalar measurement is a Joseph-form update ``P <- (I - k h) P (I - k h)^T + r k k^T``
    with ``k = P h / (h P h + r)``: for the optimal gain it equals ``(P^-1 + h h^T / r)^-1``,
    the information update ``J <- J + h^T r^-1 h`` of the bound.
    """
    Phi = np.asarray(transitions, dtype=float)
    if Phi.ndim != 3 or Phi.shape[-1] != Phi.shape[-2]:
        raise InputError(f"transitions must be (K, n, n), got {Phi.shape}")
    return _recursion(
        lambda lo, hi: Phi[lo:hi],
        Phi.shape[0],
        Phi.shape[-1],
        partials,
        noise_variance,
        initial_covariance,
        process_noise,
        measured=measured,
        t_s=t_s,
        state_names=state_names,
    )


#: Epochs per call of the recursion kernel: the scaled transitions of one chunk (18 MB for
#: 12 states) are all that is held besides the result.
_RECURSION_CHUNK = 16_384


def _recursion(
    transition_chunk: Callable[[int, int], np.ndarray],
    K: int,
    n: int,
    partials: np.ndarray,
    noise_variance: np.ndarray,
    initial_covariance: np.ndarray,
    process_noise: np.ndarray | None,
    *,
    measured: np.ndarray | None,
    t_s: np.ndarray | None,
    state_names: Sequence[str] | None,
) -> CrlbResult:
    """:func:`covariance_recursion` with the transitions of epochs ``lo..hi-1`` given by
    ``transition_chunk(lo, hi)`` ``(hi - lo, n, n)``, so that no ``(K, n, n)`` copy of them
    is ever made (a year at 60 s: 600 MB each)."""
    H = np.asarray(partials, dtype=float)
    var = np.asarray(noise_variance, dtype=float)
    if H.shape[0] != K or H.shape[-1] != n or var.shape != H.shape[:2]:
        raise InputError(
            f"shapes disagree: transitions ({K}, {n}, {n}), partials {H.shape}, noise_variance "
            f"{var.shape}; expected (K, n, n), (K, m, n), (K, m)"
        )
    use = np.isfinite(var) & (var > 0) if measured is None else np.asarray(measured, dtype=bool)
    # Q as (0 | 1 | K, n, n): none, constant or per step (the kernel's convention)
    Q = np.zeros((0, n, n)) if process_noise is None else np.asarray(process_noise, dtype=float)
    Q = Q if Q.ndim == 3 else Q[None]
    P = np.array(initial_covariance, dtype=float)
    # Run in units of the a-priori sigmas, D = sqrt(diag P_0): SI mixes 1e6 m^2 with 1e-4
    # (m/s)^2, and the rounding of the large entries would otherwise reach the small ones.
    D = np.sqrt(np.diag(P)).copy()
    D[~(D > 0)] = 1.0
    DD = np.outer(D, D)
    P = P / DD
    P_free = P.copy()
    H = np.ascontiguousarray(H * D)
    var = np.ascontiguousarray(var)
    use = np.ascontiguousarray(use)
    Q = np.ascontiguousarray(Q / DD)
    out = np.empty((K + 1, n, n))
    predicted = np.empty((K, n))
    free = np.empty((K + 1, n))
    out[0] = P
    free[0] = np.diag(P)
    for lo in range(0, K, _RECURSION_CHUNK):
        hi = min(lo + _RECURSION_CHUNK, K)
        Phi = transition_chunk(lo, hi) * D[None, None, :] / D[None, :, None]
        _recursion_kernel(
            np.ascontiguousarray(Phi),
            H[lo:hi],
            var[lo:hi],
            use[lo:hi],
            P,
            P_free,
            Q if Q.shape[0] <= 1 else Q[lo:hi],
            out[lo + 1 : hi + 1],
            predicted[lo:hi],
            free[lo + 1 : hi + 1],
        )
    out *= DD
    predicted *= D**2
    free *= D**2
    return CrlbResult(
        t_s=np.arange(K + 1, dtype=float) if t_s is None else np.asarray(t_s, dtype=float),
        state_names=tuple(state_names) if state_names else tuple(f"s{i}" for i in range(n)),
        covariance=out,
        predicted_variance=predicted,
        unmeasured_variance=free,
    )


@numba.njit(cache=True)
def _recursion_kernel(Phi, H, var, use, P, P_free, Q, out, predicted, free):
    """The recursion of :func:`covariance_recursion` over one chunk of epochs (scaled inputs;
    ``Q`` ``(0|1|K, n, n)``: none, constant or per step): ``P`` and ``P_free`` (the covariance
    and the one propagated without measurements) are advanced in place; ``out[k]``,
    ``predicted[k]`` and ``free[k]`` receive the chunk's epoch ``k`` (after its measurements,
    before them, and without any). Sequential by nature: one n x n predict and a scalar
    update per measurement and epoch."""
    K, n = Phi.shape[0], Phi.shape[-1]
    m = H.shape[1]
    tmp = np.empty((n, n))
    Ph = np.empty(n)
    gain = np.empty(n)
    for k in range(K):
        T = Phi[k]
        tmp[:] = T @ P
        P[:] = tmp @ T.T
        tmp[:] = T @ P_free
        P_free[:] = tmp @ T.T
        if Q.shape[0] > 0:
            Qk = Q[k] if Q.shape[0] > 1 else Q[0]
            P += Qk
            P_free += Qk
        for i in range(n):
            predicted[k, i] = P[i, i]
            free[k, i] = P_free[i, i]
        for j in range(m):
            if not use[k, j]:
                continue
            h = H[k, j]
            r = var[k, j]
            s = r
            for a in range(n):
                v = 0.0
                for b in range(n):
                    v += P[a, b] * h[b]
                Ph[a] = v
                s += h[a] * v
            for a in range(n):
                gain[a] = Ph[a] / s
            # Joseph form (I - g h) P (I - g h)^T + r g g^T, expanded: P - g Ph^T - Ph g^T +
            # (h P h + r) g g^T, with Ph = P h (P symmetric)
            for a in range(n):
                for b in range(n):
                    P[a, b] = P[a, b] - gain[a] * Ph[b] - Ph[a] * gain[b] + s * gain[a] * gain[b]
        for a in range(n):
            for b in range(a + 1, n):
                v = 0.5 * (P[a, b] + P[b, a])
                P[a, b] = v
                P[b, a] = v
        out[k] = P


def block_transitions(
    arc: ObservationArc, n_parameters: int = 0, parameter_spacecraft: Sequence[int] = ()
) -> np.ndarray:
    """Return ``(K, n, n)`` ``Phi(t_k, t_{k-1})`` of the stacked state (block diagonal per
    spacecraft) followed by ``n_parameters`` constant parameters (identity), each dynamic one
    (``parameter_spacecraft``, :func:`posterior_crlb`) with its spacecraft's Cr column."""
    steps = arc.step_transitions()
    return _transitions(arc, steps, n_parameters, parameter_spacecraft, 0, steps.shape[1])


def _transitions(
    arc: ObservationArc,
    steps: np.ndarray,
    n_parameters: int,
    parameter_spacecraft: Sequence[int],
    lo: int,
    hi: int,
) -> np.ndarray:
    """Intervals ``lo .. hi - 1`` of :func:`block_transitions`."""
    out = _block_diagonal(steps[:, lo:hi], n_parameters)
    coupled = [(q, s) for q, s in enumerate(parameter_spacecraft) if s >= 0]
    if coupled and arc.parameter_steps is None:
        raise ValueError("dynamic parameters need an arc linearised with their columns")
    n_dyn = 6 * steps.shape[0]
    for q, s in coupled:
        out[:, 6 * s : 6 * s + 6, n_dyn + q] = arc.parameter_steps[s, lo:hi]
    return out


def _block_diagonal(step: np.ndarray, n_parameters: int) -> np.ndarray:
    """``(K, n, n)`` from per-spacecraft ``(n_sc, K, 6, 6)`` blocks and ``n_parameters``
    identity rows."""
    n_sc, K = step.shape[:2]
    n = 6 * n_sc + n_parameters
    out = np.zeros((K, n, n))
    for s in range(n_sc):
        out[:, 6 * s : 6 * s + 6, 6 * s : 6 * s + 6] = step[s]
    idx = np.arange(6 * n_sc, n)
    out[:, idx, idx] = 1.0
    return out


def augmented_partials(arc: ObservationArc, parameter_partials: np.ndarray | None) -> np.ndarray:
    """Return ``(K, m, n + p)``: the arc's partials, then the partials of each observable with
    respect to the parameters, constant ``(m, p)`` (a bias: 1) or per epoch ``(K, m, p)`` (a
    clock drift on a range: t)."""
    if parameter_partials is None:
        return arc.partials
    Hp = np.asarray(parameter_partials, dtype=float)
    K, m = arc.partials.shape[:2]
    if Hp.ndim == 2:
        Hp = np.broadcast_to(Hp, (K, *Hp.shape))
    if Hp.shape[:2] != (K, m):
        raise ValueError(f"parameter partials of shape {Hp.shape}, expected (m, p) or (K, m, p)")
    return np.concatenate([arc.partials, Hp], axis=-1)


def posterior_crlb(
    arc: ObservationArc,
    *,
    initial_covariance: np.ndarray,
    process_noise: np.ndarray | None = None,
    parameter_partials: np.ndarray | None = None,
    parameter_names: Sequence[str] = (),
    measured: np.ndarray | None = None,
    parameter_spacecraft: Sequence[int] = (),
) -> CrlbResult:
    """Return the posterior CRLB along the arc's truth, with the arc's STMs and noise.

    Parameters
    ----------
    arc
        The linearised model (analysis/observability.py).
    initial_covariance
        ``(n + p, n + p)`` covariance of the initial estimation error (states, then
        parameters), SI.
    process_noise
        ``(n + p, n + p)`` or ``(K, n + p, n + p)`` ``Q_k``, SI, or None.
    parameter_partials
        ``(m, p)`` or ``(K, m, p)`` partials of each observable with respect to constant
        parameters (e.g. 1 for an additive bias, t for a clock drift on a range), or None.
    parameter_names
        ``(p,)`` names of the parameters.
    measured
        ``(K, m)`` bool to restrict the measurements (e.g. a tracking schedule); combined with
        ``arc.available``.
    parameter_spacecraft
        ``(p,)``: for a dynamic parameter (a spacecraft's Cr) the index of its spacecraft, whose
        rows of the transition get the arc's Cr column (``arc.parameter_steps``; the filter's
        ``Phi = (I + E) D``, estimation/time_update.py); -1 for a constant measurement
        parameter. ``()``: none is dynamic.
    """
    p = 0 if parameter_partials is None else np.shape(parameter_partials)[-1]
    use = arc.available if measured is None else arc.available & np.asarray(measured, bool)
    steps = arc.step_transitions()
    n = 6 * steps.shape[0] + p
    return _recursion(
        lambda lo, hi: _transitions(arc, steps, p, parameter_spacecraft, lo, hi),
        steps.shape[1],
        n,
        augmented_partials(arc, parameter_partials),
        arc.sigma**2,
        initial_covariance,
        process_noise,
        measured=use,
        t_s=arc.t_s,
        state_names=arc.state_names + tuple(parameter_names),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class FilterEfficiency:
    """How close a filter comes to the bound after ``after_day`` (one spacecraft).

    Attributes
    ----------
    position, velocity : float
        ``sqrt(mean over runs and epochs t >= after_s of |e|^2) / sqrt(mean over the same
        epochs of trace CRLB)``, 3-D: the campaign's arc RMS error (analysis/statistics.py)
        over the arc RMS of the bound. 1 is an efficient filter; below 1 only by Monte Carlo
        sampling.
    position_standard_error, velocity_standard_error : float
        1-sigma sampling error of those ratios over the runs (delta method on the mean over
        runs of each run's mean squared error).
    position_bound_after_m, velocity_bound_after_m_s : float
        The denominators: the bound's arc RMS, m and m/s.
    """

    position: float
    velocity: float
    position_standard_error: float
    velocity_standard_error: float
    position_bound_after_m: float
    velocity_bound_after_m_s: float


def _ratio(mean_square: np.ndarray, bound: float) -> tuple[float, float]:
    """Return ``sqrt(mean_i a_i) / bound`` and its standard error, ``a_i = mean_square[i]``
    run ``i``'s mean of ``|e|^2`` over the statistics arc; runs with NaN (diverged) are left
    out."""
    a = np.asarray(mean_square, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0 or not bound > 0:
        return float("nan"), float("nan")
    mean = float(np.mean(a))
    ratio = np.sqrt(mean) / bound
    se = 0.5 * ratio * float(np.std(a, ddof=1)) / np.sqrt(a.size) / mean if a.size > 1 else np.nan
    return float(ratio), float(se)


def filter_efficiency(
    t_s: np.ndarray,
    errors: np.ndarray,
    position_bound_m: np.ndarray,
    velocity_bound_m_s: np.ndarray,
    after_s: float,
) -> FilterEfficiency:
    """Return the filter efficiency of one spacecraft.

    Parameters
    ----------
    t_s
        ``(T,)`` epochs, s.
    errors
        ``(n_runs, T, 6)`` estimate minus truth of the spacecraft, m and m/s.
    position_bound_m, velocity_bound_m_s
        ``(T,)`` ``sqrt(trace)`` of the spacecraft's CRLB position and velocity blocks.
    after_s
        Start of the statistics arc, s.

    Notes
    -----
    The same as :func:`summarise_efficiency` of an EfficiencyAccumulator (analysis/
    accumulate.py) fed with these runs in any chunks.
    """
    acc = EfficiencyAccumulator(t_s, after_s).add(errors)
    return summarise_efficiency(acc, position_bound_m, velocity_bound_m_s)


def summarise_efficiency(
    acc: EfficiencyAccumulator, position_bound_m: np.ndarray, velocity_bound_m_s: np.ndarray
) -> FilterEfficiency:
    """Return the filter efficiency of one spacecraft from its accumulated runs.

    Parameters
    ----------
    acc
        Each run's mean squared error after ``acc.after_s`` (m^2, m^2/s^2).
    position_bound_m, velocity_bound_m_s
        ``(T,)`` ``sqrt(trace)`` of the spacecraft's CRLB position and velocity blocks, at the
        epochs ``acc.t_s``.
    """
    after = acc.t_s >= acc.after_s
    pos_bound = arc_rms(position_bound_m, after)
    vel_bound = arc_rms(velocity_bound_m_s, after)
    pos, pos_se = _ratio(acc.position.values(), pos_bound)
    vel, vel_se = _ratio(acc.velocity.values(), vel_bound)
    return FilterEfficiency(
        position=pos,
        velocity=vel,
        position_standard_error=pos_se,
        velocity_standard_error=vel_se,
        position_bound_after_m=pos_bound,
        velocity_bound_after_m_s=vel_bound,
    )
