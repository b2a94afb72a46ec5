"""The ephemeris Moon at a campaign's epochs, for drawing its states in the Earth-Moon frame.

An ephemeris campaign's states are geocentric inertial (GCRF for the JPL DE files); its
figures also show them in the instantaneous Earth-Moon rotating frame of the same ephemeris'
Moon (``frames.geocentric_to_synodic``, the mapping of the OEM export and of the quasi-halo's
first guess, docs/design/frames.md). The report (report/) draws from a results file and may
not import dynamics/; this module is the one place it gets the Moon from: plain arrays, SI,
seconds past the epoch (TDB).
"""

from __future__ import annotations

import numpy as np

from liaison_cli.dynamics.ephemeris import EphemerisSystem


def moon_states_m(
    ephemeris: EphemerisSystem | str,
    t_s: np.ndarray,
    *,
    epoch_tdb_jd: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the geocentric Moon's states ``(n, 6)`` (m, m/s, the ephemeris' axes) and
    accelerations ``(n, 3)`` (m/s^2, central difference of its velocities) at ``t_s``
    ``(n,)`` s past the epoch.

    Parameters
    ----------
    ephemeris : EphemerisSystem | str
        A campaign's model (its Moon, over its arc), or an ephemeris name or SPK path
        (``de405``, ``de421``, ``*.bsp``), then cut over ``[min(t_s), max(t_s)]`` at
        ``epoch_tdb_jd``.
    t_s : np.ndarray
    epoch_tdb_jd : tuple[float, float], optional
        Two-part TDB Julian date of ``t = 0``; required with a name.

    Raises
    ------
    EphemerisError
        An unknown or unreadable ephemeris, or epochs outside its coverage.
    ValueError
        A name without ``epoch_tdb_jd``.
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    system = ephemeris
    if not isinstance(system, EphemerisSystem):
        if epoch_tdb_jd is None:
            raise ValueError("an ephemeris given by name needs epoch_tdb_jd")
        system = EphemerisSystem.create(
            ephemeris, epoch_tdb_jd=epoch_tdb_jd, span_s=(float(t.min()), float(t.max()))
        )
    return system.body_states_m(t)[:, 0], system.moon_acceleration_m_s2(t)


__all__ = ["moon_states_m"]
