"""The report of a results file: PNG figures and one Markdown file that links them with the
summary tables, drawn only from the file (a ``liaison run`` file or a ``liaison sweep`` file).

A figure whose data the file lacks is skipped, and the report says so and how to get it.
Figures are named after the paper's (Turan, Speretta & Gill 2022) where one matches: "Traj1",
"3m1run", "0_9mms1run", "100mMC", "biasest", "biascases", "obseff". Every figure of states
names their frame (``truth/states`` attribute ``frame``); an ephemeris result (GCRF) has its
trajectories drawn in GCRF and again in the instantaneous Earth-Moon rotating frame of its
ephemeris' Moon (``trajectories_rotating.png``, report/earth_moon_view.py).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from liaison_cli.campaign.result import CampaignResult
from liaison_cli.errors import EphemerisError
from liaison_cli.frames import Frame
from liaison_cli.report import figures
from liaison_cli.report.earth_moon_view import EarthMoonFrame, frame_names
from liaison_cli.report.estimate_report import write_estimate_report
from liaison_cli.results.campaign_file import StoredCampaign, read_campaign
from liaison_cli.results.estimate_file import is_estimate_file
from liaison_cli.results.observability_file import has_observability, read_observability
from liaison_cli.results.sweep_file import StoredSweep, case_group, is_sweep_file, read_sweep

_REPORT_NAME = "report.md"


@dataclass(frozen=True, slots=True, kw_only=True)
class Report:
    """What :func:`write_report` wrote.

    Attributes
    ----------
    markdown : Path
        The Markdown report.
    figures : tuple[Path, ...]
        Every PNG written, in report order.
    skipped : tuple[tuple[str, str], ...]
        ``(figure, reason)`` of each figure the file has no data for.
    """

    markdown: Path
    figures: tuple[Path, ...]
    skipped: tuple[tuple[str, str], ...]


@dataclass(slots=True)
class _Writer:
    """Collects the Markdown lines and writes the PNGs (under ``root``, in ``directory``)."""

    root: Path
    dpi: int
    directory: Path
    level: str = "###"
    case: str = ""  # ", case <name>" while a sweep case's figures are drawn
    lines: list[str] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    skipped: list[tuple[str, str]] = field(default_factory=list)

    def figure(self, stem: str, fig: Figure, heading: str, caption: str) -> None:
        path = figures.save_figures({stem: fig}, self.directory, dpi=self.dpi)[0]
        self.figures.append(path)
        rel = path.relative_to(self.root).as_posix()
        self.lines += [f"{self.level} {heading}", "", f"![{heading}]({rel})", "", caption, ""]

    def skip(self, name: str, reason: str) -> None:
        self.skipped.append((name + self.case, reason))
        self.lines += [f"{self.level} {name}", "", f"*Not drawn: {reason}.*", ""]


def write_report(
    results_path: str | Path, directory: str | Path | None = None, *, dpi: int = figures.DPI
) -> Report:
    """Write the figures and the Markdown report of a results file, and return what was written.

    Parameters
    ----------
    results_path : str | Path
        A results file from ``liaison run`` or ``liaison sweep``.
    directory : str | Path, optional
        Where to write (created); default ``<results stem>_report/`` next to the file.
    dpi : int
        Resolution of the PNGs (the figures are 11 x 6 in).

    Raises
    ------
    LiaisonError
        When the file is not a liaison results or sweep file.
    """
    results_path = Path(results_path)
    directory = (
        Path(directory) if directory else results_path.with_name(results_path.stem + "_report")
    )
    directory.mkdir(parents=True, exist_ok=True)
    if is_estimate_file(results_path):  # `liaison estimate`: residuals (report/estimate_report.py)
        markdown, drawn = write_estimate_report(results_path, directory, dpi=dpi)
        return Report(markdown=markdown, figures=tuple(drawn), skipped=())
    w = _Writer(root=directory, dpi=dpi, directory=directory)
    if is_sweep_file(results_path):
        _sweep_report(w, results_path)
    else:
        stored = read_campaign(results_path)
        w.lines += [
            f"# Report: {stored.result.scenario_name}",
            "",
            _provenance(results_path, stored),
            "",
            *_summary_tables(stored.result),
        ]
        _case_figures(w, results_path, stored, prefix="", observability=True)
    _skipped_list(w)
    markdown = directory / _REPORT_NAME
    markdown.write_text("\n".join(w.lines).rstrip() + "\n", encoding="utf-8")
    return Report(markdown=markdown, figures=tuple(w.figures), skipped=tuple(w.skipped))


# --------------------------------------------------------------------------- sections


def _sweep_report(w: _Writer, path: Path) -> None:
    sweep = read_sweep(path)
    stored: dict[str, StoredCampaign] = {
        record.name: read_campaign(path, group=case_group(record.name))
        for record in sweep.cases
        if record.ok
    }
    results = {name: s.result for name, s in stored.items()}
    w.lines += [
        f"# Report: sweep {sweep.name}",
        "",
        f"From `{path.name}`: {len(sweep.cases)} case(s), mode {sweep.mode}, seeds "
        f"{sweep.seeds} (sweep seed {sweep.seed}); written by liaison {sweep.software_version} "
        f"on {sweep.created_utc}.",
        "",
        *_sweep_cases_table(sweep),
        *_comparison_table(sweep, results),
        "## Cases compared",
        "",
    ]
    strategies = {r.bias_strategy for r in results.values()}
    w.level = "###"
    if len(results) < 2:
        w.skip("Cases compared", "the file has fewer than two finished cases")
    elif len(strategies) > 1:
        w.figure(
            "bias_strategies",
            figures.plot_case_comparison(
                results, title=f"{sweep.name}: bias strategies compared, 3-D RMS over runs"
            ),
            "Bias strategies compared (paper Figure biascases)",
            "Monte Carlo RMS error (solid) and RMS 1σ (dotted) of each case over time.",
        )
    else:
        w.figure(
            "cases_compared",
            figures.plot_case_comparison(results, title=f"{sweep.name}: cases compared"),
            "Cases compared",
            "Monte Carlo RMS error (solid) and RMS 1σ (dotted) of each case over time.",
        )
    if len(strategies) <= 1:
        w.skipped.append(
            (
                "Bias strategies compared (paper Figure biascases)",
                "the cases do not differ in bias.strategy (the bias sweep, "
                "scenarios/paper/bias_sweep.yaml, draws it)",
            )
        )
    w.skipped.append(
        (
            "Observation effectiveness (paper Figure obseff)",
            "a sweep file holds no observability/ group; run `liaison observability` on a "
            "case's scenario (`liaison sweep FILE --case NAME --print-scenario`)",
        )
    )
    shared_truth = bool(stored) and _same_truth(results)
    if shared_truth:  # the axes did not change the trajectories: draw them once
        _trajectories_figure(w, next(iter(stored.values())), path, shared=True)
    for name, s in stored.items():
        w.lines += [f"## Case {name}", "", *_summary_tables(s.result, level="###")]
        _case_figures(
            w,
            path,
            s,
            prefix=_slug(name) + "/",
            observability=False,
            trajectories=not shared_truth,
            case=name,
        )
    for record in sweep.cases:
        if not record.ok:
            w.lines += [f"## Case {record.name}: FAILED", "", "```", record.error, "```", ""]


def _case_figures(
    w: _Writer,
    path: Path,
    stored: StoredCampaign,
    *,
    prefix: str,
    observability: bool,
    trajectories: bool = True,
    case: str = "",
) -> None:
    result = stored.result
    frame = stored.state_reference.frame
    w.directory = w.root / prefix
    w.level = "####" if prefix else "###"
    w.case = f", case {case}" if case else ""
    w.lines += [f"{w.level[:-1]} Figures", ""]
    if trajectories:
        _trajectories_figure(w, stored, path)
    label = _one_run_label(result)
    run = figures.first_ok_run(result)
    for name in result.spacecraft:
        w.figure(
            f"estimation_error_{_slug(name)}",
            figures.plot_estimation_error(result, name, run=run, frame=frame),
            f"Estimation error of run {run}, {name}{label}",
            "Magnitude of the error of each state against the filter's 3σ (log scale), "
            f"components in the {frame_names(frame)[1]}.",
        )
    w.figure(
        "rms_error_sigma",
        figures.plot_rms_error_and_sigma(result, frame=frame),
        "Monte Carlo RMS error and RMS 1σ (paper Figure 100mMC)",
        f"3-D RMS over the {result.n_runs} runs at each epoch.",
    )
    if figures.estimated_parameters(result):
        w.figure(
            "bias_estimation",
            figures.plot_bias_estimation(result, run=run),
            "Bias estimation error (paper Figure biasest)",
            f"Run {run} with ±3σ, and the Monte Carlo RMS error and RMS 1σ.",
        )
    else:
        w.skip(
            "Bias estimation error (paper Figure biasest)",
            f"the filter estimated no bias (bias.strategy is {result.bias_strategy})",
        )
    w.figure(
        "consistency",
        figures.plot_consistency(result),
        "NEES and NIS with 95 % bounds",
        "Run averages at each epoch against the chi-square bounds of a consistent filter.",
    )
    if getattr(result, "crlb_sigmas", None) is not None:
        w.figure(
            "filter_efficiency",
            figures.plot_filter_efficiency(result),
            "Filter efficiency against the posterior CRLB",
            "RMS error, filter RMS 1σ and the Cramér-Rao bound (3-D).",
        )
    else:
        w.skip(
            "Filter efficiency against the posterior CRLB",
            "the file holds no Cramér-Rao bound (estimation/crlb_sigmas)",
        )
    if observability:
        _observability_figure(w, path)
    w.directory = w.root
    w.level = "###"
    w.case = ""


def _trajectories_figure(
    w: _Writer, stored: StoredCampaign, path: Path, *, shared: bool = False
) -> None:
    """The trajectories in the states' frame; an inertial result's also in the Earth-Moon
    rotating frame of its ephemeris' Moon (skipped, with the reason, when that ephemeris
    cannot be loaded)."""
    system = stored.resolved_parameters.get("system", {})
    frame = stored.state_reference.frame
    same = " (the same in every case)." if shared else "."
    if frame is Frame.EM_ROTATING:
        moon_x = None
        if "mass_ratio" in system and "length_unit_m" in system:
            moon_x = (1.0 - system["mass_ratio"]) * system["length_unit_m"]
        w.figure(
            "trajectories",
            figures.plot_trajectories(stored.result, moon_x_m=moon_x),
            "Trajectories (paper Figure Traj1)",
            "Reference trajectories of the spacecraft in the Earth-Moon rotating frame" + same,
        )
        return
    earth_moon, reason = None, ""
    if frame is Frame.EARTH_CENTRED_INERTIAL:
        try:
            earth_moon = EarthMoonFrame.from_resolved(
                stored.resolved_parameters, stored.result.t_s, near=path
            )
        except EphemerisError as exc:
            reason = f"the ephemeris of the Earth-Moon frame cannot be loaded: {exc}"
        except KeyError as exc:
            reason = f"the resolved parameters lack {exc} of the ephemeris model (system/)"
    else:
        reason = f"no Earth-Moon mapping of states in the {frame.value} frame"
    long = frame_names(frame)[1]
    w.figure(
        "trajectories",
        figures.plot_trajectories(
            stored.result,
            frame=frame,
            moon_states_m=None if earth_moon is None else earth_moon.moon_m,
        ),
        f"Trajectories in {frame_names(frame)[0]}",
        f"Reference trajectories of the spacecraft in the {long}"
        + (", the Moon's track in grey" if earth_moon is not None else "")
        + same,
    )
    name = "Trajectories in the Earth-Moon rotating frame (paper Figure Traj1)"
    if earth_moon is None:
        w.skip(name, reason)
        return
    w.figure(
        "trajectories_rotating",
        figures.plot_trajectories_rotating(stored.result, earth_moon),
        name,
        f"The same trajectories in the instantaneous Earth-Moon rotating frame of the "
        f"{earth_moon.ephemeris} Moon at each stored epoch (x Earth->Moon, z along the Moon's "
        "orbital angular momentum, barycentric; lengths in Earth-Moon distances times l*): "
        "frames.geocentric_to_synodic, the mapping of the OEM export" + same,
    )


def _observability_figure(w: _Writer, path: Path) -> None:
    name = "Observation effectiveness (paper Figure obseff)"
    if not has_observability(path):
        w.skip(
            name,
            f"the file has no observability/ group (add one with `liaison observability "
            f"SCENARIO --output {path.name}`)",
        )
        return
    stored = read_observability(path)  # a damaged group is an error (exit 2), not "absent"
    d = stored.datasets
    keys = (
        "effectiveness/t_s",
        "effectiveness/position_instantaneous",
        "effectiveness/position_cumulative",
        "spacecraft",
    )
    if not all(k in d for k in keys):
        w.skip(name, "the observability/ group has no position effectiveness")
        return
    w.figure(
        "observation_effectiveness",
        figures.plot_observation_effectiveness(
            d["effectiveness/t_s"],
            d["effectiveness/position_instantaneous"],
            d["effectiveness/position_cumulative"],
            tuple(str(v) for v in d["spacecraft"]),
            title=f"Observation effectiveness on the position states ({stored.normalisation}, "
            f"{stored.crlb_prior} prior)",
        ),
        name,
        f"Condition number of the whole-arc Gramian {stored.condition_number:.4g}, "
        f"unobservability index {stored.unobservability_index:.4g}; most to least observable: "
        f"{', '.join(stored.ranking)}.",
    )


# --------------------------------------------------------------------------- tables


def _fmt(value: float, scale: float, unit: str) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value * scale:.4g} {unit}"


def _cell(whole: float, after: float, scale: float, unit: str) -> str:
    return f"{_fmt(whole, scale, unit)} ({_fmt(after, scale, unit)})"


def _summary_tables(result: CampaignResult, level: str = "##") -> list[str]:
    s = result.summary
    lines = [
        f"{level} Summary (paper Table MCtable layout)",
        "",
        f"RMS over the {result.n_runs} runs (3-D, per epoch), then RMS over the epochs of the "
        f"whole arc; in parentheses after day {s.after_day:g}. Bias strategy "
        f"{result.bias_strategy}; seed {result.seed}; {s.diverged_runs} diverged run(s).",
        "",
        "| | position RMS error | position RMS 1σ | velocity RMS error | velocity RMS 1σ "
        "| requirement |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name, sc in [*s.spacecraft.items(), ("mean of spacecraft", s.mean)]:
        req = {None: "-", True: "met", False: "NOT met"}[sc.meets_requirement]
        if sc.meets_requirement:
            req += f" from day {sc.time_to_requirement_s / 86400.0:.2f}"
        lines.append(
            f"| {name} | {_cell(sc.position_rms_m, sc.position_rms_after_m, 1.0, 'm')} "
            f"| {_cell(sc.position_sigma_rms_m, sc.position_sigma_rms_after_m, 1.0, 'm')} "
            f"| {_cell(sc.velocity_rms_m_s, sc.velocity_rms_after_m_s, 1e3, 'mm/s')} "
            f"| {_cell(sc.velocity_sigma_rms_m_s, sc.velocity_sigma_rms_after_m_s, 1e3, 'mm/s')} "
            f"| {req} |"
        )
    c = s.consistency
    lines += [
        "",
        f"Consistency after day {s.after_day:g}: NEES mean {c.nees_mean:.3f} (95 % bounds "
        f"{c.nees_bounds[0]:.3f}-{c.nees_bounds[1]:.3f}, {c.nees_dof} states, "
        f"{'inside' if c.nees_inside else 'outside'}); NIS mean {c.nis_mean:.3f} "
        f"({c.nis_bounds[0]:.3f}-{c.nis_bounds[1]:.3f}, {'inside' if c.nis_inside else 'outside'}"
        ").",
    ]
    units = dict(zip(result.state_names, result.state_units, strict=True))
    for name, value in s.bias_error_rms.items():
        lines.append(
            f"RMS error of the estimated {name} after day {s.after_day:g}: "
            f"{_fmt(value, 1.0, units.get(name, '')).removesuffix(' 1')}."
        )
    efficiency = getattr(s, "filter_efficiency", None) or {}
    if efficiency:
        lines += [
            "",
            f"Filter efficiency after day {s.after_day:g} (RMS error / posterior CRLB; 1 is "
            "efficient; ± the Monte Carlo standard error):",
            "",
            "| spacecraft | position | velocity | position CRLB | velocity CRLB |",
            "| --- | --- | --- | --- | --- |",
        ]
        for name, e in efficiency.items():
            lines.append(
                f"| {name} | {e.position:.3f} ± {e.position_standard_error:.3f} "
                f"| {e.velocity:.3f} ± {e.velocity_standard_error:.3f} "
                f"| {_fmt(e.position_bound_after_m, 1.0, 'm')} "
                f"| {_fmt(e.velocity_bound_after_m_s, 1e3, 'mm/s')} |"
            )
    return [*lines, "", *_measurement_lines(s), *_warning_lines(s)]


def _span(start_s: float, stop_s: float) -> str:
    return f"day {start_s / 86400.0:.2f}-{stop_s / 86400.0:.2f}"


def _measurement_lines(summary) -> list[str]:
    """Where each observable's measurements went (summary.availability; absent from files
    that do not store it)."""
    availability = getattr(summary, "availability", None) or {}
    if not availability:
        return []
    lines = [
        "Measurements taken and lost (each epoch counted under the first cause: tracking "
        "windows, then occultation, then link closure):",
        "",
        "| observable | epochs | measured | outside windows | occulted | link not closing "
        "| closure outages |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, a in availability.items():
        closure = a.link_closure
        spans = ", ".join(_span(*span) for span in closure.spans_s[:5])
        if len(closure.spans_s) > 5:
            spans += f", ... ({len(closure.spans_s)} in all)"
        lines.append(
            f"| {name} | {a.scheduled_epochs} | {a.measured_epochs} "
            f"| {a.tracking_windows.epochs} | {a.occultation.epochs} "
            f"({a.occultation.intervals} intervals) | {closure.epochs} "
            f"({closure.lost_s / 86400.0:.2f} days) | {closure.intervals}"
            f"{': ' + spans if spans else ''} |"
        )
    return [*lines, ""]


def _warning_lines(summary) -> list[str]:
    """The campaign's warnings (summary.warnings): regions left, impacts."""
    warnings = getattr(summary, "warnings", None) or ()
    if not warnings:
        return []
    lines = ["**Warnings** (docs/design/long-arcs.md gives the rule):", ""]
    return [*lines, *(f"- {w.message}." for w in warnings), ""]


def _sweep_cases_table(sweep: StoredSweep) -> list[str]:
    lines = [
        "## Cases",
        "",
        "| case | status | runs | seed | overrides |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in sweep.cases:
        overrides = "; ".join(f"`{k}` = `{v}`" for k, v in r.overrides.items())
        lines.append(f"| {r.name} | {r.status} | {r.n_runs} | {r.seed} | {overrides} |")
    return [*lines, ""]


def _comparison_table(sweep: StoredSweep, results: Mapping[str, CampaignResult]) -> list[str]:
    after = {r.summary.after_day for r in results.values()}
    after_text = f"after day {next(iter(after)):g}" if len(after) == 1 else "after after_day"
    lines = [
        "## Summary across cases (paper Table MCtable layout)",
        "",
        f"RMS over runs, averaged over the spacecraft; whole arc ({after_text}).",
        "",
        "| case | position RMS error | position RMS 1σ | velocity RMS error | velocity RMS 1σ "
        "| NEES mean | diverged |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for record in sweep.cases:
        if record.name not in results:
            lines.append(f"| {record.name} | FAILED | | | | | |")
            continue
        s = results[record.name].summary
        m = s.mean
        lines.append(
            f"| {record.name} | {_cell(m.position_rms_m, m.position_rms_after_m, 1.0, 'm')} "
            f"| {_cell(m.position_sigma_rms_m, m.position_sigma_rms_after_m, 1.0, 'm')} "
            f"| {_cell(m.velocity_rms_m_s, m.velocity_rms_after_m_s, 1e3, 'mm/s')} "
            f"| {_cell(m.velocity_sigma_rms_m_s, m.velocity_sigma_rms_after_m_s, 1e3, 'mm/s')} "
            f"| {s.consistency.nees_mean:.3g} | {s.diverged_runs} |"
        )
    return [*lines, ""]


def _skipped_list(w: _Writer) -> None:
    if not w.skipped:
        return
    w.lines += ["## Figures not drawn", ""]
    w.lines += [f"- {name}: {reason}." for name, reason in w.skipped]
    w.lines.append("")


# --------------------------------------------------------------------------- helpers


def _provenance(path: Path, stored: StoredCampaign) -> str:
    return (
        f"From `{path.name}`, written by liaison {stored.software_version} on "
        f"{stored.created_utc}; per-run series stored every "
        f"{stored.store_every_s or 0:g} s (0: every epoch)."
    )


def _one_run_label(result: CampaignResult) -> str:
    kinds = {name.rsplit(".", 1)[-1] for name in result.observable_names}
    if kinds == {"range"}:
        return " (range only: paper Figure 3m1run)"
    if kinds == {"range_rate"}:
        return " (range-rate only: paper Figure 0_9mms1run)"
    return ""


def _same_truth(results: Mapping[str, CampaignResult]) -> bool:
    values = list(results.values())
    return all(
        r.truth_states.shape == values[0].truth_states.shape
        and np.array_equal(r.truth_states, values[0].truth_states)
        for r in values[1:]
    )


def _slug(name: str) -> str:
    """Return ``name`` usable as a file or directory name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "case"


__all__ = ["Report", "write_report"]
