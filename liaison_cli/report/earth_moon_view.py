"""The frame a figure draws states in, and the Earth-Moon rotating view of inertial states.

A campaign's states are in its dynamics' frame (``truth/states`` attribute ``frame``): the
CRTBP's Earth-Moon rotating frame (barycentric), or the ephemeris model's Earth-centred
inertial frame with the ephemeris' axes (GCRF for the JPL DE files). A figure names that frame;
an inertial result is drawn a second time in the **instantaneous Earth-Moon rotating frame** of
the ephemeris' Moon at each stored epoch (``frames.geocentric_to_synodic``: x from the Earth to
the Moon, z along the Moon's orbital angular momentum, origin the barycentre of the model's
GMs, unit length the instantaneous Earth-Moon distance, the CRTBP time unit: the mapping of the
OEM export, docs/design/frames.md). Rotating positions are drawn in units of that distance
times the CRTBP length unit ``l*``, so the Moon sits at ``(1 - mu) l*`` as in a CRTBP figure.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from liaison_cli import constants, frames
from liaison_cli.campaign.moon_ephemeris import moon_states_m
from liaison_cli.errors import EphemerisError
from liaison_cli.frames import Frame

#: (short name for axis labels, long name for titles) of each frame states are stored in.
FRAME_NAMES = {
    Frame.EM_ROTATING: ("rotating", "Earth-Moon rotating frame (barycentric)"),
    Frame.EARTH_CENTRED_INERTIAL: ("GCRF", "GCRF (Earth-centred inertial, ICRF axes)"),
    Frame.EM_INERTIAL: ("inertial", "Earth-Moon barycentric inertial frame"),
    Frame.MOON_CENTRED_INERTIAL: ("MCI", "Moon-centred inertial frame"),
}


def frame_names(frame: Frame) -> tuple[str, str]:
    """Return ``(short, long)`` names of ``frame`` (:data:`FRAME_NAMES`)."""
    return FRAME_NAMES.get(Frame(frame), (Frame(frame).value, f"{Frame(frame).value} frame"))


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class EarthMoonFrame:
    """The instantaneous Earth-Moon rotating frame at a result's stored epochs.

    Attributes
    ----------
    t_s : np.ndarray
        ``(T,)`` the epochs, s past the epoch (TDB): the result's ``t_s``.
    moon_m : np.ndarray
        ``(T, 6)`` geocentric Moon states, m and m/s, the ephemeris' axes.
    moon_acceleration_m_s2 : np.ndarray
        ``(T, 3)`` its accelerations (the frame's plane turn, for the velocities).
    mass_ratio : float
        ``GM_M / (GM_E + GM_M)`` of the model: the barycentre's place on the Earth-Moon line.
    length_unit_m, time_unit_s : float
        The CRTBP units the rotating states are scaled to SI with.
    ephemeris : str
        Name of the ephemeris of the Moon (for titles).
    """

    t_s: np.ndarray
    moon_m: np.ndarray
    moon_acceleration_m_s2: np.ndarray
    mass_ratio: float
    length_unit_m: float
    time_unit_s: float
    ephemeris: str

    @property
    def scale(self) -> np.ndarray:
        """``(6,)`` nondimensional rotating state -> m, m/s (``l*``, ``l* / T``)."""
        L, T = self.length_unit_m, self.time_unit_s
        return np.array([L, L, L, L / T, L / T, L / T])

    @property
    def moon_rotating_m(self) -> np.ndarray:
        """``(3,)`` the Moon's fixed place in the rotating frame, m: ``((1 - mu) l*, 0, 0)``."""
        return np.array([(1.0 - self.mass_ratio) * self.length_unit_m, 0.0, 0.0])

    def rotating_states_m(self, states_m: np.ndarray) -> np.ndarray:
        """Return ``(..., T, 6)`` rotating states (m, m/s in ``l*`` and ``l* / T``) of
        geocentric inertial states ``(..., T, 6)`` (m, m/s) at :attr:`t_s`."""
        rot = frames.geocentric_to_synodic(
            states_m,
            self.moon_m,
            self.mass_ratio,
            self.time_unit_s,
            self.moon_acceleration_m_s2,
        )
        return rot * self.scale

    def inertial_states_m(self, rotating_m: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`rotating_states_m`."""
        return frames.synodic_to_geocentric(
            np.asarray(rotating_m, dtype=float) / self.scale,
            self.moon_m,
            self.mass_ratio,
            self.time_unit_s,
            self.moon_acceleration_m_s2,
        )

    @classmethod
    def of_system(cls, system, t_s: np.ndarray) -> EarthMoonFrame:
        """The frame of a campaign's ephemeris model (``EphemerisSystem``) at ``t_s``."""
        moon, acc = moon_states_m(system, t_s)
        return cls(
            t_s=np.asarray(t_s, dtype=float),
            moon_m=moon,
            moon_acceleration_m_s2=acc,
            mass_ratio=float(system.mass_ratio),
            length_unit_m=float(system.units.length_m),
            time_unit_s=float(system.units.time_s),
            ephemeris=str(system.ephemeris_name),
        )

    @classmethod
    def from_resolved(
        cls, resolved: Mapping, t_s: np.ndarray, *, near: Path | None = None
    ) -> EarthMoonFrame:
        """The frame of a results file's ephemeris model (its resolved parameters'
        ``system``: ``ephemeris``, ``epoch_tdb_jd``, GMs, units) at ``t_s``.  An SPK kernel
        is looked for by its name, then beside the results file (``near``).

        Raises
        ------
        EphemerisError
            The ephemeris cannot be loaded (the message says which and where looked).
        KeyError
            The record lacks the ephemeris' name, epoch or GMs (not an ephemeris result).
        """
        system = resolved["system"]
        name = str(system["ephemeris"])
        epoch = tuple(float(v) for v in (system.get("epoch_tdb_jd") or resolved["epoch_tdb_jd"]))
        t = np.asarray(t_s, dtype=float)
        tried = [name]
        try:
            moon, acc = moon_states_m(name, t, epoch_tdb_jd=epoch)
        except EphemerisError:
            if near is None or not name.lower().endswith(".bsp"):
                raise
            beside = Path(near).parent / Path(name).name
            tried.append(str(beside))
            try:
                moon, acc = moon_states_m(str(beside), t, epoch_tdb_jd=epoch)
            except EphemerisError as exc:
                raise EphemerisError(
                    f"ephemeris not found (tried {', '.join(tried)}): {exc}"
                ) from None
        gm_e, gm_m = float(system["gm_earth_m3_s2"]), float(system["gm_moon_m3_s2"])
        return cls(
            t_s=t,
            moon_m=moon,
            moon_acceleration_m_s2=acc,
            mass_ratio=gm_m / (gm_e + gm_m),
            length_unit_m=float(system.get("length_unit_m", constants.EARTH_MOON_LENGTH_UNIT_M)),
            time_unit_s=float(system.get("time_unit_s", constants.EARTH_MOON_TIME_UNIT_S)),
            ephemeris=name,
        )


__all__ = ["FRAME_NAMES", "EarthMoonFrame", "frame_names"]
