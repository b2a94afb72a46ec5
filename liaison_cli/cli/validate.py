"""``liaison validate``: check a scenario file and show what it resolves to."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from liaison_cli.cli import app, console
from liaison_cli.scenario import (
    assemble,
    load_default_scenario,
    load_scenario,
    resolved_parameters,
)
from liaison_cli.scenario.assemble import (
    assemble_campaign,
    check_campaign_memory,
    check_measurements,
)
from liaison_cli.scenario.sweep_reader import is_sweep_file, load_sweep

_COMPONENTS = (("x", "m"), ("y", "m"), ("z", "m"), ("vx", "m/s"), ("vy", "m/s"), ("vz", "m/s"))


@app.command()
def validate(
    scenario_path: Annotated[
        Path | None,
        typer.Argument(
            help="Scenario YAML file. Without it, the built-in paper baseline is checked.",
            show_default=False,
        ),
    ] = None,
    states_only: Annotated[
        bool,
        typer.Option(
            "--states",
            help="Check the scenario's states only: a file without links (which `liaison run` "
            "refuses) is accepted, and no campaign check is made.",
        ),
    ] = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the resolved scenario as JSON instead of tables.")
    ] = False,
) -> None:
    """Check a scenario file, reporting every problem with its line and key path, and print
    the resolved system constants, initial states and links.

    The scenario is checked as `liaison run` would run it (links, cadences against the arc,
    epoch count and memory, after_day, substeps, measurements left after tracking windows,
    occultations and link closure): what validate accepts, run can run. With --states, only
    the states are checked (a file without links is then accepted). A sweep file is recognised
    and every one of its cases is checked.
    """
    with console.reporting_errors():
        if scenario_path is not None and is_sweep_file(scenario_path):
            _validate_sweep(scenario_path, as_json)
            return
        scenario = load_scenario(scenario_path) if scenario_path else load_default_scenario()
        resolved = resolved_parameters(scenario, assemble(scenario))
        if not states_only:  # assemble_campaign refuses a scenario without links, as run does
            setup, _ = assemble_campaign(scenario)
            size = check_campaign_memory(scenario, setup)
            # what run does before its filter (truth, measurement availability, one run's
            # measurements): a campaign left with no measurement is refused here too
            console.announce_compilation()
            with console.stage("checking the measurements over the arc"):
                check_measurements(scenario, setup)
            resolved["campaign"] = {
                "runs": size.n_runs,
                "epochs": size.n_epochs,
                "grid_step_s": size.grid_step_s,
                "states": size.n_states,
                "memory_estimate_bytes": size.memory_bytes,
            }
    if as_json:
        console.print_json(resolved)
    else:
        _print_tables(resolved)


def _validate_sweep(path: Path, as_json: bool) -> None:
    spec = load_sweep(path)
    if as_json:
        console.print_json(
            {
                "sweep": spec.name,
                "base": str(spec.base_path),
                "cases": {
                    c.name: {"seed": c.seed, "runs": spec.case_runs[c.name]} for c in spec.cases
                },
            }
        )
        return
    console.print_note(
        f"Sweep OK: '{spec.name}', {len(spec.cases)} case(s) of {spec.base_path}, each checked "
        f"as `liaison run` would run it; `liaison sweep {path} --list` lists them, "
        f"`liaison sweep {path}` runs them."
    )


def _print_tables(resolved: dict[str, Any]) -> None:
    system = resolved["system"]
    table = console.make_table(
        f"Scenario {resolved['name']!r}: {system['model']} ({system['name']})",
        ["quantity", "nondimensional", "SI"],
    )
    if "mass_ratio" in system:
        table.add_row("mass ratio", f"{system['mass_ratio']:.10g}", "")
    if "ephemeris" in system:  # the ephemeris model (scenario/assemble_ephemeris.py)
        srp = "SRP on" if system["solar_radiation_pressure"] else "SRP off"
        table.add_row("ephemeris", system["ephemeris"], f"{srp}, shadow {system['shadow']}")
    table.add_row("length unit", "1", f"{system['length_unit_m']:.10g} m")
    table.add_row("time unit", "1", f"{system['time_unit_s']:.10g} s")
    table.add_row("velocity unit", "1", f"{system['velocity_unit_m_s']:.10g} m/s")
    table.add_row("duration", f"{resolved['duration_nd']:.10g}", f"{resolved['duration_s']:.10g} s")
    table.add_row("epoch (UTC)", "", resolved.get("epoch_utc") or "not given")
    table.add_row("epoch (TDB)", "", resolved["epoch_tdb"] or "not given")
    console.print_table(table)
    for name, sc in resolved["spacecraft"].items():
        table = console.make_table(
            f"{name}: {sc['initial_state_description']}",
            [f"{sc.get('frame', 'em_rotating')} frame, t = 0", "ND", "SI"],
        )
        rows = zip(_COMPONENTS, sc["state_rot_nd"], sc["state_rot_si"], strict=True)
        for (component, unit), value_nd, value_si in rows:
            table.add_row(component, f"{value_nd:.10g}", f"{value_si:.10g} {unit}")
        table.add_row("Jacobi constant", f"{sc['jacobi']:.10g}", "")
        if sc["halo_period_s"] is not None:
            table.add_row("halo period", "", f"{sc['halo_period_s']:.10g} s")
        console.print_table(table)
    if resolved["links"]:
        table = console.make_table(
            "Links (liaison linkbudget shows their budgets and sigmas)",
            ["link", "initiator -> transponder", "measures", "ranging", "every", "sigma"],
        )
        for link in resolved["links"]:
            table.add_row(
                link["name"],
                f"{link['initiator']} -> {link['transponder']}",
                ", ".join(link["measurements"]),
                link["ranging_method"],
                f"{link['cadence_s']:g} s",
                _sigma_source(link),
            )
        console.print_table(table)
    campaign = resolved.get("campaign")
    if campaign:
        console.print_note(
            f"Campaign: {campaign['runs']} runs x {campaign['epochs']:,} epochs "
            f"(every {campaign['grid_step_s']:g} s) x "
            f"{campaign['states']} states, about "
            f"{campaign['memory_estimate_bytes'] / 2**30:.2f} GiB of memory (estimate)."
        )
    if resolved["reserved_sections"]:
        sections = ", ".join(resolved["reserved_sections"])
        console.print_note(f"Kept for later validation: {sections}.")
    n, n_links = len(resolved["spacecraft"]), len(resolved["links"])
    if not n_links:
        console.print_note(
            "No links: the states are valid, but `liaison run` and `observability` need at "
            "least one crosslink (a `links:` entry)."
        )
    console.print_note(
        f"Scenario OK: {n} spacecraft, {n_links} link{'s' if n_links != 1 else ''}, "
        f"from {resolved['source'] or 'text'}."
    )


def _sigma_source(link: dict[str, Any]) -> str:
    noise = link["noise_distance"].replace("_", " ")
    keys = {"range": "given_sigma_range_m", "range_rate": "given_sigma_range_rate_m_s"}
    return ", ".join(
        f"{observable}: {'given' if link[keys[observable]] is not None else noise}"
        for observable in link["measurements"]
    )
