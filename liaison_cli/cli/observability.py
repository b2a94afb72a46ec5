"""``liaison observability``: the observability Gramian of a scenario's crosslink geometry, its
local version over sliding windows, the posterior CRLB, the observation effectiveness and the
recommended tracking windows for a daily budget."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from liaison_cli import __version__
from liaison_cli.analysis.observability import Normalisation
from liaison_cli.campaign.monte_carlo import (
    CrlbPrior,
)
from liaison_cli.campaign.observability import ObservabilityStudy, study_observability
from liaison_cli.cli import app, console
from liaison_cli.cli.units import parse_duration_s
from liaison_cli.constants import SECONDS_PER_DAY
from liaison_cli.results import check_observability_output, check_output_file, write_observability
from liaison_cli.scenario import load_default_scenario, load_scenario
from liaison_cli.scenario.assemble import assemble_campaign, campaign_parameters


@app.command()
def observability(
    scenario_path: Annotated[
        Path | None,
        typer.Argument(
            help="Scenario YAML file (default: the built-in paper baseline).",
            show_default=False,
        ),
    ] = None,
    window: Annotated[
        str | None,
        typer.Option(
            "--window",
            help="Length of the sliding windows of the local Gramian, with its unit (1d, 12h); "
            "default: observability.window_s of the scenario (1 day).",
            show_default=False,
        ),
    ] = None,
    normalisation: Annotated[
        Normalisation | None,
        typer.Option(
            "--normalisation",
            help="Scaling of states and measurements in the Gramian metrics; "
            "default: observability.normalisation (nondimensional, which reproduces the paper).",
            show_default=False,
        ),
    ] = None,
    tracking_budget: Annotated[
        str | None,
        typer.Option(
            "--tracking-budget",
            help="Tracking time per day for the recommended windows (4h, 90min), or 'none'; "
            "default: observability.tracking_budget_s (4 h).",
            show_default=False,
        ),
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help="Results file to write the observability/ group to; a file from 'liaison run' "
            "keeps its campaign (default: <scenario name>_observability.h5).",
            show_default=False,
        ),
    ] = None,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Write into an --output results file of another scenario (or replace a file "
            "that is not a results file); refused by default.",
        ),
    ] = False,
    json_output: Annotated[bool, typer.Option("--json", help="Print the results as JSON.")] = False,
) -> None:
    """Show which states the crosslink observes well and which hardly at all (Gramian SVD,
    condition number, unobservability index, ranking), how that changes over time, the
    posterior Cramér-Rao bound, and the best tracking windows for a daily budget.

    The study goes to the observability/ group of --output; a results file of the same
    scenario keeps its campaign, and one of another scenario is refused unless --force.
    """
    window_s = parse_duration_s(window, "--window")
    budget = parse_duration_s(tracking_budget, "--tracking-budget", allow_none=True)
    if isinstance(budget, float) and budget > SECONDS_PER_DAY:
        raise typer.BadParameter(
            f"expected at most 1d of tracking per day; got {tracking_budget!r}",
            param_hint="--tracking-budget",
        )
    with console.reporting_errors():
        scenario = (
            load_default_scenario() if scenario_path is None else load_scenario(scenario_path)
        )
        settings = scenario.observability
        if window_s is None:  # the scenario's (1 day by default), at most the whole arc
            window_s = settings.window_s
            if "observability.window_s" not in scenario.lines:
                window_s = min(window_s, scenario.duration_s)
        if window_s > scenario.duration_s:
            raise typer.BadParameter(
                f"expected a window no longer than the scenario ({scenario.duration_s:g} s); "
                f"got {window or f'{window_s:g} s'}",
                param_hint="--window",
            )
        setup, _ = assemble_campaign(scenario)
        path = check_output_file(output or Path(f"{scenario.name}_observability.h5"), force=force)
        check_observability_output(
            path,
            scenario_name=scenario.name,
            scenario_text=scenario.source_text,
            scenario_fingerprint=scenario.fingerprint,
            force=force,
        )
        console.announce_compilation()
        with console.stage(f"observability study of '{scenario.name}'"):
            study = study_observability(
                setup,
                normalisation=normalisation or Normalisation(settings.normalisation),
                window_s=window_s,
                window_step_s=settings.window_step_s,
                tracking_budget_s=settings.tracking_budget_s
                if budget is None
                else (None if budget == "none" else budget),
                tracking_step_s=settings.tracking_step_s,
                crlb_prior=CrlbPrior(settings.crlb_prior),
            )
        write_observability(
            path,
            study,
            scenario_text=scenario.source_text,
            resolved_parameters=campaign_parameters(scenario, setup),
            software_version=__version__,
            scenario_fingerprint=scenario.fingerprint,
            force=force,
        )
    if json_output:
        console.print_json(_json(study, path))
        return
    _print_report(study, path)


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _metrics_json(metrics) -> dict[str, Any]:
    return {
        "condition_number": _finite(metrics.condition_number),
        "unobservability_index": _finite(metrics.unobservability_index),
        "singular_values": [float(v) for v in metrics.singular_values],
        "ranking": list(metrics.ranking),
        "n_measurements": metrics.n_measurements,
        "observables": list(metrics.observable_names),
        "rank": metrics.rank,
        "rank_tolerance": metrics.rank_tolerance,
        "reason": metrics.reason or None,
    }


def _json(study: ObservabilityStudy, path: Path) -> dict[str, Any]:
    position, velocity = study.crlb.spacecraft_bounds(len(study.spacecraft))
    local = study.local
    finite_cond = [c for c in local.condition_number if math.isfinite(c)]
    record = {
        "scenario": study.scenario_name,
        "normalisation": study.normalisation.value,
        **_metrics_json(study.metrics),
        "by_observable": {k: _metrics_json(m) for k, m in study.metrics_by_observable.items()},
        "local": {
            "window_s": local.window_s,
            "step_s": local.step_s,
            "n_windows": len(local.t_start_s),
            "condition_number_min": min(finite_cond) if finite_cond else None,
            "condition_number_max": max(finite_cond) if finite_cond else None,
        },
        "crlb": {
            "prior": study.crlb_prior.value,
            "final": {
                name: {
                    "position_m": float(position[s][-1]),
                    "velocity_m_s": float(velocity[s][-1]),
                }
                for s, name in enumerate(study.spacecraft)
            },
        },
        "tracking": None,
        "output": str(path),
    }
    if study.tracking is not None:
        record["tracking"] = {
            "budget_s": study.tracking.budget_s,
            "windows": [
                {
                    "day": w.day,
                    "start_s": w.start_s,
                    "stop_s": w.stop_s,
                    "n_measurements": w.n_measurements,
                    "effectiveness": w.effectiveness,
                    "position_bound_m": dict(
                        zip(study.spacecraft, w.position_bound_m, strict=True)
                    ),
                    "velocity_bound_m_s": dict(
                        zip(study.spacecraft, w.velocity_bound_m_s, strict=True)
                    ),
                }
                for w in study.tracking.windows
            ],
        }
    return record


def _print_report(study: ObservabilityStudy, path: Path) -> None:
    m = study.metrics
    table = console.make_table(
        f"Observability Gramian of '{study.scenario_name}' ({m.n_measurements} measurements, "
        f"{study.normalisation.value}): singular values and ranking",
        ["#", "singular value", "most observable state", "|component|"],
    )
    index = {name: i for i, name in enumerate(study.state_names)}
    for i, (value, state) in enumerate(zip(m.singular_values, m.ranking, strict=True)):
        component = abs(m.right_singular_vectors[index[state], i])
        table.add_row(str(i + 1), f"{value:.4e}", state, f"{component:.3f}")
    console.print_table(table)
    metrics = [("all", m), *study.metrics_by_observable.items()]
    table = console.make_table(
        "Observability metrics",
        ["observables", "rank", "condition number", "unobservability index"],
    )
    n_states = len(study.state_names)
    for name, mm in metrics:
        table.add_row(
            name,
            f"{mm.rank} of {n_states}",
            f"{mm.condition_number:.4e}",
            f"{mm.unobservability_index:.4e}",
        )
    console.print_table(table)
    for name, mm in metrics:
        if mm.reason:  # a singular or empty Gramian: why its metrics are inf or NaN
            console.print_note(
                f"{name}: {mm.reason} (rank tolerance {mm.rank_tolerance:.3g} of the largest "
                "singular value of N)"
            )
    local = study.local
    finite = [i for i, c in enumerate(local.condition_number) if math.isfinite(c)]
    if finite:
        best = min(finite, key=lambda i: local.condition_number[i])  # NaN-safe: finite only
        finite = [local.condition_number[i] for i in finite]
        console.print_note(
            f"Local observability, {local.window_s / 3600:g} h windows every "
            f"{local.step_s / 3600:g} h: condition number {min(finite):.3e} to {max(finite):.3e}; "
            f"best window starts {_when(local.t_start_s[best])}."
        )
    position, velocity = study.crlb.spacecraft_bounds(len(study.spacecraft))
    plan = study.tracking
    if plan is not None and plan.windows:
        table = console.make_table(
            f"Recommended tracking windows, {plan.budget_s / 3600:g} h per day (most effective "
            f"contiguous window of each day; CRLB 3-D position at the day's end with the plan)",
            ["day", "start", "stop", "effectiveness", *study.spacecraft],
        )
        for w in plan.windows:
            table.add_row(
                str(w.day),
                _clock(w.start_s, w.day),
                _clock(w.stop_s, w.day),
                f"{w.effectiveness:.3f}",
                *(f"{b:.3g} m" for b in w.position_bound_m),
            )
        console.print_table(table)
    finals = "; ".join(
        f"{name} {position[s][-1]:.3g} m, {velocity[s][-1] * 1e3:.3g} mm/s"
        for s, name in enumerate(study.spacecraft)
    )
    console.print_note(
        f"Posterior CRLB at the end, continuous tracking (from the {study.crlb_prior.value} "
        f"a-priori covariance): {finals}."
    )
    console.print_note(f"Time series (local Gramian, CRLB, effectiveness) written to {path}.")


def _clock(t_s: float, day: int) -> str:
    """``hh:mm`` of ``t_s`` within ``day`` (24:00 for the day's end)."""
    minutes = round((t_s - day * SECONDS_PER_DAY) / 60.0)
    return f"{minutes // 60:02d}:{minutes % 60:02d}"


def _when(t_s: float) -> str:
    return f"day {t_s / SECONDS_PER_DAY:.2f}"
