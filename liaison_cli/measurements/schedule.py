"""When measurements happen: epochs from a cadence, tracking windows, and line-of-sight
occultation of a crosslink by a spherical body, reported as gaps."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from liaison_cli.errors import InputError


@dataclass(frozen=True, slots=True)
class Gap:
    """An interval without measurements, s since the epoch (``start_s`` <= ``stop_s``)."""

    start_s: float
    stop_s: float

    @property
    def duration_s(self) -> float:
        return self.stop_s - self.start_s


def measurement_epochs(duration_s: float, cadence_s: float, *, start_s: float = 0.0) -> np.ndarray:
    """Return measurement times ``start_s + k cadence_s``, ``k >= 1``, up to ``start_s +
    duration_s`` inclusive, in s.

    The first measurement is one cadence after the start: the filter's a-priori state is the
    state at ``start_s``. A final epoch within 1e-9 s of the end counts as on the end.
    """
    if not cadence_s > 0.0:
        raise InputError(f"cadence_s must be positive, got {cadence_s!r}")
    if not duration_s >= 0.0:
        raise InputError(f"duration_s must be >= 0, got {duration_s!r}")
    n = int(np.floor(duration_s / cadence_s + 1e-9))
    return start_s + cadence_s * np.arange(1, n + 1, dtype=float)


def in_windows(t_s: np.ndarray, windows_s: Sequence[tuple[float, float]]) -> np.ndarray:
    """Return a boolean mask of the times inside any tracking window ``[start, stop]`` (s).

    An empty list of windows means tracking all the time.
    """
    t = np.asarray(t_s, dtype=float)
    if len(windows_s) == 0:
        return np.ones(t.shape, dtype=bool)
    mask = np.zeros(t.shape, dtype=bool)
    for start, stop in windows_s:
        if not stop >= start:
            raise InputError(f"tracking window must have stop >= start, got ({start}, {stop})")
        mask |= (t >= start) & (t <= stop)
    return mask


def line_of_sight_clear(
    r_initiator_m: np.ndarray, r_transponder_m: np.ndarray, centre_m: np.ndarray, radius_m: float
) -> np.ndarray:
    """Return True where the line of sight from the initiator to the transponder misses a
    sphere; positions ``(..., 3)``, m.

    The closest point of the segment to the centre is at ``s = clip(-(r_i - c).d / |d|^2, 0, 1)``
    with ``d = r_t - r_i``; the link is blocked when that point is inside the sphere.
    """
    r_i = np.asarray(r_initiator_m, dtype=float)
    r_t = np.asarray(r_transponder_m, dtype=float)
    c = np.asarray(centre_m, dtype=float)
    d = r_t - r_i
    s = np.clip(-np.sum((r_i - c) * d, axis=-1) / np.sum(d * d, axis=-1), 0.0, 1.0)
    closest = r_i + s[..., None] * d
    return np.linalg.norm(closest - c, axis=-1) > radius_m


def gaps(t_s: np.ndarray, available: np.ndarray) -> list[Gap]:
    """Return the runs of ``available == False`` as gaps from their first to last time (s)."""
    t = np.asarray(t_s, dtype=float)
    ok = np.asarray(available, dtype=bool)
    if t.shape != ok.shape or t.ndim != 1:
        raise InputError(f"t_s and available must be 1-D of one shape, got {t.shape}, {ok.shape}")
    blocked = np.concatenate([[False], ~ok, [False]])
    edges = np.flatnonzero(np.diff(blocked.astype(np.int8)))
    return [Gap(float(t[i]), float(t[j - 1])) for i, j in zip(edges[::2], edges[1::2], strict=True)]
