"""Figures of a campaign, one function each, built on ``matplotlib.figure.Figure`` (no pyplot).

Every figure reads a :class:`~liaison_cli.campaign.result.CampaignResult` (in memory, or read
back from a results file) and never re-runs physics: axis labels with units, days on the time
axis, log scales where errors span decades, sized for a laptop screen (11 x 6 in at 120 dpi,
1320 x 720 pixels). Paper figures are named after the labels of Turan, Speretta & Gill (2022).

State layout (``CampaignResult.state_names``): six states per spacecraft, x, y, z (m) then vx,
vy, vz (m/s), in the dynamics' frame (the results file's ``truth/states`` attribute ``frame``:
the Earth-Moon rotating frame of the CRTBP, GCRF for the ephemeris model), then the estimated
parameters (biases). A figure of states takes that ``frame`` and names it in its labels; an
inertial result's trajectories are also drawn in the instantaneous Earth-Moon rotating frame
(:func:`plot_trajectories_rotating`, report/earth_moon_view.py: the ephemeris' Moon at each
epoch, the only thing a figure computes beyond the file's arrays).

Long arcs: every statistic is computed on all epochs, but a time series of more than
``MAX_PLOT_POINTS`` epochs is drawn at every j-th epoch (and the last), and the figure's title
says so ("every 27th of 525,601 epochs drawn"): a year at 60 s would otherwise send half a
million points per line to the renderer for a 1320-pixel-wide figure.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from liaison_cli.analysis.statistics import chi2_mean_bounds, consistency_summary, rms_over_runs
from liaison_cli.campaign.result import STATUS_OK, CampaignResult
from liaison_cli.frames import Frame
from liaison_cli.report.earth_moon_view import EarthMoonFrame, frame_names

_DAY_S = 86400.0
#: Figure size, in, and resolution, dpi, of every figure: 1320 x 720 pixels.
FIGSIZE_IN = (11.0, 6.0)
DPI = 120
_AXES = ("x", "y", "z")
#: (slice of the spacecraft's 6 states, scale to the plotted unit, unit, quantity)
_BLOCKS = ((slice(0, 3), 1.0, "m", "position"), (slice(3, 6), 1e3, "mm/s", "velocity"))


#: Most epochs of one time series drawn; more are drawn at every j-th epoch (module docstring).
MAX_PLOT_POINTS = 20_000


def _figure() -> Figure:
    return Figure(figsize=FIGSIZE_IN, layout="constrained")


def plot_stride(n_epochs: int, max_points: int | None = None) -> int:
    """Return ``j``: draw every j-th of ``n_epochs`` epochs so that at most about
    ``max_points`` (default ``MAX_PLOT_POINTS``) are drawn (1 when they all fit)."""
    limit = MAX_PLOT_POINTS if max_points is None else max_points
    return max(1, -(-int(n_epochs) // int(limit)))


def _drawn(n_epochs: int, stride: int) -> np.ndarray:
    """Indices drawn: every ``stride``-th epoch, and the last."""
    idx = np.arange(0, n_epochs, stride)
    if n_epochs and idx[-1] != n_epochs - 1:
        idx = np.append(idx, n_epochs - 1)
    return idx


def _stride_note(n_epochs: int, stride: int) -> str:
    """The title suffix of a decimated figure ("" when every epoch is drawn)."""
    if stride == 1:
        return ""
    return f" (every {_ordinal(stride)} of {n_epochs:,} epochs drawn)"


def _ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _days(t_s: np.ndarray) -> np.ndarray:
    return np.asarray(t_s, dtype=float) / _DAY_S


def _finish_time_axis(ax, t_s: np.ndarray) -> None:
    ax.set_xlim(0.0, float(t_s[-1]) / _DAY_S)
    ax.grid(True, which="both", alpha=0.3)


def plot_rms_error_and_sigma(result: CampaignResult, *, frame: Frame = Frame.EM_ROTATING) -> Figure:
    """Return the Monte Carlo 3-D RMS error and RMS 1-sigma over time, per spacecraft.

    Position (m) and velocity (mm/s), log scale; paper Figure "100mMC" (and the RMS panels of
    "3m1run"). The RMS is over the runs that did not fail, summed over x, y, z of ``frame``
    (the states' frame, named in the title: a velocity error differs between a rotating and an
    inertial frame) (analysis/statistics.py).
    """
    fig = _figure()
    axes = fig.subplots(2, len(result.spacecraft), sharex=True, squeeze=False)
    stride = plot_stride(len(result.t_s))
    idx = _drawn(len(result.t_s), stride)
    t_day = _days(result.t_s[idx])
    for s, name in enumerate(result.spacecraft):
        error_rms, sigma_rms = _rms_series(result, s, idx)
        for row, (_, scale, unit, label) in enumerate(_BLOCKS):
            ax = axes[row, s]
            ax.semilogy(t_day, error_rms[row] * scale, label="RMS error")
            ax.semilogy(t_day, sigma_rms[row] * scale, "--", label="RMS 1-sigma")
            ax.set_ylabel(f"{name} {label} [{unit}]")
            _finish_time_axis(ax, result.t_s)
            if row == 1:
                ax.set_xlabel("time [days]")
            if row == 0 and s == 0:
                ax.legend()
    fig.suptitle(
        f"{result.scenario_name}: {result.n_runs}-run Monte Carlo, 3-D RMS over runs; "
        f"components: {frame_names(frame)[1]}" + _stride_note(len(result.t_s), stride)
    )
    return fig


def _rms_series(
    result: CampaignResult, s: int, idx: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The position and velocity RMS error and RMS 1-sigma of spacecraft ``s`` at epochs
    ``idx``: the series the campaign accumulated over every run when it has them (a streamed
    campaign keeps no run), else computed from the runs held (a results file read back)."""
    series = result.rms_series.get(result.spacecraft[s])
    if series:
        return (
            (series["position_rms_m"][idx], series["velocity_rms_m_s"][idx]),
            (series["position_sigma_rms_m"][idx], series["velocity_sigma_rms_m_s"][idx]),
        )
    e = result.errors[:, idx, 6 * s : 6 * s + 6]
    sig = result.sigmas[:, idx, 6 * s : 6 * s + 6]
    return (
        tuple(rms_over_runs(e[..., sl]) for sl, _, _, _ in _BLOCKS),
        tuple(rms_over_runs(sig[..., sl]) for sl, _, _, _ in _BLOCKS),
    )


def plot_trajectories(
    result: CampaignResult,
    *,
    moon_x_m: float | None = None,
    frame: Frame = Frame.EM_ROTATING,
    moon_states_m: np.ndarray | None = None,
) -> Figure:
    """Return the reference trajectories in the states' frame: x-y, x-z and y-z projections.

    Paper Figure "Traj1" (there in the rotating frame, nondimensional units; here in 1000 km).

    Parameters
    ----------
    result : CampaignResult
    moon_x_m : float, optional
        The Moon's x in the rotating frame, m (``(1 - mu) l*``), marked when given (a rotating
        ``frame``).
    frame : Frame
        Frame of ``result.truth_states`` (the results file's ``truth/states`` ``frame``):
        ``EM_ROTATING`` (CRTBP, barycentric) or ``EARTH_CENTRED_INERTIAL`` (ephemeris, GCRF).
    moon_states_m : np.ndarray, optional
        ``(T, 3+)`` the Moon's geocentric positions at ``result.t_s`` (an inertial ``frame``):
        its track over the arc is drawn, with a dot at ``t = 0``.
    """
    n_epochs = result.truth_states.shape[1]
    stride = plot_stride(n_epochs)
    idx = _drawn(n_epochs, stride)
    bodies: list[tuple[str, np.ndarray]] = []
    short, long = frame_names(frame)
    if Frame(frame) is Frame.EM_ROTATING:
        if moon_x_m is not None:
            bodies.append(("Moon", np.array([[moon_x_m, 0.0, 0.0]])))
        where = f", {long}; dots: initial states"
    else:
        if moon_states_m is not None:
            bodies.append(("Moon", np.asarray(moon_states_m)[idx, :3]))
        where = f" in {long}\norigin the Earth; dots: initial states" + (
            "; grey: the Moon's track, its dot at t = 0" if moon_states_m is not None else ""
        )
    days = float(result.t_s[-1]) / _DAY_S
    return _projections(
        result.truth_states[:, idx, :3],
        result.spacecraft,
        bodies,
        axis_prefix="" if Frame(frame) is Frame.EM_ROTATING else f"{short} ",
        title=f"Reference trajectories over {days:g} days{where}" + _stride_note(n_epochs, stride),
    )


def plot_trajectories_rotating(result: CampaignResult, earth_moon: EarthMoonFrame) -> Figure:
    """Return an inertial (GCRF) result's reference trajectories in the instantaneous
    Earth-Moon rotating frame of the ephemeris' Moon (report/earth_moon_view.py): x-y, x-z and
    y-z projections, barycentric, in units of the Earth-Moon distance times ``l*`` (1000 km),
    the Moon marked at ``(1 - mu) l*``.

    Parameters
    ----------
    result : CampaignResult
        Its ``truth_states`` geocentric inertial, at ``earth_moon.t_s``.
    earth_moon : EarthMoonFrame
    """
    n_epochs = result.truth_states.shape[1]
    if len(earth_moon.t_s) != n_epochs:
        raise ValueError(
            f"the Earth-Moon frame is at {len(earth_moon.t_s)} epochs, the trajectories at "
            f"{n_epochs}"
        )
    stride = plot_stride(n_epochs)
    idx = _drawn(n_epochs, stride)
    rotating = earth_moon.rotating_states_m(result.truth_states)
    days = float(result.t_s[-1]) / _DAY_S
    return _projections(
        rotating[:, idx, :3],
        result.spacecraft,
        [("Moon", earth_moon.moon_rotating_m[None, :])],
        axis_prefix="rotating ",
        title=(
            f"Reference trajectories over {days:g} days in the Earth-Moon rotating frame "
            f"(instantaneous, {earth_moon.ephemeris} Moon; barycentric)\nx Earth->Moon, z the "
            "Moon's orbital angular momentum; lengths: Earth-Moon distances x l* "
            f"({earth_moon.length_unit_m / 1e3:,.0f} km); dots: initial states"
            + _stride_note(n_epochs, stride)
        ),
    )


def _projections(
    positions_m: np.ndarray,
    names: tuple[str, ...],
    bodies: list[tuple[str, np.ndarray]],
    *,
    axis_prefix: str,
    title: str,
) -> Figure:
    """The x-y, x-z and y-z projections of ``(n_sc, n, 3)`` positions (m, drawn in 1000 km),
    a dot at each first; ``bodies``: ``(label, (1, 3) place or (n, 3) track)`` in grey."""
    fig = _figure()
    panels = fig.subplots(1, 3)
    scale = 1e-6  # m -> 1000 km
    pairs = ((0, 1), (0, 2), (1, 2))
    for s, name in enumerate(names):
        r = np.asarray(positions_m[s]) * scale
        for ax, (a, b) in zip(panels, pairs, strict=True):
            (line,) = ax.plot(r[:, a], r[:, b], label=name, lw=1.2)
            ax.plot(r[0, a], r[0, b], "o", color=line.get_color(), ms=5)
    for ax, (a, b) in zip(panels, pairs, strict=True):
        for label, where in bodies:
            p = np.asarray(where) * scale
            if len(p) > 1:
                ax.plot(p[:, a], p[:, b], "-", color="0.6", lw=0.8)
            ax.plot(p[0, a], p[0, b], "o", color="0.45", ms=8, label=label)
        ax.set_xlabel(f"{axis_prefix}{_AXES[a]} [1000 km]")
        ax.set_ylabel(f"{axis_prefix}{_AXES[b]} [1000 km]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    panels[0].legend(loc="best")
    fig.suptitle(title)
    return fig


def first_ok_run(result: CampaignResult) -> int:
    """Return the index of the first run whose status is ok (0 if every run failed)."""
    ok = np.flatnonzero(np.asarray(result.status) == STATUS_OK)
    return int(ok[0]) if ok.size else 0


def plot_estimation_error(
    result: CampaignResult,
    spacecraft: str,
    *,
    run: int | None = None,
    frame: Frame = Frame.EM_ROTATING,
) -> Figure:
    """Return one run's estimation error against its 3-sigma envelope, per state of a spacecraft.

    Rows x, y, z; columns position (m) and velocity (mm/s). Log scale, since the errors fall by
    three decades over the arc: the magnitude of the error is drawn against the filter's
    3-sigma, so a consistent filter keeps the solid line under the dashed one (about 99.7 % of
    the time); the sign of the error is in the results file. Paper Figures "3m1run" (range
    only) and "0_9mms1run" (range-rate only).

    Parameters
    ----------
    result : CampaignResult
    spacecraft : str
        One of ``result.spacecraft``.
    run : int, optional
        The run shown (default: the first run that did not fail).
    frame : Frame
        Frame of the states' components (the results file's ``truth/states`` ``frame``),
        named on the axes and in the title.
    """
    s = result.spacecraft.index(spacecraft)
    short, long = frame_names(frame)
    run = first_ok_run(result) if run is None else run
    fig = _figure()
    axes = fig.subplots(3, 2, sharex=True)
    stride = plot_stride(len(result.t_s))
    idx = _drawn(len(result.t_s), stride)
    t_day = _days(result.t_s[idx])
    for col, (sl, scale, unit, label) in enumerate(_BLOCKS):
        block = slice(6 * s + sl.start, 6 * s + sl.stop)
        e = np.abs(result.errors[run, idx, block]) * scale
        sig3 = 3.0 * result.sigmas[run, idx, block] * scale
        for row in range(3):
            ax = axes[row, col]
            ax.semilogy(t_day, e[:, row], lw=0.9, color="C0", label="|error|")
            ax.semilogy(t_day, sig3[:, row], "--", lw=1.2, color="C3", label="3σ")
            positive = e[:, row][e[:, row] > 0]
            if positive.size:  # keep the axis on the envelope: zero crossings dip far down
                ax.set_ylim(
                    bottom=max(float(np.nanmin(sig3[:, row])) / 30.0, float(np.nanmin(positive)))
                )
            ax.set_ylabel(f"{short} {_AXES[row]} [{unit}]")
            _finish_time_axis(ax, result.t_s)
            if row == 0:
                ax.set_title(f"{spacecraft} {label}")
            if row == 2:
                ax.set_xlabel("time [days]")
    axes[0, 0].legend(loc="upper right")
    fig.suptitle(
        f"{result.scenario_name}: run {run}, estimation error magnitude and 3σ envelope, "
        f"{spacecraft}; components: {long}" + _stride_note(len(result.t_s), stride)
    )
    return fig


def estimated_parameters(result: CampaignResult) -> tuple[int, ...]:
    """Return the state indices of the estimated parameters (after the spacecraft states)."""
    return tuple(range(6 * len(result.spacecraft), len(result.state_names)))


def plot_bias_estimation(result: CampaignResult, *, run: int | None = None) -> Figure:
    """Return the estimation error of each estimated bias: one run with +-3 sigma, and the
    Monte Carlo RMS error and RMS 1-sigma (log scale). Paper Figure "biasest".

    Raises
    ------
    ValueError
        When the campaign estimated no parameter.
    """
    params = estimated_parameters(result)
    if not params:
        raise ValueError("the campaign estimated no bias (bias.strategy is not 'estimated')")
    run = first_ok_run(result) if run is None else run
    fig = _figure()
    axes = fig.subplots(2, len(params), sharex=True, squeeze=False)
    stride = plot_stride(len(result.t_s))
    idx = _drawn(len(result.t_s), stride)
    t_day = _days(result.t_s[idx])
    for col, p in enumerate(params):
        name, unit = result.state_names[p], result.state_units[p]
        shown = "" if unit == "1" else f" {unit}"  # a Cr is dimensionless
        label = "" if unit == "1" else f" [{unit}]"
        e, sig = result.errors[:, idx, p], result.sigmas[:, idx, p]
        ax = axes[0, col]
        ax.plot(t_day, e[run], lw=1.0, label=f"run {run} error")
        ax.plot(t_day, 3 * sig[run], "--", color="C3", lw=1.0, label="±3σ")
        ax.plot(t_day, -3 * sig[run], "--", color="C3", lw=1.0)
        ax.set_ylabel(f"{name} error{label}")
        observable = name.removesuffix(".bias")
        true = None
        if name in result.parameter_names:
            true = result.true_parameters[:, result.parameter_names.index(name)]
        elif observable in result.observable_names:
            true = result.true_bias[:, result.observable_names.index(observable)]
        if true is not None:
            ax.set_title(f"{name}: true value {np.mean(true):.4g}{shown} (mean over runs)")
        ax.legend(loc="upper right")
        _finish_time_axis(ax, result.t_s)
        ax = axes[1, col]
        ax.semilogy(t_day, rms_over_runs(e[..., None]), label="RMS error")
        ax.semilogy(t_day, rms_over_runs(sig[..., None]), "--", label="RMS 1σ")
        ax.set_ylabel(f"{name} RMS{label}")
        ax.set_xlabel("time [days]")
        ax.legend(loc="upper right")
        _finish_time_axis(ax, result.t_s)
    fig.suptitle(
        f"{result.scenario_name}: {_parameter_kind(params, result)} estimation error "
        f"({result.n_runs} runs)" + _stride_note(len(result.t_s), stride)
    )
    return fig


def _parameter_kind(params: list[int], result: CampaignResult) -> str:
    """``bias`` when every estimated parameter is a bias (paper Figure "biasest"), else
    ``parameter`` (clocks, a spacecraft's Cr)."""
    names = [result.state_names[p] for p in params]
    return "bias" if all(n.endswith(".bias") for n in names) else "parameter"


def plot_case_comparison(results: Mapping[str, CampaignResult], *, title: str) -> Figure:
    """Return the Monte Carlo 3-D RMS error of several cases over time, per spacecraft.

    Rows position (m) and velocity (mm/s), one column per spacecraft, one colour per case
    (solid RMS error, dotted RMS 1-sigma), log scale. Paper Figure "biascases" when the cases
    are the bias strategies.
    """
    names: list[str] = []
    for result in results.values():
        names += [n for n in result.spacecraft if n not in names]
    fig = _figure()
    axes = fig.subplots(2, len(names), sharex=True, squeeze=False)
    t_end = max(float(r.t_s[-1]) for r in results.values())
    strides = []
    for c, (case, result) in enumerate(results.items()):
        stride = plot_stride(len(result.t_s))
        strides.append((len(result.t_s), stride))
        idx = _drawn(len(result.t_s), stride)
        t_day = _days(result.t_s[idx])
        for col, name in enumerate(names):
            if name not in result.spacecraft:
                continue
            s = result.spacecraft.index(name)
            for row, (sl, scale, unit, label) in enumerate(_BLOCKS):
                block = slice(6 * s + sl.start, 6 * s + sl.stop)
                ax = axes[row, col]
                color = f"C{c % 10}"
                ax.semilogy(
                    t_day,
                    rms_over_runs(result.errors[:, idx, block]) * scale,
                    color=color,
                    lw=1.2,
                    label=case,
                )
                ax.semilogy(
                    t_day,
                    rms_over_runs(result.sigmas[:, idx, block]) * scale,
                    ":",
                    color=color,
                    lw=1.0,
                )
                ax.set_ylabel(f"{name} {label} RMS [{unit}]")
    for ax in axes.flat:
        ax.set_xlim(0.0, t_end / _DAY_S)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [days]")
    axes[0, 0].legend(loc="upper right", title="solid: RMS error\ndotted: RMS 1σ")
    fig.suptitle(title + _stride_note(*max(strides, key=lambda x: x[1])) if strides else title)
    return fig


def plot_consistency(result: CampaignResult) -> Figure:
    """Return NEES and NIS averaged over runs at each epoch, with their 95 % chi-square bounds.

    NEES over all ``n`` estimated states at the stored epochs (bounds of ``chi2(N n) / N``, N
    the runs that did not fail); NIS of the scalar measurements at every measurement epoch
    (bounds of ``chi2(N m_k) / (N m_k)``, m_k the measurements at the epoch). Log scale.
    A consistent filter stays inside about 95 % of the time.
    """
    after_s = result.summary.after_day * _DAY_S
    ok = np.asarray(result.status) == STATUS_OK
    summary, series = consistency_summary(
        result.t_s,
        result.measurement_t_s,
        result.nees,
        result.nis,
        len(result.state_names),
        after_s,
        ok_runs=ok,
    )
    n_ok = max(int(ok.sum()), 1)
    fig = _figure()
    ax_nees, ax_nis = fig.subplots(2, 1, sharex=True)
    n = len(result.state_names)
    stride = plot_stride(len(result.t_s))
    idx = _drawn(len(result.t_s), stride)
    ax_nees.semilogy(
        _days(result.t_s[idx]), series["nees_mean"][idx], lw=1.0, label="mean over runs"
    )
    lo, hi = chi2_mean_bounds(n, n_ok)
    ax_nees.axhspan(lo, hi, color="C2", alpha=0.2, label=f"95 % bounds ({lo:.3g}-{hi:.3g})")
    ax_nees.axhline(n, color="C2", lw=0.8)
    ax_nees.set_ylabel(f"NEES ({n} states) [-]")
    ax_nees.legend(loc="upper right")
    count = np.sum(np.isfinite(result.nis[ok]), axis=(0, 2))
    m_per_run = np.maximum(np.round(count / n_ok), 1)
    per_epoch = series["nis_mean"]
    stride_m = plot_stride(len(result.measurement_t_s))
    idx_m = _drawn(len(result.measurement_t_s), stride_m)
    t_meas = _days(result.measurement_t_s[idx_m])
    ax_nis.semilogy(t_meas, per_epoch[idx_m], ".", ms=1.5, alpha=0.6, label="mean over runs")
    lo_nis, hi_nis = zip(
        *(chi2_mean_bounds(1, int(n_ok * m)) for m in np.unique(m_per_run)), strict=True
    )
    lo_nis, hi_nis = min(lo_nis), max(hi_nis)
    ax_nis.axhspan(
        lo_nis, hi_nis, color="C2", alpha=0.2, label=f"95 % bounds ({lo_nis:.3g}-{hi_nis:.3g})"
    )
    ax_nis.axhline(1.0, color="C2", lw=0.8)
    ax_nis.set_ylabel("NIS (per scalar measurement) [-]")
    ax_nis.set_xlabel("time [days]")
    ax_nis.legend(loc="upper right")
    for ax in (ax_nees, ax_nis):
        _finish_time_axis(ax, result.t_s)
    drawn = ""
    if stride > 1 or stride_m > 1:
        drawn = (
            f"\nNEES{_stride_note(len(result.t_s), stride) or ' (every epoch drawn)'}, "
            f"NIS{_stride_note(len(result.measurement_t_s), stride_m) or ' (every epoch drawn)'}"
        )
    fig.suptitle(
        f"{result.scenario_name}: consistency over {n_ok} runs; after day "
        f"{result.summary.after_day:g}: NEES {summary.nees_mean:.3g} "
        f"({'inside' if summary.nees_inside else 'outside'}), NIS {summary.nis_mean:.3g} "
        f"({'inside' if summary.nis_inside else 'outside'})" + drawn
    )
    return fig


def plot_filter_efficiency(result: CampaignResult) -> Figure:
    """Return the Monte Carlo RMS error beside the posterior Cramér-Rao bound, per spacecraft.

    Rows position (m) and velocity (mm/s): RMS error, RMS 1-sigma of the filter and the CRLB
    1-sigma (3-D: root sum of squares of the three components), log scale; the title gives
    the filter efficiency (RMS error / CRLB after ``after_day``) of the summary.

    Raises
    ------
    ValueError
        When the result holds no CRLB (``crlb_sigmas`` is None).
    """
    bound = getattr(result, "crlb_sigmas", None)
    if bound is None:
        raise ValueError("the results hold no Cramér-Rao bound (estimation/crlb_sigmas)")
    fig = _figure()
    axes = fig.subplots(2, len(result.spacecraft), sharex=True, squeeze=False)
    stride = plot_stride(len(result.t_s))
    idx = _drawn(len(result.t_s), stride)
    t_day = _days(result.t_s[idx])
    efficiency = getattr(result.summary, "filter_efficiency", {}) or {}
    for s, name in enumerate(result.spacecraft):
        for row, (sl, scale, unit, label) in enumerate(_BLOCKS):
            block = slice(6 * s + sl.start, 6 * s + sl.stop)
            ax = axes[row, s]
            e, sig = result.errors[:, idx, block], result.sigmas[:, idx, block]
            ax.semilogy(t_day, rms_over_runs(e) * scale, label="RMS error")
            ax.semilogy(t_day, rms_over_runs(sig) * scale, "--", label="filter RMS 1σ")
            crlb = np.sqrt(np.sum(np.asarray(bound)[idx, block] ** 2, axis=-1)) * scale
            ax.semilogy(t_day, crlb, "k:", lw=1.5, label="CRLB 1σ")
            ax.set_ylabel(f"{name} {label} [{unit}]")
            _finish_time_axis(ax, result.t_s)
            if name in efficiency:
                value = getattr(efficiency[name], label)
                ax.set_title(
                    f"{name} {label}: RMS error / CRLB after day "
                    f"{result.summary.after_day:g} = {value:.3f}"
                )
            if row == 1:
                ax.set_xlabel("time [days]")
    axes[0, 0].legend(loc="upper right")
    fig.suptitle(
        f"{result.scenario_name}: filter efficiency against the posterior CRLB"
        + _stride_note(len(result.t_s), stride)
    )
    return fig


def plot_observation_effectiveness(
    t_s: np.ndarray,
    instantaneous: np.ndarray,
    cumulative: np.ndarray,
    spacecraft: tuple[str, ...],
    *,
    title: str = "",
) -> Figure:
    """Return the observation effectiveness on each spacecraft's position over time.

    Paper Figure "obseff". The quantities are those of ``analysis/effectiveness.py``: the
    instantaneous effectiveness ``1 - P+/P-`` (the fraction of the position variance one
    epoch's measurements remove; traces of the 3x3 position blocks), drawn as dots, and the
    cumulative effectiveness ``1 - P+/Pbar`` (the fraction all measurements so far have
    removed, against the a-priori covariance propagated without any), drawn as a line.

    Parameters
    ----------
    t_s : np.ndarray
        ``(K,)`` measurement epochs, s.
    instantaneous, cumulative : np.ndarray
        ``(n_spacecraft, K)`` effectiveness of each spacecraft's position, dimensionless.
    spacecraft : tuple[str, ...]
        Names, in row order.
    title : str
    """
    instantaneous = np.asarray(instantaneous, dtype=float)
    cumulative = np.asarray(cumulative, dtype=float)
    fig = _figure()
    axes = fig.subplots(len(spacecraft), 1, sharex=True, squeeze=False)[:, 0]
    stride = plot_stride(len(t_s))
    idx = _drawn(len(t_s), stride)
    t_day = _days(np.asarray(t_s)[idx])
    instantaneous, cumulative = instantaneous[:, idx], cumulative[:, idx]
    for s, name in enumerate(spacecraft):
        ax = axes[s]
        measured = instantaneous[s] > 0  # 0: no measurement at that epoch
        ax.semilogy(
            t_day[measured],
            instantaneous[s, measured],
            ".",
            ms=1.5,
            alpha=0.6,
            label="instantaneous (each epoch's measurements)",
        )
        ax.semilogy(
            t_day,
            1.0 - cumulative[s],
            lw=1.5,
            color="C3",
            label="1 - cumulative (variance fraction left)",
        )
        ax.set_ylabel(f"{name} position\neffectiveness [-]")
        _finish_time_axis(ax, t_s)
        ax.legend(loc="lower left")
    axes[-1].set_xlabel("time [days]")
    fig.suptitle(
        (title or "Observation effectiveness on the position states")
        + _stride_note(len(t_s), stride)
    )
    return fig


def standard_figures(
    result: CampaignResult,
    *,
    frame: Frame = Frame.EM_ROTATING,
    earth_moon: EarthMoonFrame | None = None,
    moon_x_m: float | None = None,
) -> dict[str, Figure]:
    """Return the figures `liaison run` writes, by file stem: the RMS error, the trajectories
    in the states' ``frame`` and, for an inertial result with its ``earth_moon`` frame, the
    trajectories in the Earth-Moon rotating frame (``trajectories_rotating``)."""
    inertial = Frame(frame) is not Frame.EM_ROTATING
    moon = earth_moon.moon_m if inertial and earth_moon is not None else None
    figures = {
        "rms_error_sigma": plot_rms_error_and_sigma(result, frame=frame),
        "trajectories": plot_trajectories(
            result, moon_x_m=moon_x_m, frame=frame, moon_states_m=moon
        ),
    }
    if moon is not None:
        figures["trajectories_rotating"] = plot_trajectories_rotating(result, earth_moon)
    return figures


def save_figures(figures: dict[str, Figure], directory: Path, *, dpi: int = DPI) -> list[Path]:
    """Write each figure as ``directory/<stem>.png`` and return the paths."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, fig in figures.items():
        path = directory / f"{stem}.png"
        FigureCanvasAgg(fig)
        fig.savefig(path, dpi=dpi)
        paths.append(path)
    return paths


__all__ = [
    "DPI",
    "FIGSIZE_IN",
    "MAX_PLOT_POINTS",
    "estimated_parameters",
    "first_ok_run",
    "plot_bias_estimation",
    "plot_case_comparison",
    "plot_consistency",
    "plot_estimation_error",
    "plot_filter_efficiency",
    "plot_observation_effectiveness",
    "plot_rms_error_and_sigma",
    "plot_stride",
    "plot_trajectories",
    "plot_trajectories_rotating",
    "save_figures",
    "standard_figures",
]
