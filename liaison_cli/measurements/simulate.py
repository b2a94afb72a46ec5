"""Simulated crosslink measurements: truth observables plus constant bias plus white noise,
one independent random stream per Monte Carlo run.

Randomness follows ARCHITECTURE.md: one ``numpy.random.SeedSequence`` per campaign, spawned
per run, so run ``i`` gets the same noise whatever the batch size, chunking or number of
workers, and can be rerun alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from liaison_cli.errors import InputError
from liaison_cli.measurements.crosslink import (
    predict_range,
    predict_range_light_time,
    predict_range_rate,
)


class Observable(Enum):
    """What a crosslink measures (two-way)."""

    RANGE = "range"
    RANGE_RATE = "range_rate"

    @property
    def unit(self) -> str:
        return "m" if self is Observable.RANGE else "m/s"


@dataclass(frozen=True, slots=True, kw_only=True)
class ObservableSpec:
    """One observable of one link: the spacecraft indices of its ends and its model.

    Attributes
    ----------
    initiator, transponder : int
        Indices of the link's ends in the trajectory array (the initiator forms the two-way
        measurement).
    observable : Observable
    light_time : bool
        Range only: light-time corrected two-way range (crosslink.predict_range_light_time).
    """

    initiator: int
    transponder: int
    observable: Observable
    light_time: bool = False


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
    """
    x = np.asarray(states_si, dtype=float)
    columns = []
    for spec in specs:
        a, b = x[spec.initiator], x[spec.transponder]
        if spec.observable is Observable.RANGE_RATE:
            columns.append(predict_range_rate(a, b).value)
        elif spec.light_time:
            columns.append(predict_range_light_time(a, b, frame_rate_rad_s=frame_rate_rad_s).value)
        else:
            columns.append(predict_range(a, b).value)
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
