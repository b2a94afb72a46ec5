"""`liaison halo --model ephemeris`: a CRTBP halo made a quasi-halo of the ephemeris model at an
epoch (dynamics/quasi_halo.py: mapped through the instantaneous Earth-Moon frame, corrected by
multiple shooting), its residuals, its deviation from the CRTBP orbit, the trajectory and the
initial state a scenario can paste."""

from __future__ import annotations

import dataclasses

import numpy as np

from liaison_cli import frames
from liaison_cli.cli.navdata import StateFrame, trajectory_oem
from liaison_cli.constants import SECONDS_PER_DAY
from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.ephemeris import EphemerisSystem, SpacecraftSurface
from liaison_cli.dynamics.halo import HaloOrbit
from liaison_cli.dynamics.propagate import propagate
from liaison_cli.dynamics.quasi_halo import QuasiHalo, correct_quasi_halo, quasi_halo_guess
from liaison_cli.frames import Frame
from liaison_cli.time import Epoch

#: LUMIO's surface when --srp is on: area and reflectivity from the paper (HFMres: 0.41 m^2,
#: 1.08); mass 22 kg (a 12U CubeSat, issue 12 item 3).
LUMIO_SURFACE = SpacecraftSurface(reflectivity=1.08, area_m2=0.41, mass_kg=22.0)


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class QuasiHaloDesign:
    """A corrected quasi-halo and what the command prints and writes.

    Attributes
    ----------
    epoch : Epoch
    system : EphemerisSystem
    corrected : QuasiHalo
        Patch times (s past the epoch), states (GCRF, m, m/s), residuals, deviation.
    """

    epoch: Epoch
    system: EphemerisSystem
    corrected: QuasiHalo

    @property
    def initial_state_gcrf(self) -> np.ndarray:
        """``(6,)`` the state at the epoch: Earth-centred, ICRF axes, m and m/s."""
        return self.corrected.states_m[0]

    def trajectory(self, step_s: float) -> tuple[np.ndarray, np.ndarray]:
        """``(t_s (T,), states (T, 6))`` the corrected trajectory every ``step_s`` from the
        epoch, and at its end (each sample propagated from the patch state of its arc, GCRF,
        m and m/s; the arcs meet within the continuity residuals)."""
        t_patch, patches = self.corrected.t_s, self.corrected.states_m
        grid = np.arange(0.0, t_patch[-1], step_s)
        t_out, x_out = [], []
        for k in range(t_patch.size - 1):
            inside = grid[(grid >= t_patch[k]) & (grid < t_patch[k + 1])]
            if inside.size == 0:
                continue
            times = np.unique(np.concatenate([[t_patch[k]], inside, [t_patch[k + 1]]]))
            states = propagate(self.system, patches[k], times).states
            keep = np.isin(times, inside)
            t_out.append(times[keep])
            x_out.append(states[keep])
        t_out.append(t_patch[-1:])
        x_out.append(patches[-1:])
        return np.concatenate(t_out), np.concatenate(x_out)

    def eme2000(self, t_s: np.ndarray, states: np.ndarray) -> np.ndarray:
        """``(T, 6)`` the GCRF states rotated to EME2000 (the frame bias)."""
        return frames.icrf_to_eme2000(states)

    def oem_text(self, t_s: np.ndarray, states: np.ndarray, *, time_system: str) -> str:
        frame = StateFrame(frame=Frame.EARTH_CENTRED_INERTIAL, epoch=self.epoch)
        return trajectory_oem(
            frame,
            t_s,
            ("QUASI_HALO",),
            self.eme2000(t_s, states)[None],
            time_system=time_system,
            comments=(
                f"quasi-halo of the {self.system.ephemeris_name.upper()} ephemeris model "
                "(Earth, Moon, Sun point masses"
                + (", cannonball SRP)" if self.system.solar_radiation_pressure else ")"),
                "corrected by multiple shooting from a CRTBP halo (liaison halo --model ephemeris)",
            ),
        )


def design_quasi_halo(
    crtbp: CrtbpSystem,
    halo: HaloOrbit,
    *,
    epoch: Epoch,
    days: float,
    ephemeris: str,
    srp: bool,
    patches_per_revolution: int,
) -> QuasiHaloDesign:
    """Map ``halo`` to the ephemeris model at ``epoch`` and correct it over ``days``."""
    system = EphemerisSystem.create(
        ephemeris,
        epoch_tdb_jd=epoch.tdb_jd,
        span_s=(0.0, days * SECONDS_PER_DAY),
        solar_radiation_pressure=srp,
        shadow="conical",
        spacecraft=LUMIO_SURFACE if srp else None,
    )
    t_s, guess = quasi_halo_guess(
        system, crtbp, halo, days=days, patches_per_revolution=patches_per_revolution
    )
    return QuasiHaloDesign(
        epoch=epoch, system=system, corrected=correct_quasi_halo(system, t_s, guess)
    )


def scenario_yaml(design: QuasiHaloDesign, name: str = "LUMIO") -> str:
    """The initial state as a scenario's spacecraft entry (Earth-centred, ICRF axes: GCRF, m
    and m/s), with the epoch it belongs to."""
    x = design.initial_state_gcrf
    position = ", ".join(repr(float(v)) for v in x[:3])
    velocity = ", ".join(repr(float(v)) for v in x[3:])
    return (
        f"epoch_utc: {design.epoch.utc_iso(decimals=3)}\n"
        "spacecraft:\n"
        f"  - name: {name}\n"
        "    initial_state:\n"
        "      type: cartesian        # Earth-centred, ICRF axes (GCRF); m and m/s\n"
        "      central_body: earth\n"
        "      frame: gcrf\n"
        f"      state: [{position},\n"
        f"              {velocity}]\n"
    )


def summary(design: QuasiHaloDesign) -> dict:
    """The design as plain numbers (SI; residuals per patch point 1..N-1)."""
    c = design.corrected
    return {
        "model": "ephemeris",
        "ephemeris": design.system.ephemeris_name,
        "solar_radiation_pressure": design.system.solar_radiation_pressure,
        "epoch_utc": design.epoch.utc_iso(),
        "days": float(c.t_s[-1] / SECONDS_PER_DAY),
        "patch_t_s": c.t_s.tolist(),
        "position_residuals_m": c.position_residuals_m.tolist(),
        "velocity_residuals_m_s": c.velocity_residuals_m_s.tolist(),
        "deviation_from_crtbp_m": c.deviation_from_guess_m.tolist(),
        "iterations": c.iterations,
        "initial_state_gcrf_si": design.initial_state_gcrf.tolist(),
    }
