"""`liaison halo`: design an L1/L2 halo orbit of the Earth-Moon CRTBP and print its state."""

from __future__ import annotations

import enum
from typing import Annotated

import typer

from liaison_cli.cli import app, console
from liaison_cli.cli.units import finite, parse_length_m
from liaison_cli.constants import SECONDS_PER_DAY
from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.halo import HaloOrbit, design_halo


class Point(enum.StrEnum):
    """Collinear libration points with a halo family."""

    L1 = "L1"
    L2 = "L2"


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
) -> None:
    """Design a periodic halo orbit by differential correction and continuation.

    Give exactly one target: --jacobi or --z-amplitude.
    The state is the perpendicular xz-plane crossing where |z| is largest (rotating frame).
    """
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
    summary = _summary(orbit, system)
    if json_output:
        console.print_json(summary)
    else:
        console.print_table(_table(summary))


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
