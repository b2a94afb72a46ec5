"""Campaign statistics, defined once (docs/design/statistics.md).

Definitions (``e`` errors, ``s`` filter 1-sigma, ``i`` run, ``k`` epoch; RMS series over the runs
with a value at ``k``, a failed run being NaN from its failure on; NEES, NIS and efficiency
over the ok runs):

* per-epoch 3-D RMS over runs (paper eq. "montecarlo", summed over the x, y, z components):
  ``rms_k = sqrt(mean_i sum_xyz e_{i,k}^2)``; the same for velocity, and for the sigmas
  ``sigma_rms_k = sqrt(mean_i sum_xyz s_{i,k}^2)``;
* arc value: root mean square over epochs of the per-epoch value,
  ``sqrt(mean_k rms_k^2)``, over the whole arc and over ``t >= after_day`` (paper: day 6);
* average over spacecraft: the arithmetic mean of the spacecraft values (paper Table MCtable:
  "values are averaged over two S/C");
* NEES: ``e^T P^-1 e`` per run and epoch over all ``n`` estimated states; NIS: ``nu^2 / S`` per
  scalar measurement. Their run averages at one epoch follow ``chi2(N n) / N`` and
  ``chi2(N m) / N`` for a consistent filter (Bar-Shalom, Li & Kirubarajan 2001, section 5.4);
  we report the mean after ``after_day`` against the two-sided 95 % bounds, and the fraction of
  epochs whose run average lies inside them;
* time to requirement: the first epoch from which the position and velocity RMS stay at or
  below the requirement until the end.

Every sum over runs is computed by the accumulators of analysis/accumulate.py, run after run:
the functions here on full arrays (``rms_over_runs``, ``spacecraft_summary``,
``consistency_summary``) feed them as one chunk, and ``summarise_spacecraft`` /
``summarise_consistency`` finish accumulators fed chunk by chunk by a streamed campaign, so
both give the same numbers bit for bit (docs/design/statistics.md, "Streaming").
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import special

from liaison_cli.analysis.accumulate import (
    ConsistencyAccumulator,
    RmsOverRuns,
    SpacecraftAccumulator,
)


@dataclass(frozen=True, slots=True, kw_only=True)
class SpacecraftSummary:
    """Campaign statistics of one spacecraft (analysis/statistics.py defines each)."""

    position_rms_m: float
    velocity_rms_m_s: float
    position_sigma_rms_m: float
    velocity_sigma_rms_m_s: float
    position_rms_after_m: float
    velocity_rms_after_m_s: float
    position_sigma_rms_after_m: float
    velocity_sigma_rms_after_m_s: float
    time_to_requirement_s: float  # NaN when never met (or no requirement)
    meets_requirement: bool | None  # None when no requirement applies


@dataclass(frozen=True, slots=True, kw_only=True)
class ConsistencySummary:
    """NEES and NIS averaged over runs and the arc after ``after_day``, with 95 % bounds."""

    nees_mean: float
    nees_bounds: tuple[float, float]
    nees_dof: int
    nis_mean: float
    nis_bounds: tuple[float, float]
    nees_inside: bool
    nis_inside: bool
    nees_fraction_inside: float = float("nan")  # of epochs after after_day, run average inside
    nis_fraction_inside: float = float("nan")
    #: of the (run, epoch) NEES values after after_day of the runs used, the fraction that is
    #: undefined (NaN: a covariance numerically semi-definite after a long arc without
    #: measurements, docs/design/long-arcs.md); left out of the means.
    nees_undefined_fraction: float = 0.0


def _nanmean(a: np.ndarray, axis=None) -> np.ndarray:
    """``np.nanmean`` that returns NaN for all-NaN slices without warning (every run failed)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(a, axis=axis)


def rms_over_runs(values: np.ndarray) -> np.ndarray:
    """Return ``sqrt(mean over runs of sum over the last axis of values^2)``: ``(runs, T, c)`` ->
    ``(T,)``, ignoring NaN runs (diverged).

    The runs are added one after the other (analysis/accumulate.RmsOverRuns, the same code
    as a campaign streamed in chunks of runs).
    """
    values = np.asarray(values)
    return RmsOverRuns(values.shape[1:-1]).add(values).series()


def arc_rms(per_epoch: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Return ``sqrt(mean_k per_epoch_k^2)`` over the epochs in ``mask`` (all by default)."""
    v = np.asarray(per_epoch, dtype=float)
    if mask is not None:
        v = v[mask]
    v = v[np.isfinite(v)]
    return float(np.sqrt(np.mean(v**2))) if v.size else float("nan")


def time_to_requirement_s(
    t_s: np.ndarray,
    position_rms_m: np.ndarray,
    velocity_rms_m_s: np.ndarray,
    position_m: float,
    velocity_m_s: float,
) -> float:
    """Return the first epoch from which both RMS stay within the requirement, s (NaN if never)."""
    ok = (position_rms_m <= position_m) & (velocity_rms_m_s <= velocity_m_s)
    if not ok[-1]:
        return float("nan")
    bad = np.flatnonzero(~ok)
    first = 0 if bad.size == 0 else bad[-1] + 1
    return float(t_s[first])


def spacecraft_summary(
    t_s: np.ndarray,
    errors: np.ndarray,
    sigmas: np.ndarray,
    after_s: float,
    requirement: tuple[float, float] | None,
) -> tuple[SpacecraftSummary, dict[str, np.ndarray]]:
    """Return the summary of one spacecraft and its per-epoch series.

    ``errors`` and ``sigmas`` are ``(runs, T, 6)`` (m, m/s) for that spacecraft; ``t_s``
    ``(T,)`` s; ``requirement`` ``(position_m, velocity_m_s)`` or None. The same as
    :func:`summarise_spacecraft` of an accumulator fed with these runs in any chunks.
    """
    acc = SpacecraftAccumulator(t_s, after_s).add(errors, sigmas)
    return summarise_spacecraft(acc, requirement)


def summarise_spacecraft(
    acc: SpacecraftAccumulator, requirement: tuple[float, float] | None
) -> tuple[SpacecraftSummary, dict[str, np.ndarray]]:
    """Return the summary of one spacecraft and its per-epoch series from its accumulated runs.

    ``requirement`` is ``(position_m, velocity_m_s)``, or None when none applies.
    """
    series = acc.series()
    t_s = acc.t_s
    after = t_s >= acc.after_s
    if requirement is None:
        t_req, meets = float("nan"), None
    else:
        t_req = time_to_requirement_s(
            t_s, series["position_rms_m"], series["velocity_rms_m_s"], *requirement
        )
        meets = bool(np.isfinite(t_req))
    summary = SpacecraftSummary(
        position_rms_m=arc_rms(series["position_rms_m"]),
        velocity_rms_m_s=arc_rms(series["velocity_rms_m_s"]),
        position_sigma_rms_m=arc_rms(series["position_sigma_rms_m"]),
        velocity_sigma_rms_m_s=arc_rms(series["velocity_sigma_rms_m_s"]),
        position_rms_after_m=arc_rms(series["position_rms_m"], after),
        velocity_rms_after_m_s=arc_rms(series["velocity_rms_m_s"], after),
        position_sigma_rms_after_m=arc_rms(series["position_sigma_rms_m"], after),
        velocity_sigma_rms_after_m_s=arc_rms(series["velocity_sigma_rms_m_s"], after),
        time_to_requirement_s=t_req,
        meets_requirement=meets,
    )
    return summary, series


def mean_summary(summaries: list[SpacecraftSummary]) -> SpacecraftSummary:
    """Return the arithmetic mean over spacecraft of each number (paper Table MCtable)."""

    def avg(name: str) -> float:
        return float(np.mean([getattr(s, name) for s in summaries]))

    meets = [s.meets_requirement for s in summaries if s.meets_requirement is not None]
    return SpacecraftSummary(
        position_rms_m=avg("position_rms_m"),
        velocity_rms_m_s=avg("velocity_rms_m_s"),
        position_sigma_rms_m=avg("position_sigma_rms_m"),
        velocity_sigma_rms_m_s=avg("velocity_sigma_rms_m_s"),
        position_rms_after_m=avg("position_rms_after_m"),
        velocity_rms_after_m_s=avg("velocity_rms_after_m_s"),
        position_sigma_rms_after_m=avg("position_sigma_rms_after_m"),
        velocity_sigma_rms_after_m_s=avg("velocity_sigma_rms_after_m_s"),
        time_to_requirement_s=float(np.nanmax([s.time_to_requirement_s for s in summaries]))
        if any(np.isfinite(s.time_to_requirement_s) for s in summaries)
        else float("nan"),
        meets_requirement=all(meets) if meets else None,
    )


def chi2_mean_bounds(
    dof_per_sample: int, n_samples: int, level: float = 0.95
) -> tuple[float, float]:
    """Two-sided bounds of the mean of ``n_samples`` chi2(dof) variables: chi2(N dof) / N."""
    alpha = 1.0 - level
    # chdtri(k, p) is the chi-square quantile at 1 - p (scipy.stats.chi2.ppf, whose module
    # takes 0.6 s to import: once per sweep worker)
    lo, hi = special.chdtri(dof_per_sample * n_samples, [1 - alpha / 2, alpha / 2])
    return float(lo / n_samples), float(hi / n_samples)


def consistency_summary(
    t_s: np.ndarray,
    measurement_t_s: np.ndarray,
    nees: np.ndarray,
    nis: np.ndarray,
    n_states: int,
    after_s: float,
    *,
    ok_runs: np.ndarray | None = None,
) -> tuple[ConsistencySummary, dict[str, np.ndarray]]:
    """Return NEES/NIS means after ``after_s`` with their 95 % bounds, and per-epoch series.

    ``nees`` is ``(runs, T)``; ``nis`` ``(runs, K, m)``; ``t_s`` ``(T,)`` and
    ``measurement_t_s`` ``(K,)`` s. Only the runs in ``ok_runs`` ``(runs,)`` bool are used (the
    runs whose status is ok); by default those whose NEES is finite at every epoch (a failed
    run is NaN from its failure on). Within the runs used, an undefined (NaN) NEES at some
    epochs is left out of the means and counted (``nees_undefined_fraction``). The same as
    :func:`summarise_consistency` of an accumulator fed with these runs in any chunks.
    """
    ok = None if ok_runs is None else np.asarray(ok_runs, bool)
    acc = ConsistencyAccumulator(t_s, measurement_t_s, n_states, after_s).add(nees, nis, ok)
    return summarise_consistency(acc)


def summarise_consistency(
    acc: ConsistencyAccumulator,
) -> tuple[ConsistencySummary, dict[str, np.ndarray]]:
    """Return NEES/NIS means after ``after_s`` with their 95 % bounds, and the per-epoch run
    averages ``nees_mean`` ``(T,)`` and ``nis_mean`` ``(K,)``, from the accumulated ok runs."""
    n_ok = acc.n_ok
    nees_k = acc.nees.mean()
    # average over runs and over the measurements present at each epoch
    count = acc.nis.count
    nis_k = acc.nis.mean()
    after, after_m = acc.after, acc.measurement_after
    n_undefined, n_after_values = acc.undefined_after()
    undefined = n_undefined / n_after_values if n_after_values else 0.0
    nees_mean = float(_nanmean(nees_k[after])) if after.any() else float("nan")
    nis_mean = float(_nanmean(nis_k[after_m])) if after_m.any() else float("nan")
    nees_bounds = chi2_mean_bounds(acc.n_states, max(n_ok, 1))
    samples = max(int(np.round(_nanmean(count[after_m]))) if after_m.any() else 1, 1)
    nis_bounds = chi2_mean_bounds(1, samples)  # runs x measurements averaged per epoch
    summary = ConsistencySummary(
        nees_mean=nees_mean,
        nees_bounds=nees_bounds,
        nees_dof=acc.n_states,
        nis_mean=nis_mean,
        nis_bounds=nis_bounds,
        nees_inside=bool(nees_bounds[0] <= nees_mean <= nees_bounds[1]),
        nis_inside=bool(nis_bounds[0] <= nis_mean <= nis_bounds[1]),
        nees_fraction_inside=_fraction_inside(nees_k[after], nees_bounds),
        nis_fraction_inside=_fraction_inside(nis_k[after_m], nis_bounds),
        nees_undefined_fraction=float(undefined),
    )
    return summary, {"nees_mean": nees_k, "nis_mean": nis_k}


def _fraction_inside(values: np.ndarray, bounds: tuple[float, float]) -> float:
    v = values[np.isfinite(values)]
    return float(np.mean((v >= bounds[0]) & (v <= bounds[1]))) if v.size else float("nan")
