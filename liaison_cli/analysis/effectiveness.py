"""Observation effectiveness: how much of each state's variance the measurements remove, per
measurement epoch and cumulatively, and the tracking windows that remove the most for a daily
tracking budget.

Definitions (docs/design/observability.md, with the literature they come from), for state ``i``
and the covariance recursion of analysis/crlb.py (``P^-_k`` before and ``P^+_k`` after the
measurements at ``t_k``; ``Pbar_k`` the a-priori covariance propagated with no measurement):

* instantaneous effectiveness ``e_ki = 1 - P^+_k,ii / P^-_k,ii``: the fractional variance
  reduction of the measurements at ``t_k`` (for one scalar measurement, the squared correlation
  coefficient between state ``i`` and the predicted measurement); 0 without a measurement;
* cumulative effectiveness ``E_ki = 1 - P^+_k,ii / Pbar_k,ii``: the fraction of the variance
  all measurements up to ``t_k`` have removed;
* a spacecraft's position (velocity) effectiveness uses the traces of its 3x3 blocks instead
  of one diagonal entry.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from liaison_cli.analysis.arc import (
    ObservationArc,
)
from liaison_cli.analysis.crlb import CrlbResult, augmented_partials, block_transitions
from liaison_cli.errors import InputError


@dataclass(frozen=True, slots=True, kw_only=True)
class ObservationEffectiveness:
    """Variances before and after each epoch's measurements, and without any measurement.

    Attributes
    ----------
    t_s : np.ndarray
        ``(K,)`` measurement epochs, s.
    state_names : tuple[str, ...]
        ``(n,)`` the dynamical states.
    predicted_variance, posterior_variance, unmeasured_variance : np.ndarray
        ``(K, n)`` ``P^-_k,ii``, ``P^+_k,ii`` and ``Pbar_k,ii`` (m^2, (m/s)^2).
    """

    t_s: np.ndarray
    state_names: tuple[str, ...]
    predicted_variance: np.ndarray
    posterior_variance: np.ndarray
    unmeasured_variance: np.ndarray

    @property
    def instantaneous(self) -> np.ndarray:
        """``(K, n)`` ``1 - P^+_ii / P^-_ii`` of each epoch's measurements (dimensionless)."""
        return _reduction(self.posterior_variance, self.predicted_variance)

    @property
    def cumulative(self) -> np.ndarray:
        """``(K, n)`` ``1 - P^+_ii / Pbar_ii``: the variance removed by all data so far."""
        return _reduction(self.posterior_variance, self.unmeasured_variance)

    def spacecraft(self, n_spacecraft: int, *, cumulative: bool) -> tuple[np.ndarray, np.ndarray]:
        """Return position and velocity effectiveness ``(n_spacecraft, K)`` from the traces of
        each spacecraft's 3x3 blocks (instantaneous, or cumulative)."""
        reference = self.unmeasured_variance if cumulative else self.predicted_variance

        def traces(var: np.ndarray) -> np.ndarray:
            return var[:, : 6 * n_spacecraft].reshape(-1, n_spacecraft, 2, 3).sum(axis=-1)

        e = _reduction(traces(self.posterior_variance), traces(reference))
        return e[..., 0].T, e[..., 1].T


def _congruence(T: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Return ``T P_c T^T`` for a batch ``P`` ``(C, n, n)`` as two matrix products (BLAS)."""
    C, n, _ = P.shape
    TP = (T @ P.transpose(1, 0, 2).reshape(n, C * n)).reshape(n, C, n).transpose(1, 0, 2)
    return (TP.reshape(C * n, n) @ T.T).reshape(C, n, n)


def _reduction(after: np.ndarray, before: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 1.0 - after / before
    return np.where(before > 0, np.clip(out, 0.0, 1.0), 0.0)


def observation_effectiveness(crlb: CrlbResult, n_states: int) -> ObservationEffectiveness:
    """Return the effectiveness of the measurements of a covariance recursion (analysis/crlb.py)
    for its first ``n_states`` (dynamical) states."""
    posterior = np.diagonal(crlb.covariance[1:], axis1=-2, axis2=-1)[:, :n_states]
    return ObservationEffectiveness(
        t_s=crlb.t_s[1:].copy(),
        state_names=crlb.state_names[:n_states],
        predicted_variance=crlb.predicted_variance[:, :n_states].copy(),
        posterior_variance=posterior.copy(),
        unmeasured_variance=crlb.unmeasured_variance[1:, :n_states].copy(),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackingWindow:
    """The recommended tracking window of one day.

    Attributes
    ----------
    day : int
        Day index from the epoch (day 0 is ``[0, 86400 s)``).
    start_s, stop_s : float
        The window, s since the epoch; its measurements are those at ``start_s < t <= stop_s``.
    n_measurements : int
        Scalar measurements inside it.
    effectiveness : float
        The window's score: mean over the dynamical states of ``1 - P_ii / Pbar_ii`` at the
        day's end, ``Pbar`` with no tracking that day (dimensionless, 0 to 1).
    position_bound_m, velocity_bound_m_s : tuple[float, ...]
        Per spacecraft, ``sqrt(trace)`` of the bound's position and velocity blocks at the
        day's end with the windows chosen so far, m and m/s.
    """

    day: int
    start_s: float
    stop_s: float
    n_measurements: int
    effectiveness: float
    position_bound_m: tuple[float, ...]
    velocity_bound_m_s: tuple[float, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackingPlan:
    """Recommended windows for a daily tracking budget (:func:`recommend_tracking_windows`).

    Attributes
    ----------
    budget_s, day_s, step_s : float
        Tracking per day, the day length and the spacing of candidate starts, s.
    windows : tuple[TrackingWindow, ...]
        One per day of the arc, in order.
    measured : np.ndarray
        ``(K, m)`` bool: the measurements the plan keeps (inside a window and available).
    """

    budget_s: float
    day_s: float
    step_s: float
    windows: tuple[TrackingWindow, ...]
    measured: np.ndarray


def recommend_tracking_windows(
    arc: ObservationArc,
    *,
    budget_s: float,
    initial_covariance: np.ndarray,
    process_noise: np.ndarray | None = None,
    parameter_partials: np.ndarray | None = None,
    step_s: float = 600.0,
    day_s: float = 86_400.0,
    parameter_spacecraft: Sequence[int] = (),
) -> TrackingPlan:
    """Return the contiguous window of ``budget_s`` per day whose measurements are most
    effective, chosen day by day.

    For day ``d``, every candidate window ``[s, s + budget_s]`` inside the day, with ``s`` on a
    grid of ``step_s`` from the day's start, is scored by its effectiveness at the day's end
    (:class:`TrackingWindow`), starting from the bound left by the windows chosen for days
    ``0 .. d-1``; the best is kept (greedy, one day at a time). A last day shorter than the
    budget is tracked whole.

    Parameters
    ----------
    arc
        The linearised model (analysis/observability.py); ``arc.available`` still applies.
    budget_s
        Tracking time per day, s (``0 < budget_s <= day_s``).
    initial_covariance, process_noise, parameter_partials, parameter_spacecraft
        As for :func:`liaison_cli.analysis.crlb.posterior_crlb`.
    step_s
        Spacing of candidate window starts, s.
    day_s
        Length of a planning day, s.

    Notes
    -----
    The candidates of a day are one batch: per epoch, one ``(C, n, n)`` predict and a masked
    update, C about ``(day_s - budget_s) / step_s``; about 1 s for the paper's arc.
    """
    if not 0.0 < budget_s <= day_s:
        raise InputError(
            f"budget_s must be in (0, {day_s:g}] s per day, got {budget_s!r}; "
            "give the daily tracking time, e.g. 14400 s for 4 h"
        )
    if not step_s > 0.0:
        raise InputError(f"step_s must be positive, got {step_s!r}")
    p = 0 if parameter_partials is None else np.shape(parameter_partials)[-1]
    Phi = block_transitions(arc, p, parameter_spacecraft)
    H = augmented_partials(arc, parameter_partials)
    var = arc.sigma**2
    n_dyn, n_sc = arc.n_states, len(arc.spacecraft)
    n = Phi.shape[-1]
    Q = None if process_noise is None else np.asarray(process_noise, dtype=float)
    t0 = arc.t_s[0]
    t_meas = arc.t_s[1:]
    measured = np.zeros_like(arc.available)
    P = np.array(initial_covariance, dtype=float)
    # Work in units of the a-priori sigmas: SI mixes 1e6 m^2 and 1e-4 (m/s)^2, and the batched
    # update below would lose the small entries to the rounding of the large ones.
    D = np.sqrt(np.diag(P))
    D[~(D > 0)] = 1.0
    Phi = Phi * D[None, None, :] / D[None, :, None]
    H = H * D
    P = P / np.outer(D, D)
    if Q is not None:
        Q = Q / np.outer(D, D)
    windows = []
    n_days = int(np.ceil((t_meas[-1] - t0) / day_s - 1e-9)) if t_meas.size else 0
    eye = np.eye(n)
    for day in range(n_days):
        day_start, day_end = t0 + day * day_s, min(t0 + (day + 1) * day_s, arc.t_s[-1])
        ks = np.flatnonzero((t_meas > day_start) & (t_meas <= day_end + 1e-9))
        if ks.size == 0:
            continue
        starts = np.arange(day_start, day_end - budget_s + 1e-9, step_s)
        if starts.size == 0:  # a last day shorter than the budget: track all of it
            starts, stops = np.array([day_start]), np.array([day_end])
        else:
            stops = starts + budget_s
        C = starts.size
        # Until the day's first available measurement every candidate holds the same
        # covariance: propagate one (a day without any, e.g. the link not closing, is all
        # prefix), then the batch of candidates.
        measured_k = ks[arc.available[ks].any(axis=1)]
        first_measured = measured_k[0] if measured_k.size else ks[-1] + 1
        Pc = P[None].copy()
        P_free = P.copy()
        for k in ks:
            if k == first_measured:
                Pc = np.broadcast_to(Pc, (C, n, n)).copy()
            Pc = _congruence(Phi[k], Pc)
            P_free = Phi[k] @ P_free @ Phi[k].T
            if Q is not None:
                Qk = Q[k] if Q.ndim == 3 else Q
                Pc += Qk
                P_free += Qk
            if k < first_measured:
                continue
            inside = np.flatnonzero((t_meas[k] > starts) & (t_meas[k] <= stops + 1e-9))
            if inside.size == 0:
                continue
            Pi = Pc[inside]
            for j in np.flatnonzero(arc.available[k]):
                # Joseph form, as analysis/crlb.py: the expanded P - P h h^T P / s loses 1e-5
                # of the bound over a few days of an LPF-like orbit
                h, r = H[k, j], var[k, j]
                Ph = Pi @ h  # (c, n)
                gain = Ph / (Ph @ h + r)[:, None]
                A = eye - gain[:, :, None] * h[None, None, :]
                Pi = A @ Pi @ np.swapaxes(A, -1, -2) + r * gain[:, :, None] * gain[:, None, :]
            Pc[inside] = Pi
        Pc = np.broadcast_to(0.5 * (Pc + np.swapaxes(Pc, -1, -2)), (C, n, n))
        free = np.diag(P_free)[:n_dyn]
        score = np.mean(
            _reduction(np.diagonal(Pc, axis1=-2, axis2=-1)[:, :n_dyn], free[None]), axis=1
        )
        best = int(np.argmax(score))
        P = Pc[best]
        chosen = (t_meas > starts[best]) & (t_meas <= stops[best] + 1e-9)
        measured[chosen] = arc.available[chosen]
        variance = np.clip(np.diag(P) * D**2, 0.0, None)[:n_dyn]
        blocks = variance.reshape(n_sc, 2, 3).sum(axis=-1)
        windows.append(
            TrackingWindow(
                day=day,
                start_s=float(starts[best]),
                stop_s=float(stops[best]),
                n_measurements=int(measured[chosen].sum()),
                effectiveness=float(score[best]),
                position_bound_m=tuple(float(v) for v in np.sqrt(blocks[:, 0])),
                velocity_bound_m_s=tuple(float(v) for v in np.sqrt(blocks[:, 1])),
            )
        )
    return TrackingPlan(
        budget_s=float(budget_s),
        day_s=float(day_s),
        step_s=float(step_s),
        windows=tuple(windows),
        measured=measured,
    )
