"""`liaison estimate`: the campaign's filter, once, on tracking data from a CCSDS TDM."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from liaison_cli import __version__
from liaison_cli.cli import app, console
from liaison_cli.errors import InputError, ScenarioError

_JSON_HELP = (
    'Print {"spacecraft": {name: {position_sigma_final_m, velocity_sigma_final_m_s, '
    'position_error_final_m, velocity_error_final_m_s}}, "residuals": {used, rejected, rms}} '
    "(3-D values at the last epoch; errors null without a truth; rms of the post-fit "
    "residuals in measurement sigmas)."
)


@app.command()
def estimate(
    scenario_path: Annotated[
        Path,
        typer.Argument(
            help="Scenario YAML file with epoch_utc (CRTBP or ephemeris dynamics).",
            show_default=False,
        ),
    ],
    tdm: Annotated[
        Path,
        typer.Option("--tdm", help="CCSDS TDM (KVN) of the scenario's links.", show_default=False),
    ],
    output: Annotated[
        Path | None,
        typer.Option(
            "--output", "-o", help="HDF5 estimate file (default: <tdm stem>_estimate.h5)."
        ),
    ] = None,
    oem: Annotated[
        Path | None,
        typer.Option("--oem", help="Also write the estimated trajectory as an OEM (EME2000, TDB)."),
    ] = None,
    initial_estimate: Annotated[
        list[Path] | None,
        typer.Option(
            "--initial-estimate",
            help="OPM of a spacecraft's a-priori state and covariance (EME2000, at the "
            "scenario epoch); repeat for several spacecraft. Default: the scenario's.",
        ),
    ] = None,
    no_truth: Annotated[
        bool,
        typer.Option(
            "--no-truth",
            help="The scenario's trajectories are not the truth of these data (real tracking): "
            "report no errors.",
        ),
    ] = False,
    json_output: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Estimate the spacecraft states from a TDM with the scenario's filter (one run).

    Residual editing rejects a measurement beyond filter.residual_edit_sigma sigmas of its
    innovation (default 5). Exits 0 when the filter ran through, 1 when it diverged (the file
    is written either way); bad input exits 2 and writes nothing.
    """
    with console.reporting_errors():
        from liaison_cli.campaign.estimate import estimate as run_estimate
        from liaison_cli.campaign.estimate import estimated_trajectory_eme2000
        from liaison_cli.ccsds.kvn import read_message
        from liaison_cli.ccsds.opm import parse_opm
        from liaison_cli.ccsds.tdm import parse_tdm
        from liaison_cli.results import StateReference, check_output_file
        from liaison_cli.results.estimate_file import summary_of, write_estimate
        from liaison_cli.results.paths import ESTIMATE
        from liaison_cli.scenario import load_scenario
        from liaison_cli.scenario.assemble import assemble_campaign, campaign_parameters
        from liaison_cli.scenario.tracking_reader import (
            initial_estimate_from_opms,
            tracking_from_tdm,
        )

        scenario = load_scenario(scenario_path)
        if scenario.epoch is None:  # TDM and OPM epochs are calendar dates: t = 0 needs one
            raise ScenarioError(
                [
                    scenario.issue(
                        "epoch_utc",
                        "the scenario's calendar epoch (the TDM's and OPMs' epochs are dates)",
                        "none",
                        "add 'epoch_utc: 2024-04-18T21:00:00' (or epoch_tdb) at the top level",
                    )
                ]
            )
        setup, _ = assemble_campaign(scenario)
        text, source = read_message(tdm)
        data = tracking_from_tdm(setup, parse_tdm(text, source=source), file=str(tdm), text=text)
        x0 = P0 = None
        if initial_estimate:
            opms = []
            for path in initial_estimate:
                opm_text, opm_source = read_message(path)
                opms.append((parse_opm(opm_text, source=opm_source), str(path)))
            x0, P0 = initial_estimate_from_opms(setup, opms)
        path = check_output_file(
            output or tdm.with_name(tdm.stem + "_estimate.h5"), replaceable=(ESTIMATE,)
        )
        if oem is not None:
            if oem.resolve() == path.resolve():
                raise InputError(f"--oem and --output are both {oem}: give two files")
            check_output_file(oem, force=True)
        console.announce_compilation()
        with console.stage(f"filtering {data.t_s.size:,} measurements of {tdm}"):
            result = run_estimate(setup, data, x0_dyn=x0, P0_dyn=P0, with_truth=not no_truth)
        reference = StateReference.at(setup.truth_dynamics.frame, setup.epoch)
        oem_text = None
        if oem is not None:
            oem_text = _oem_text(setup, result, estimated_trajectory_eme2000(setup, result))
        write_estimate(
            path,
            result,
            scenario_name=scenario.name,
            scenario_text=scenario.source_text,
            resolved_parameters=campaign_parameters(scenario, setup),
            software_version=__version__,
            state_reference=reference,
            inputs={
                "tdm": tdm,
                "initial_estimate": ", ".join(map(str, initial_estimate or [])) or "scenario",
                "truth": "none" if no_truth else "scenario",
            },
        )
        if oem_text is not None:
            _write_text(oem, oem_text)
    summary = summary_of(result)
    if json_output:
        console.print_json(_finite(summary))
    else:
        _print_tables(result, summary)
        console.print_note(f"estimate: {path}" + (f", trajectory: {oem}" if oem else ""))
    if not result.ok:
        console.print_error(
            f"the filter diverged at epoch {result.fail_epoch} (t = "
            f"{result.t_s[result.fail_epoch]:.0f} s); the outputs are NaN from there"
        )
        raise typer.Exit(code=console.EXIT_FAILED)


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _print_tables(result, summary) -> None:
    from liaison_cli.results.estimate_file import FINAL_COLUMNS, final_cells

    table = console.make_table(
        "Final estimate (last epoch, 3-D)",
        ["spacecraft", *(heading for _, heading in FINAL_COLUMNS)],
    )
    for name, row in summary["spacecraft"].items():
        table.add_row(name, *final_cells(row))
    console.print_table(table)
    states = console.make_table(
        "Final state (dynamics frame, SI)", ["state", "estimate", "1-sigma", "unit"]
    )
    for i, name in enumerate(result.state_names):
        states.add_row(
            name,
            f"{result.estimates[-1, i]:.10g}",
            f"{result.sigmas[-1, i]:.4g}",
            result.state_units[i],
        )
    console.print_table(states)
    residuals = console.make_table(
        f"Residuals (editing beyond {result.edit_sigma:g} sigma)",
        ["observable", "used", "rejected", "pre-fit RMS", "post-fit RMS", "unit"],
    )
    for row in result.observable_summary():
        residuals.add_row(
            row["observable"],
            f"{row['used']:,}",
            f"{row['rejected']:,}",
            f"{row['prefit_rms']:.4g}",
            f"{row['postfit_rms']:.4g}",
            row["unit"],
        )
    console.print_table(residuals)
    r = summary["residuals"]
    console.print_note(
        f"{r['used']:,} measurements used, {r['rejected']:,} rejected; post-fit RMS "
        f"{r['rms']:.3f} measurement sigmas"
    )


def _oem_text(setup, result, states_eme2000) -> str:
    """The estimated trajectory as OEM text (TDB, every filter epoch up to a divergence), the
    mapping's words (CRTBP or frame bias) in its COMMENT lines."""
    from liaison_cli.campaign.estimate import state_frame
    from liaison_cli.cli.navdata import trajectory_oem

    keep = result.t_s if result.ok else result.t_s[: result.fail_epoch]
    return trajectory_oem(
        state_frame(setup),
        keep,
        setup.spacecraft,
        states_eme2000[:, : keep.size],
        time_system="TDB",
        comments=(f"liaison estimate of scenario '{setup.name}'", "filter estimate"),
    )


def _write_text(path: Path, text: str) -> None:
    from liaison_cli.results.atomic import atomic_output

    with atomic_output(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
