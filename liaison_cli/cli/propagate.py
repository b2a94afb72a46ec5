"""`liaison propagate`: every spacecraft of a scenario along its truth dynamics, to HDF5 and a
CCSDS OEM."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from liaison_cli import __version__
from liaison_cli.cli import app, console
from liaison_cli.cli.navdata import (
    TIME_SYSTEMS,
    FrameMappingError,
    StateFrame,
    interpolation_warnings,
    sample_times,
    trajectory_oem,
    write_message,
)
from liaison_cli.cli.units import parse_duration_s
from liaison_cli.constants import SECONDS_PER_DAY
from liaison_cli.dynamics.fleet import propagate_fleet
from liaison_cli.results import check_output_file
from liaison_cli.results.layout import StateReference
from liaison_cli.results.trajectory_file import write_trajectories
from liaison_cli.scenario import load_default_scenario, load_scenario
from liaison_cli.scenario.assemble import assemble, resolved_parameters


@app.command()
def propagate(
    scenario_path: Annotated[
        Path | None,
        typer.Argument(
            help="Scenario YAML file (default: the built-in paper baseline).", show_default=False
        ),
    ] = None,
    days: Annotated[
        float | None,
        typer.Option("--days", min=0.0, help="Span, days (default: the scenario's duration_s)."),
    ] = None,
    step: Annotated[
        str,
        typer.Option(
            "--step",
            help="Output step, with its unit (60s, 10min, 1h); 60 s keeps a Lagrange-7 "
            "interpolation of LPF's perilune passes to centimetres (10 min: 1 km).",
        ),
    ] = "60s",
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help="HDF5 file of the trajectories (SI; frame and epoch on each dataset).",
            show_default=False,
        ),
    ] = None,
    oem: Annotated[
        Path | None,
        typer.Option(
            "--oem",
            help="Also write a CCSDS OEM 2.0 (EME2000, Earth-centred, km, km/s; needs epoch_utc).",
            show_default=False,
        ),
    ] = None,
    time_system: Annotated[
        str, typer.Option("--time-system", help="TIME_SYSTEM of the OEM: TDB or UTC.")
    ] = "TDB",
) -> None:
    """Propagate every spacecraft of a scenario with its truth dynamics and write the
    trajectories (HDF5 and, with --oem, a CCSDS OEM another tool can load)."""
    step_s = parse_duration_s(step, "--step")
    if days is not None and not 0.0 < days < float("inf"):
        raise typer.BadParameter(
            f"expected a positive number of days, got {days}", param_hint="--days"
        )
    time_system = time_system.upper()
    if time_system not in TIME_SYSTEMS:
        raise typer.BadParameter(
            f"expected one of {', '.join(TIME_SYSTEMS)}, got {time_system!r}",
            param_hint="--time-system",
        )
    with console.reporting_errors():
        scenario = (
            load_default_scenario() if scenario_path is None else load_scenario(scenario_path)
        )
        simulation = assemble(scenario)
        dynamics = simulation.dynamics
        resolved = resolved_parameters(scenario, simulation)
        frame = None
        if oem is not None:  # before the work: without an epoch there is no OEM
            frame = StateFrame.of(
                dynamics.frame,
                scenario.epoch,
                resolved.get("system") or {},
                where=str(scenario_path or "the built-in scenario"),
                ephemeris=str((resolved.get("system") or {}).get("ephemeris", "de405")),
            )
        elif scenario.epoch is not None:
            try:
                frame = StateFrame.of(
                    dynamics.frame, scenario.epoch, resolved.get("system") or {}, where=""
                )
            except FrameMappingError:  # a frame without an EME2000 mapping: the HDF5 file only
                frame = None
        path = check_output_file(output or Path(f"{scenario.name}_trajectories.h5"))
        if oem is not None:
            check_output_file(oem, force=True)
        duration_s = scenario.duration_s if days is None else days * SECONDS_PER_DAY
        t_s = sample_times(duration_s, step_s)
        names = tuple(sc.name for sc in simulation.spacecraft)
        initial_si = dynamics.units.state_to_si(
            np.stack([sc.state_rot_nd for sc in simulation.spacecraft])
        )
        with console.stage(
            f"propagating {len(names)} spacecraft over {duration_s / SECONDS_PER_DAY:g} days"
        ):
            # each spacecraft with its own model parameters (the ephemeris model's SRP
            # surface: dynamics/fleet.py); the CRTBP in one call
            states = propagate_fleet(dynamics, initial_si, t_s).states  # (n, T, 6)
        eme, warnings = None, []
        if frame is not None:
            eme = np.stack([frame.to_eme2000(states[k], t_s) for k in range(len(names))])
        write_trajectories(
            path,
            t_s=t_s,
            spacecraft=names,
            states_si=states,
            reference=StateReference.at(dynamics.frame, scenario.epoch),
            software_version=__version__,
            description=f"liaison propagate of scenario '{scenario.name}'",
            states_eme2000_si=eme,
        )
        if oem is not None:
            warnings = interpolation_warnings(
                t_s, names, eme, "give a smaller --step (60 s for LPF's perilune)"
            )
            text = trajectory_oem(
                frame,
                t_s,
                names,
                eme,
                time_system=time_system,
                comments=(f"liaison propagate of scenario '{scenario.name}' (truth dynamics)",),
            )
            write_message(oem, text)
    console.print_note(
        f"{len(names)} spacecraft ({', '.join(names)}), {t_s.shape[0]} states each over "
        f"{duration_s / SECONDS_PER_DAY:g} days, step {step_s:g} s, frame {dynamics.frame.value}"
    )
    console.print_note(
        f"{path}: trajectories (HDF5, SI" + (", and EME2000)" if eme is not None else ")")
    )
    for warning in warnings:
        console.print_warning(warning)
    if oem is not None:
        console.print_note(f"{oem}: OEM 2.0, EME2000, Earth-centred, TIME_SYSTEM {time_system}")
