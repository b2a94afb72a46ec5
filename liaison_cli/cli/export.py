"""`liaison export`: one Monte Carlo run of a results file as CCSDS messages (OEM, TDM, OPM).

The truth (or the filter's estimate with its covariance) as an OEM 2.0 in EME2000 about the
Earth, the run's simulated measurements as a TDM 2.0, its initial estimate and covariance as
OPMs. docs/design/ccsds.md, "Export".
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from liaison_cli.cli import app, console
from liaison_cli.cli.export_run import (
    RunExport,
    initial_estimate_opms,
    opm_paths,
    read_run,
    run_oem,
    run_tdm,
)
from liaison_cli.cli.navdata import TIME_SYSTEMS, write_message
from liaison_cli.cli.units import parse_duration_s
from liaison_cli.results import check_output_file
from liaison_cli.results.reading import open_file


@app.command()
def export(
    results: Annotated[
        Path, typer.Argument(help="Results file of `liaison run` (HDF5).", show_default=False)
    ],
    run: Annotated[int, typer.Option("--run", min=0, help="Monte Carlo run to export.")] = 0,
    oem: Annotated[
        Path | None,
        typer.Option(
            "--oem",
            help="Write the run's truth (or, with --estimate, its estimate and covariance) as a "
            "CCSDS OEM 2.0 (KVN; EME2000, Earth-centred, km and km/s; a segment per spacecraft).",
            show_default=False,
        ),
    ] = None,
    tdm: Annotated[
        Path | None,
        typer.Option(
            "--tdm",
            help="Write the run's simulated measurements as a CCSDS TDM 2.0 (KVN; a segment per "
            "link, PARTICIPANT_1 the initiator; range km, range rate km/s, 1-sigma in COMMENTs).",
            show_default=False,
        ),
    ] = None,
    estimate: Annotated[
        bool,
        typer.Option(
            "--estimate",
            help="The OEM holds the filter's estimate and its covariance instead of the truth.",
        ),
    ] = False,
    initial_estimate: Annotated[
        Path | None,
        typer.Option(
            "--initial-estimate",
            help="Write the run's initial estimate and a-priori covariance as a CCSDS OPM "
            "(one file per spacecraft, <stem>_<name><suffix>, when there are several).",
            show_default=False,
        ),
    ] = None,
    step: Annotated[
        str | None,
        typer.Option(
            "--step",
            help="Write the truth OEM every STEP (60s, 10min), propagated again from the "
            "stored truth at t = 0 with the scenario's dynamics, instead of at the stored "
            "epochs (output.store_every_s, 30 min by default: too sparse to interpolate "
            "LPF's perilune).",
            show_default=False,
        ),
    ] = None,
    time_system: Annotated[
        str,
        typer.Option(
            "--time-system",
            help="TIME_SYSTEM of the messages: TDB (the campaign's own time) or UTC.",
            case_sensitive=False,
        ),
    ] = "TDB",
) -> None:
    """Export one run of a results file as CCSDS navigation data messages.

    A CRTBP result needs a calendar epoch (`epoch_utc` in its scenario): its rotating states
    are mapped to EME2000 at each epoch through the instantaneous Earth-Moon frame of DE405.
    Give at least one of --oem, --tdm, --initial-estimate.
    """
    time_system = time_system.upper()
    if time_system not in TIME_SYSTEMS:
        raise typer.BadParameter(
            f"expected one of {', '.join(TIME_SYSTEMS)}, got {time_system!r}",
            param_hint="--time-system",
        )
    with console.reporting_errors():  # a missing results file is the first thing said
        open_file(results).close()
    if oem is None and tdm is None and initial_estimate is None:
        raise typer.BadParameter(
            "nothing to write: give --oem FILE, --tdm FILE and/or --initial-estimate FILE"
        )
    if estimate and oem is None:
        raise typer.BadParameter("--estimate chooses what the OEM holds: give --oem FILE too")
    if step is not None and (estimate or oem is None):
        raise typer.BadParameter(
            "--step resamples the truth OEM (the estimate exists at the stored epochs only)"
        )
    step_s = None if step is None else parse_duration_s(step, "--step")
    with console.reporting_errors():
        stored: RunExport = read_run(results, run)
        outputs = [p for p in (oem, tdm) if p is not None]
        if initial_estimate is not None:
            outputs += opm_paths(initial_estimate, stored.spacecraft)
        for path in outputs:  # every output checked before any work
            check_output_file(path, force=True)
        messages: list[tuple[Path, str, str]] = []
        if oem is not None:
            text, what = run_oem(stored, time_system=time_system, estimate=estimate, step_s=step_s)
            messages.append((oem, text, what))
        if tdm is not None:
            text, what = run_tdm(stored, time_system=time_system)
            messages.append((tdm, text, what))
        if initial_estimate is not None:
            for path, (text, what) in zip(
                opm_paths(initial_estimate, stored.spacecraft),
                initial_estimate_opms(stored, time_system=time_system),
                strict=True,
            ):
                messages.append((path, text, what))
        for path, text, _ in messages:
            write_message(path, text)
    for warning in stored.warnings:
        console.print_warning(warning)
    for path, _, what in messages:
        console.print_note(f"{path}: {what}")
