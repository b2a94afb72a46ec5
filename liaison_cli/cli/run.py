"""`liaison run`: a Monte Carlo crosslink-navigation campaign from a scenario."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from liaison_cli import __version__
from liaison_cli.campaign.budget import campaign_size
from liaison_cli.campaign.monte_carlo import default_chunk_runs, run_bytes, run_campaign
from liaison_cli.campaign.result import CampaignResult, SpacecraftSummary
from liaison_cli.cli import app, console
from liaison_cli.errors import NoMeasurementError, PropagationError
from liaison_cli.results import check_output_directory, check_output_file
from liaison_cli.results.campaign_file import CampaignOverview
from liaison_cli.results.campaign_writer import CampaignWriter
from liaison_cli.results.layout import StateReference
from liaison_cli.scenario import load_default_scenario, load_scenario
from liaison_cli.scenario.assemble import (
    assemble_campaign,
    campaign_parameters,
    check_campaign_memory,
    no_measurement_issues,
    truth_propagation_issue,
)

_JSON_KEYS = (
    "position_rms_m",
    "velocity_rms_m_s",
    "position_sigma_rms_m",
    "velocity_sigma_rms_m_s",
    "position_rms_after_m",
    "velocity_rms_after_m_s",
    "position_sigma_rms_after_m",
    "velocity_sigma_rms_after_m_s",
)


@app.command()
def run(
    scenario_path: Annotated[
        Path | None,
        typer.Argument(
            help="Scenario YAML file (default: the built-in paper baseline).",
            show_default=False,
        ),
    ] = None,
    runs: Annotated[
        int | None, typer.Option("--runs", min=1, help="Override monte_carlo.runs.")
    ] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", min=0, help="Override monte_carlo.seed.")
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help="HDF5 results file (default: <scenario name>.h5); plots go to <output>_plots/.",
        ),
    ] = None,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG figures.")] = True,
    json_output: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Run a Monte Carlo crosslink-navigation campaign and print the paper-style summary.

    Exits 0 when every run is fine and 1 when some runs diverged (the results are written
    either way); bad input exits 2 before anything runs.
    """
    with console.reporting_errors():
        scenario = (
            load_default_scenario() if scenario_path is None else load_scenario(scenario_path)
        )
        setup, store_every_s = assemble_campaign(scenario)
        n_runs = runs or setup.monte_carlo.n_runs
        size = campaign_size(setup, n_runs)
        chunk = default_chunk_runs(
            n_runs,
            bytes_per_run=run_bytes(size.n_epochs, size.n_states, len(setup.observables)),
        )
        check_campaign_memory(scenario, setup, n_runs, resident_runs=chunk)
        # the outputs, before the work: a bad --output fails now, not after the campaign
        path = check_output_file(output or Path(f"{scenario.name}.h5"))
        plots_dir = path.with_name(path.stem + "_plots")
        if plots:
            check_output_directory(plots_dir)
        console.announce_compilation()
        writer = CampaignWriter(
            path,
            scenario_text=scenario.source_text,
            resolved_parameters=campaign_parameters(scenario, setup),
            software_version=__version__,
            store_every_s=store_every_s,
            scenario_fingerprint=scenario.fingerprint,
            state_reference=StateReference.at(setup.truth_dynamics.frame, setup.epoch),
        )
        # the runs stream into the file as they come (nothing holds them all); the file
        # appears at its name only when complete: Ctrl-C or a failure leaves none
        with (
            console.interrupts_kept() as check_interrupt,
            writer,
            console.progress_bar(f"campaign '{scenario.name}'", n_runs) as progress,
        ):

            def on_progress(done: int, total: int) -> None:
                progress(done, total)
                check_interrupt()  # a Ctrl-C dropped inside a destructor stops the run here

            try:
                result = run_campaign(
                    setup,
                    n_runs=n_runs,
                    seed=seed,
                    chunk_runs=chunk,
                    on_progress=on_progress,
                    on_stage=progress.stage,
                    sink=writer,
                    keep_runs=False,
                )
            except NoMeasurementError as exc:  # located at the links, as validate says it
                raise no_measurement_issues(scenario, exc) from None
            except PropagationError as exc:
                if exc.member is None:  # not the truth: a failure of the run, exit 1
                    raise
                raise truth_propagation_issue(scenario, setup, exc) from None
            progress.stage(f"writing {path}")
            writer.finish(result)
            check_interrupt()
        figures: list[Path] = []
        if plots:
            with console.stage(f"drawing figures into {plots_dir}/"):
                from liaison_cli.report.figures import save_figures  # 0.3 s

                figures = save_figures(_standard_figures(result, setup), plots_dir)
    if json_output:
        console.print_json(_json_summary(result) | _json_outputs(scenario.name, path, figures))
    else:
        console.print_table(_summary_table(result))
        _print_footer(result, path, figures)
    for warning in getattr(result.summary, "warnings", None) or ():  # stderr, also with --json
        console.print_warning(warning.message)
    diverged = result.summary.diverged_runs
    if diverged:
        console.print_error(
            f"{diverged} of {result.n_runs} runs diverged (status in {path}, "
            "estimation/status); the statistics are over the others"
        )
        raise typer.Exit(code=console.EXIT_FAILED)


def _standard_figures(result: CampaignResult, setup) -> dict:
    """`liaison run`'s figures, in the frame of the truth's dynamics: the CRTBP's rotating
    frame (the Moon at ``(1 - mu) l*``), or GCRF and the Earth-Moon rotating frame of the
    ephemeris model's own Moon."""
    from liaison_cli.frames import Frame
    from liaison_cli.report.earth_moon_view import EarthMoonFrame
    from liaison_cli.report.figures import standard_figures

    system = setup.truth_dynamics
    frame = system.frame
    if frame is Frame.EM_ROTATING:
        moon_x = (1.0 - system.mass_ratio) * system.units.length_m
        return standard_figures(result, frame=frame, moon_x_m=moon_x)
    earth_moon = None
    if frame is Frame.EARTH_CENTRED_INERTIAL:
        earth_moon = EarthMoonFrame.of_system(system, result.t_s)
    return standard_figures(result, frame=frame, earth_moon=earth_moon)


def _json_outputs(name: str, path: Path, figures: list[Path]) -> dict:
    """What `liaison run --json` adds to the summary: the scenario and the files written."""
    return {
        "scenario": name,
        "output": {
            "results": str(path),
            "figures": str(figures[0].parent) if figures else None,
        },
    }


def _json_summary(result: CampaignResult | CampaignOverview) -> dict:
    s = result.summary

    def block(sc: SpacecraftSummary) -> dict:
        return {key: _finite(getattr(sc, key)) for key in _JSON_KEYS}

    c = s.consistency
    return {
        "runs": result.n_runs,
        "seed": result.seed,
        "after_day": s.after_day,
        "bias_strategy": result.bias_strategy,
        "spacecraft": {
            name: block(sc)
            | {
                "time_to_requirement_s": _finite(sc.time_to_requirement_s),
                "meets_requirement": sc.meets_requirement,
            }
            for name, sc in s.spacecraft.items()
        },
        "mean": block(s.mean),
        "bias_error_rms": {k: _finite(v) for k, v in s.bias_error_rms.items()},
        "consistency": {
            "nees_mean": _finite(c.nees_mean),
            "nees_bounds_95": list(c.nees_bounds),
            "nees_dof": c.nees_dof,
            "nis_mean": _finite(c.nis_mean),
            "nis_bounds_95": list(c.nis_bounds),
            "nees_inside": c.nees_inside,
            "nis_inside": c.nis_inside,
            "nees_undefined_fraction": getattr(c, "nees_undefined_fraction", 0.0),
        },
        "filter_efficiency": {
            name: {
                "position": _finite(e.position),
                "velocity": _finite(e.velocity),
                "position_standard_error": _finite(e.position_standard_error),
                "velocity_standard_error": _finite(e.velocity_standard_error),
                "position_crlb_after_m": _finite(e.position_bound_after_m),
                "velocity_crlb_after_m_s": _finite(e.velocity_bound_after_m_s),
            }
            for name, e in s.filter_efficiency.items()
        },
        "crlb_prior": s.crlb_prior or None,
        "availability": {
            name: {
                "cadence_s": a.cadence_s,
                "scheduled_epochs": a.scheduled_epochs,
                "measured_epochs": a.measured_epochs,
                "lost": {
                    cause: {
                        "epochs": loss.epochs,
                        "lost_s": loss.lost_s,
                        "intervals": loss.intervals,
                    }
                    for cause, loss in _losses(a)
                },
            }
            for name, a in (getattr(s, "availability", None) or {}).items()
        },
        "warnings": [
            {"spacecraft": w.spacecraft, "kind": w.kind, "day": w.day, "message": w.message}
            for w in (getattr(s, "warnings", None) or ())
        ],
        "diverged_runs": s.diverged_runs,
        "elapsed_s": result.elapsed_s,
    }


#: The causes of lost measurements, in the order they are attributed (MeasurementLoss).
_CAUSES = (
    ("tracking_windows", "outside the tracking windows"),
    ("occultation", "occulted"),
    ("link_closure", "link not closing"),
)


def _losses(a) -> list[tuple[str, object]]:
    return [(cause, getattr(a, cause)) for cause, _ in _CAUSES]


def _span(seconds: float) -> str:
    return f"{seconds / 3600.0:.3g} h" if seconds < 2 * 86400.0 else f"{seconds / 86400.0:.3g} d"


def _print_availability(result: CampaignResult) -> None:
    """A line per observable that lost measurements: to which cause, how many, how long."""
    for name, a in (getattr(result.summary, "availability", None) or {}).items():
        lost = [
            f"{label} {loss.epochs} ({_span(loss.lost_s)} in {loss.intervals} "
            f"interval{'s' if loss.intervals != 1 else ''})"
            for (cause, label), (_, loss) in zip(_CAUSES, _losses(a), strict=True)
            if loss.epochs
        ]
        if lost:
            console.print_note(
                f"{name}: {a.measured_epochs} of {a.scheduled_epochs} epochs measured; lost: "
                + "; ".join(lost)
            )


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _fmt(value: float, scale: float, unit: str) -> str:
    return "-" if not math.isfinite(value) else f"{value * scale:.4g} {unit}"


def _summary_table(result: CampaignResult):
    """The paper's Table MCtable shape: whole arc, and (in parentheses) after day N."""
    s = result.summary
    table = console.make_table(
        f"{result.n_runs}-run Monte Carlo, '{result.scenario_name}', bias {result.bias_strategy}: "
        f"RMS over runs, whole arc (after day {s.after_day:g})",
        [
            "",
            "position error",
            "position 1σ",
            "velocity error",
            "velocity 1σ",
            "requirement",
        ],
    )

    def cell(whole: float, after: float, scale: float, unit: str) -> str:
        return f"{_fmt(whole, scale, unit)}\n({_fmt(after, scale, unit)})"

    for name, sc in [*s.spacecraft.items(), ("mean", s.mean)]:
        req = {None: "-", True: "met", False: "NOT met"}[sc.meets_requirement]
        if sc.meets_requirement:
            req += f"\nfrom day {sc.time_to_requirement_s / 86400.0:.2f}"
        table.add_row(
            name,
            cell(sc.position_rms_m, sc.position_rms_after_m, 1.0, "m"),
            cell(sc.position_sigma_rms_m, sc.position_sigma_rms_after_m, 1.0, "m"),
            cell(sc.velocity_rms_m_s, sc.velocity_rms_after_m_s, 1e3, "mm/s"),
            cell(sc.velocity_sigma_rms_m_s, sc.velocity_sigma_rms_after_m_s, 1e3, "mm/s"),
            req,
        )
    return table


def _n(value: float, spec: str) -> str:
    """``value`` formatted, or ``-`` when undefined (NaN or infinite: no run left, one run's
    standard error, an undefined NEES)."""
    return format(value, spec) if math.isfinite(value) else "-"


def _print_footer(result: CampaignResult, path: Path, figures: list[Path]) -> None:
    s = result.summary
    c = s.consistency

    def verdict(mean: float, inside: bool) -> str:
        return "undefined" if not math.isfinite(mean) else ("inside" if inside else "OUTSIDE")

    console.print_note(
        f"NEES mean after day {s.after_day:g}: {_n(c.nees_mean, '.2f')} (95 % bounds "
        f"{c.nees_bounds[0]:.2f}-{c.nees_bounds[1]:.2f}, {c.nees_dof} states) "
        f"{verdict(c.nees_mean, c.nees_inside)}; NIS mean {_n(c.nis_mean, '.3f')} "
        f"({c.nis_bounds[0]:.3f}-{c.nis_bounds[1]:.3f}) {verdict(c.nis_mean, c.nis_inside)}"
    )
    undefined = getattr(c, "nees_undefined_fraction", 0.0)
    if undefined > 0:
        console.print_note(
            f"NEES undefined at {100 * undefined:.3g} % of the (run, epoch) values after day "
            f"{s.after_day:g} (a covariance indefinite by rounding after a long prediction, "
            "docs/design/long-arcs.md); the mean is over the others"
        )
    for name, value in s.bias_error_rms.items():
        console.print_note(
            f"{name}: RMS estimation error after day {s.after_day:g} = {_n(value, '.3g')}"
        )
    if s.filter_efficiency:
        ratios = "; ".join(
            f"{name} position {_n(e.position, '.3f')} ± {_n(e.position_standard_error, '.3f')}, "
            f"velocity {_n(e.velocity, '.3f')} ± {_n(e.velocity_standard_error, '.3f')}"
            for name, e in s.filter_efficiency.items()
        )
        console.print_note(
            f"filter efficiency after day {s.after_day:g} (RMS error / posterior CRLB, "
            f"{s.crlb_prior} prior; 1 is efficient, ± Monte Carlo 1σ): {ratios}"
        )
    _print_availability(result)
    console.print_note(
        f"diverged runs: {s.diverged_runs} of {result.n_runs}; seed {result.seed}; "
        f"{result.elapsed_s:.2f} s; results: {path}"
        + (f"; figures: {figures[0].parent}/" if figures else "")
    )
