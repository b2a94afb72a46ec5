"""`liaison halo`: design an L1/L2 halo orbit of the Earth-Moon CRTBP and print its state."""

from __future__ import annotations

import enum
from pathlib import Path
from typing import Annotated

import typer

from liaison_cli import __version__
from liaison_cli.cli import app, console
from liaison_cli.cli.navdata import write_message
from liaison_cli.cli.units import finite, parse_duration_s, parse_length_m
from liaison_cli.constants import SECONDS_PER_DAY
from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.halo import HaloOrbit, design_halo
from liaison_cli.frames import Frame
from liaison_cli.results import check_output_file
from liaison_cli.results.layout import StateReference
from liaison_cli.results.trajectory_file import write_trajectories
from liaison_cli.time import Epoch


class Point(enum.StrEnum):
    """Collinear libration points with a halo family."""

    L1 = "L1"
    L2 = "L2"


class Model(enum.StrEnum):
    """Force models a halo is designed in."""

    crtbp = "crtbp"
    ephemeris = "ephemeris"


class Family(enum.StrEnum):
    """Halo families, by the side of the Earth-Moon plane of their largest excursion."""

    north = "north"
    south = "south"


@app.command()
def halo(
    point: Annotated[Point, typer.Option("--point", help="Libration point of the family.")],
    family: Annotated[
        Family,
        typer.Option(
            "--family",
            help="north: largest out-of-plane excursion above the Earth-Moon plane; south: below.",
        ),
    ],
    jacobi: Annotated[
        float | None, typer.Option("--jacobi", help="Target Jacobi constant (nondimensional).")
    ] = None,
    z_amplitude: Annotated[
        str | None,
        typer.Option(
            "--z-amplitude",
            help="Target out-of-plane amplitude, the largest |z| over the orbit, with its unit "
            "(58000km, 5.8e7m).",
            show_default=False,
        ),
    ] = None,
    json_output: Annotated[
        bool, typer.Option("--json", help="Print the result as one JSON document.")
    ] = False,
    model: Annotated[
        Model,
        typer.Option(
            "--model",
            help="crtbp: the periodic orbit; ephemeris: that orbit mapped to the ephemeris model "
            "at --epoch and corrected by multiple shooting into a quasi-halo.",
        ),
    ] = Model.crtbp,
    epoch: Annotated[
        str | None,
        typer.Option(
            "--epoch",
            help="UTC start of the quasi-halo (ISO 8601, e.g. 2024-04-18T21:00:00); "
            "--model ephemeris only.",
            show_default=False,
        ),
    ] = None,
    days: Annotated[
        float, typer.Option("--days", help="Span of the quasi-halo, days (--model ephemeris).")
    ] = 60.0,
    patches: Annotated[
        int,
        typer.Option(
            "--patches-per-revolution",
            min=2,
            help="Patch points per halo period (--model ephemeris).",
        ),
    ] = 8,
    ephemeris: Annotated[
        str,
        typer.Option("--ephemeris", help="de405, de421 or an SPK .bsp file (--model ephemeris)."),
    ] = "de405",
    srp: Annotated[
        bool,
        typer.Option(
            "--srp/--no-srp",
            help="Solar radiation pressure on LUMIO's surface (paper: 0.41 m^2, Cr 1.08; 22 kg), "
            "conical shadow (--model ephemeris).",
        ),
    ] = False,
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help="Write the quasi-halo trajectory to HDF5 (GCRF and EME2000, SI).",
            show_default=False,
        ),
    ] = None,
    oem: Annotated[
        Path | None,
        typer.Option(
            "--oem", help="Write it as a CCSDS OEM 2.0 (EME2000, TDB).", show_default=False
        ),
    ] = None,
    step: Annotated[
        str, typer.Option("--step", help="Output step of --output and --oem (600s, 1h).")
    ] = "600s",
) -> None:
    """Design a periodic halo orbit by differential correction and continuation.

    Give exactly one target: --jacobi or --z-amplitude.
    The state is the perpendicular xz-plane crossing where |z| is largest (rotating frame).
    With --model ephemeris --epoch ..., the halo becomes a quasi-halo of the ephemeris model
    (Earth, Moon, Sun; DE405): its continuity residuals per patch point, its deviation from the
    CRTBP orbit and its initial state as scenario YAML (Earth-centred, ICRF axes, m and m/s).
    """
    if model is Model.crtbp and (epoch is not None or output is not None or oem is not None):
        raise typer.BadParameter(
            "--epoch, --output and --oem belong to --model ephemeris (a CRTBP halo is printed)"
        )
    if model is Model.ephemeris and epoch is None:
        raise typer.BadParameter("--model ephemeris needs --epoch (UTC), e.g. 2024-04-18T21:00:00")
    if not 0.0 < days < float("inf"):
        raise typer.BadParameter(
            f"expected a positive number of days, got {days}", param_hint="--days"
        )
    step_s = parse_duration_s(step, "--step")
    if (jacobi is None) == (z_amplitude is None):
        raise typer.BadParameter("give exactly one of --jacobi or --z-amplitude")
    jacobi = finite(jacobi, "--jacobi", "a Jacobi constant")
    z_amplitude_m = parse_length_m(
        z_amplitude, "--z-amplitude", what="amplitude", examples="58000km or 5.8e7m"
    )
    system = CrtbpSystem.earth_moon()
    with console.reporting_errors():
        orbit = design_halo(
            system,
            point=point.value,
            family=family.value,
            jacobi=jacobi,
            z_amplitude_nd=None if z_amplitude_m is None else z_amplitude_m / system.units.length_m,
        )
    if model is Model.ephemeris:
        _quasi_halo(
            orbit, system, epoch, days, patches, ephemeris, srp, output, oem, step_s, json_output
        )
        return
    summary = _summary(orbit, system)
    if json_output:
        console.print_json(summary)
    else:
        console.print_table(_table(summary))


def _quasi_halo(
    orbit, system, epoch_text, days, patches, ephemeris, srp, output, oem, step_s, as_json
):
    """Correct the CRTBP halo into a quasi-halo, print it, write what was asked."""
    from liaison_cli.cli import halo_ephemeris as qh  # the ephemeris tables: only when asked

    with console.reporting_errors():
        for path in (output, oem):
            if path is not None:
                check_output_file(path, force=path == oem)
        start = Epoch.from_utc(epoch_text)
        with console.stage(f"correcting the quasi-halo over {days:g} days"):
            design = qh.design_quasi_halo(
                system,
                orbit,
                epoch=start,
                days=days,
                ephemeris=ephemeris,
                srp=srp,
                patches_per_revolution=patches,
            )
        if output is not None or oem is not None:
            t_s, states = design.trajectory(step_s)
            if output is not None:
                write_trajectories(
                    output,
                    t_s=t_s,
                    spacecraft=("QUASI_HALO",),
                    states_si=states[None],
                    reference=StateReference.at(Frame.EARTH_CENTRED_INERTIAL, start),
                    software_version=__version__,
                    description="liaison halo --model ephemeris: a quasi-halo (GCRF states)",
                    states_eme2000_si=design.eme2000(t_s, states)[None],
                )
            if oem is not None:
                write_message(oem, design.oem_text(t_s, states, time_system="TDB"))
    summary = qh.summary(design)
    if as_json:
        console.print_json(summary | {"scenario_yaml": qh.scenario_yaml(design)})
        return
    c = design.corrected
    table = console.make_table(
        f"quasi-halo: {orbit.point} {orbit.family} halo (C = {orbit.jacobi:.6f}) in the "
        f"{ephemeris.upper()} model from {start} over {days:g} days, {c.iterations} iterations",
        ["patch point", "day", "position residual", "velocity residual", "from CRTBP orbit"],
    )
    for k in range(c.t_s.size):
        dr = "-" if k == 0 else f"{c.position_residuals_m[k - 1]:.3e} m"
        dv = "-" if k == 0 else f"{1e3 * c.velocity_residuals_m_s[k - 1]:.3e} mm/s"
        table.add_row(
            str(k),
            f"{c.t_s[k] / SECONDS_PER_DAY:.3f}",
            dr,
            dv,
            f"{c.deviation_from_guess_m[k] / 1e3:.1f} km",
        )
    console.print_table(table)
    console.print_note(
        f"largest continuity residuals {c.position_residuals_m.max():.3e} m, "
        f"{1e3 * c.velocity_residuals_m_s.max():.3e} mm/s; largest deviation from the CRTBP "
        f"orbit (mapped at each patch time) {c.deviation_from_guess_m.max() / 1e3:.1f} km"
    )
    console.print_note("initial state for a scenario (Earth-centred, ICRF axes, m and m/s):")
    typer.echo(qh.scenario_yaml(design))  # plain text: no wrapping, pasteable
    for path in (output, oem):
        if path is not None:
            console.print_note(f"written: {path}")


def _summary(orbit: HaloOrbit, system: CrtbpSystem) -> dict:
    units = system.units
    return {
        "system": system.name,
        "mass_ratio": system.mass_ratio,
        "point": orbit.point,
        "family": orbit.family,
        "frame": "em_rotating",
        "state_rot_nd": orbit.state_rot_nd.tolist(),
        "state_rot_si": orbit.state_rot_si(units).tolist(),
        "period_nd": orbit.period_nd,
        "period_s": orbit.period_s(units),
        "period_days": orbit.period_s(units) / SECONDS_PER_DAY,
        "jacobi": orbit.jacobi,
        "z_amplitude_nd": orbit.z_amplitude_nd,
        "z_amplitude_m": orbit.z_amplitude_m(units),
        "stability_index": orbit.stability_index,
        "periodicity_error_nd": orbit.periodicity_error_nd,
    }


def _table(summary: dict):
    table = console.make_table(
        f"{summary['point']} {summary['family']} halo orbit ({summary['system']} CRTBP, "
        f"mass ratio {summary['mass_ratio']})",
        ["quantity", "nondimensional", "SI"],
    )
    names = ["x", "y", "z", "vx", "vy", "vz"]
    for i, (name, nd, si) in enumerate(
        zip(names, summary["state_rot_nd"], summary["state_rot_si"], strict=True)
    ):
        unit = "m" if i < 3 else "m/s"
        table.add_row(f"{name} (rotating)", f"{nd:.12f}", f"{si:.6f} {unit}")
    table.add_row("period", f"{summary['period_nd']:.12f}", f"{summary['period_days']:.6f} days")
    table.add_row(
        "z amplitude", f"{summary['z_amplitude_nd']:.12f}", f"{summary['z_amplitude_m']:.3f} m"
    )
    table.add_row("Jacobi constant", f"{summary['jacobi']:.12f}", "")
    table.add_row("stability index", f"{summary['stability_index']:.6f}", "")
    table.add_row("periodicity error", f"{summary['periodicity_error_nd']:.3e}", "")
    return table
