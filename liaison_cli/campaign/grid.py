"""The filter's time grid: one common step of every observable's cadence, integer strides.

A campaign whose links measure at 45 s, 60 s and 90 s runs its filter on the grid of their
greatest common divisor, 15 s, and takes each observable every ``cadence / step`` grid points
(3, 4 and 6): exactly ``duration / cadence`` measurements of each, counted in integers. (The
grid used to step by the shortest cadence and keep ``mod(t, cadence) < 1e-3``, which gave the
60 s link of that campaign one measurement in three, with no warning: issue 11.)

Cadences are floats in seconds, so "integer multiple" holds within :data:`CADENCE_RTOL`
(relative): a cadence within 1e-9 of a multiple of the step is taken as that multiple, and its
epochs are the grid's (off by at most 1e-9 of each epoch from the cadence's own). A set of
cadences with no common step of at least the shortest cadence / :data:`MAX_SUBDIVISION` (1000) is
:class:`NoCommonStepError`; the scenario layer reports it, and a step that would make the grid
exceed the epoch or memory limits (campaign/budget.py), as issues of the cadences' keys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from liaison_cli.errors import InputError
from liaison_cli.measurements.schedule import measurement_epochs

#: Relative tolerance within which a cadence counts as an integer multiple of the grid step.
CADENCE_RTOL = 1e-9

#: The finest the grid may split the shortest cadence. Within CADENCE_RTOL every ratio is
#: some fraction with a denominator of about 1 / sqrt(1e-9) = 3e4 (60 sqrt 2 / 45 is
#: 35839 / 26879), so a limit well below that is what tells commensurate cadences (45 s and
#: 60 s: 3; 60 s and 61.7 s: 600) from cadences with no common step.
MAX_SUBDIVISION = 1000


class NoCommonStepError(InputError):
    """Two cadences without a common step (``cadence_s`` and ``other_cadence_s``, s)."""

    def __init__(self, cadence_s: float, other_cadence_s: float, detail: str):
        self.cadence_s = float(cadence_s)
        self.other_cadence_s = float(other_cadence_s)
        super().__init__(
            f"cadences {cadence_s:.12g} s and {other_cadence_s:.12g} s have no common grid step: "
            f"{detail}"
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class GridStep:
    """A common step of some cadences and each cadence's stride along it.

    Attributes
    ----------
    step_s : float
        The grid step, s: the largest ``g`` with every cadence ``n g`` for an integer ``n``
        (within :data:`CADENCE_RTOL`). The shortest cadence itself when it divides the others.
    strides : tuple[int, ...]
        ``cadence / step`` of each cadence given, in their order (1 for the shortest when it
        divides the others).
    """

    step_s: float
    strides: tuple[int, ...]


def common_step(cadences_s: tuple[float, ...] | list[float]) -> GridStep:
    """Return the largest common step of ``cadences_s`` (s) and each one's integer stride.

    Each ratio to the shortest cadence is written as the fraction ``p / q`` with the smallest
    ``q`` within :data:`CADENCE_RTOL` of it (at most :data:`MAX_SUBDIVISION`); the step is the
    shortest cadence over the least common multiple of the ``q``.

    Raises
    ------
    NoCommonStepError
        When a cadence is no such fraction of the shortest, or the ``q`` together need a
        finer split than :data:`MAX_SUBDIVISION`.
    InputError
        When a cadence is not positive and finite, or none is given.
    """
    c = np.asarray(cadences_s, dtype=float)
    if c.size == 0 or not np.all(np.isfinite(c) & (c > 0)):
        raise InputError(f"cadences must be positive, finite seconds; got {list(cadences_s)!r}")
    shortest = float(c.min())
    subdivision = 1
    for cadence in np.unique(c):
        ratio = Fraction(float(cadence)) / Fraction(shortest)  # exact
        fraction = _simplest_between(ratio * (1 - _RTOL), ratio * (1 + _RTOL))
        if fraction.denominator > MAX_SUBDIVISION:
            raise NoCommonStepError(
                cadence,
                shortest,
                f"their ratio {float(ratio):.12g} is no fraction p/q with q <= "
                f"{MAX_SUBDIVISION:,} within {CADENCE_RTOL:g} relative",
            )
        subdivision = math.lcm(subdivision, fraction.denominator)
        if subdivision > MAX_SUBDIVISION:
            raise NoCommonStepError(
                cadence,
                shortest,
                f"with the other cadences the common step would be {shortest:g} s / "
                f"{subdivision:,}, finer than {shortest:g} s / {MAX_SUBDIVISION:,}",
            )
    step_s = shortest / subdivision
    strides = tuple(round(float(x) / step_s) for x in c)
    return GridStep(step_s=step_s, strides=strides)


_RTOL = Fraction(CADENCE_RTOL)


def _simplest_between(low: Fraction, high: Fraction) -> Fraction:
    """Return the fraction with the smallest denominator in ``[low, high]`` (``0 < low <=
    high``): the continued-fraction (Stern-Brocot) descent, exact in rationals. (The closest
    fraction of a bounded denominator, ``Fraction.limit_denominator``, may have a larger
    denominator than one that is close enough.)"""
    whole = math.floor(low)
    if whole == low or whole + 1 <= high:
        return Fraction(whole if whole == low else whole + 1)
    return whole + 1 / _simplest_between(1 / (high - whole), 1 / (low - whole))


def grid_epoch_count(duration_s: float, step_s: float) -> int:
    """Return the number of grid epochs ``k step_s``, ``k >= 1``, within ``duration_s`` (as
    :func:`~liaison_cli.measurements.schedule.measurement_epochs`), without building them;
    ``2**63`` ("more than any limit") for a ratio that overflows."""
    ratio = duration_s / step_s + 1e-9
    return math.floor(ratio) if math.isfinite(ratio) else 2**63


@dataclass(frozen=True, slots=True, kw_only=True)
class MeasurementGrid:
    """The filter's epochs and which of them each observable is scheduled at.

    Attributes
    ----------
    step_s : float
        Grid step, s (:func:`common_step`).
    t_s : np.ndarray
        ``(K,)`` epochs ``k step_s``, ``k = 1..K``, s since the a-priori epoch.
    strides : np.ndarray
        ``(m,)`` int64: observable ``j`` is scheduled at the grid points ``k`` that
        ``strides[j]`` divides (its cadence / step).
    """

    step_s: float
    t_s: np.ndarray
    strides: np.ndarray

    @property
    def index(self) -> np.ndarray:
        """``(K,)`` int64: the grid index ``k`` of each epoch (1-based: ``t_s = k step_s``)."""
        return np.arange(1, self.t_s.size + 1, dtype=np.int64)

    def scheduled(self) -> np.ndarray:
        """Return ``(K, m)`` bool: True where observable ``j`` is on its cadence (integer
        arithmetic: ``k mod stride_j == 0``)."""
        return self.index[:, None] % self.strides[None, :] == 0


def build_grid(duration_s: float, cadences_s: tuple[float, ...]) -> MeasurementGrid:
    """Return the grid of an arc of ``duration_s`` (s) for observables at ``cadences_s`` (s)."""
    step = common_step(cadences_s)
    return MeasurementGrid(
        step_s=step.step_s,
        t_s=measurement_epochs(duration_s, step.step_s),
        strides=np.asarray(step.strides, dtype=np.int64),
    )
