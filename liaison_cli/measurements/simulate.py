"""Simulated crosslink measurements: truth observables plus constant bias plus white noise,
one independent random stream per Monte Carlo run.

Randomness follows ARCHITECTURE.md: one ``numpy.random.SeedSequence`` per campaign, spawned
per run, so run ``i`` gets the same noise whatever the batch size, chunking or number of
workers, and can be rerun alone.
"""

from __future__ import annotations

import numpy as np

from liaison_cli.errors import InputError
from liaison_cli.measurements.observables import Observable, ObservableSpec, predict

__all__ = ["Observable", "ObservableSpec", "run_seeds", "simulate_measurements", "true_observables"]


def run_seeds(seed: int, n_runs: int) -> list[np.random.SeedSequence]:
    """Return the per-run seed sequences of a campaign: ``SeedSequence(seed).spawn(n_runs)``."""
    return np.random.SeedSequence(seed).spawn(n_runs)


def true_observables(
    specs: list[ObservableSpec] | tuple[ObservableSpec, ...],
    states_si: np.ndarray,
    *,
    frame_rate_rad_s: float = 0.0,
) -> np.ndarray:
    """Return the noise-free observables ``(n_epochs, n_obs)`` (m or m/s).

    Parameters
    ----------
    states_si
        ``(n_spacecraft, n_epochs, 6)`` truth states at the measurement epochs, m and m/s.
    frame_rate_rad_s
        Rotation rate of the states' frame (light-time model only), rad/s.

    Notes
    -----
    Each observable is its spec's model in the one measurement kernel
    (measurements/kernels.py): the light-time range where ``spec.light_time``.
    """
    x = np.asarray(states_si, dtype=float)
    columns = [predict(spec, x, frame_rate_rad_s=frame_rate_rad_s).value for spec in specs]
    return np.stack(columns, axis=-1)


def simulate_measurements(
    truth: np.ndarray,
    sigma: np.ndarray,
    bias: np.ndarray,
    available: np.ndarray,
    seeds: list[np.random.SeedSequence],
) -> np.ndarray:
    """Return measurements ``(n_runs, n_epochs, n_obs)``: truth + bias + sigma * N(0, 1).

    Parameters
    ----------
    truth
        ``(n_epochs, n_obs)`` noise-free observables (:func:`true_observables`).
    sigma
        ``(n_epochs, n_obs)`` or ``(n_obs,)`` 1-sigma noise, same units as ``truth``
        (a per-epoch sigma carries the distance-dependent link budget).
    bias
        ``(n_runs, n_obs)`` or ``(n_obs,)`` constant bias per run, same units.
    available
        ``(n_epochs, n_obs)`` False where there is no measurement (tracking windows,
        occultation): NaN there.
    seeds
        One SeedSequence per run (:func:`run_seeds`); run ``i``'s noise depends on ``seeds[i]``
        only.
    """
    truth = np.asarray(truth, dtype=float)
    n_epochs, n_obs = truth.shape
    sigma = np.broadcast_to(np.asarray(sigma, dtype=float), truth.shape)
    bias = np.broadcast_to(np.asarray(bias, dtype=float), (len(seeds), n_obs))
    if np.any(sigma < 0) or not np.all(np.isfinite(sigma)):
        raise InputError("sigma must be finite and >= 0")
    # One generator per run is the point (reproducible per run); the arrays inside are batched.
    noise = np.stack([np.random.default_rng(s).standard_normal((n_epochs, n_obs)) for s in seeds])
    y = truth[None] + bias[:, None, :] + sigma[None] * noise
    return np.where(np.asarray(available, dtype=bool)[None], y, np.nan)
