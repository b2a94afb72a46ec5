"""Independent references for the ephemeris model's tests: the paper epoch in TDB (pyerfa),
body positions straight from jplephem, a small SPK kernel writer, the paper's initial
states at that epoch, and its spacecraft's SRP surfaces with the model built from them.

Imported by tests as ``import ephemeris_reference`` (``tests/`` is on pytest's pythonpath).

jplephem is always called with a split date ``tdb + tdb2`` in numpy's extended precision
(``longdouble``, a 64-bit mantissa on x86-64): ``jplephem.ephem`` adds ``tdb2`` to the days
since the table start (~155,000 for DE405) in the precision it is given, which in float64
rounds the instant to ~1.3 us (1.3 mm of the Moon, 4 cm of the Earth-Moon barycentre), more
than the 1 mm the comparison is for.
"""

from __future__ import annotations

import importlib
import struct
from pathlib import Path

import numpy as np
from paper_values import LPF_ELEMENTS, LUMIO_STATE_ROT_ND

from liaison_cli import frames
from liaison_cli.dynamics.ephemeris import EphemerisSystem, SpacecraftSurface

SECONDS_PER_DAY = 86400.0

#: Paper section "Simulation setup": SRP areas 3 m^2 and 0.41 m^2, reflectivities 1.8 and 1.08
#: for LPF and LUMIO; the masses are ours (the paper gives none; docs/design/ephemeris.md).
PAPER_SURFACES = {
    "lumio": SpacecraftSurface(reflectivity=1.08, area_m2=0.41, mass_kg=22.0),
    "lpf": SpacecraftSurface(reflectivity=1.8, area_m2=3.0, mass_kg=280.0),
}


def paper_epoch_tdb() -> tuple[float, float]:
    """18 April 2024 21:00:00 UTC (paper, section "Simulation setup") as a two-part TDB Julian
    date, through ERFA: UTC -> TAI (leap seconds) -> TT -> TDB (geocentric, Fairhead-Bretagnon
    series of ``erfa.dtdb``)."""
    import erfa

    u1, u2 = erfa.dtf2d("UTC", 2024, 4, 18, 21, 0, 0.0)
    a1, a2 = erfa.utctai(u1, u2)
    t1, t2 = erfa.taitt(a1, a2)
    dtr = erfa.dtdb(t1, t2, u2 + 0.5, 0.0, 0.0, 0.0)  # geocentric: u = v = 0
    b1, b2 = erfa.tttdb(t1, t2, dtr)
    return float(b1), float(b2)


def paper_system(
    surface: SpacecraftSurface, *, srp: bool = True, shadow: str = "none", days: float = 14.0
) -> EphemerisSystem:
    """The DE405 Earth-Moon-Sun model from the paper's epoch over ``days``, with ``surface``'s
    SRP (``srp``) and ``shadow`` ("none", "cylindrical", "conical")."""
    return EphemerisSystem.create(
        "de405",
        epoch_tdb_jd=paper_epoch_tdb(),
        span_s=(0.0, days * SECONDS_PER_DAY),
        solar_radiation_pressure=srp,
        shadow=shadow,
        spacecraft=surface,
    )


def has_extended_precision() -> bool:
    """numpy's longdouble has at least a 64-bit mantissa (x86-64, aarch64 Linux)."""
    return np.finfo(np.longdouble).nmant >= 63


class JplephemBodies:
    """Geocentric Moon and Sun (m, m/s) and the GMs, from ``jplephem.ephem`` alone."""

    def __init__(self, package: str, epoch_tdb: tuple[float, float]):
        from jplephem.ephem import Ephemeris

        self.eph = Ephemeris(importlib.import_module(package))
        self.epoch = epoch_tdb
        to_si = (self.eph.AU * 1e3) ** 3 / SECONDS_PER_DAY**2
        gmb = self.eph.GMB * to_si
        self.gm_earth = gmb * self.eph.EMRAT / (1 + self.eph.EMRAT)
        self.gm_moon = gmb / (1 + self.eph.EMRAT)
        self.gm_sun = self.eph.GMS * to_si

    def _dates(self, t_s):
        t = np.atleast_1d(np.asarray(t_s, dtype=np.longdouble))
        tdb = np.full(t.shape, np.longdouble(self.epoch[0]))
        tdb2 = np.longdouble(self.epoch[1]) + t / np.longdouble(SECONDS_PER_DAY)
        return tdb, tdb2

    def states(self, t_s) -> np.ndarray:
        """``(n, 2, 6)`` geocentric Moon and Sun states, m and m/s."""
        tdb, tdb2 = self._dates(t_s)
        e = self.eph
        moon_p, moon_v = e.position_and_velocity("moon", tdb, tdb2)
        emb_p, emb_v = e.position_and_velocity("earthmoon", tdb, tdb2)
        sun_p, sun_v = e.position_and_velocity("sun", tdb, tdb2)
        earth_p = emb_p - moon_p * e.earth_share
        earth_v = emb_v - moon_v * e.earth_share
        moon = np.concatenate([moon_p * 1e3, moon_v * 1e3 / SECONDS_PER_DAY]).T
        sun = np.concatenate([(sun_p - earth_p) * 1e3, (sun_v - earth_v) * 1e3 / SECONDS_PER_DAY]).T
        return np.stack([moon, sun], axis=1)

    def positions(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Geocentric Moon and Sun positions (m) at one time: the oracle's right-hand side."""
        tdb, tdb2 = self._dates(t_s)
        e = self.eph
        moon = e.position("moon", tdb, tdb2)[:, 0]
        emb = e.position("earthmoon", tdb, tdb2)[:, 0]
        sun = e.position("sun", tdb, tdb2)[:, 0]
        return moon * 1e3, (sun - (emb - moon * e.earth_share)) * 1e3


# ---------------------------------------------------------------------------------------------
# Initial states at the epoch
# ---------------------------------------------------------------------------------------------


def lpf_elements() -> frames.KeplerianElements:
    """The paper's Table LPF (Moon-centred; taken here in the ephemeris' axes)."""
    e = LPF_ELEMENTS
    return frames.KeplerianElements(
        semi_major_axis_m=e["semi_major_axis_m"],
        eccentricity=e["eccentricity"],
        inclination_rad=np.radians(e["inclination_deg"]),
        raan_rad=np.radians(e["raan_deg"]),
        argument_of_periapsis_rad=np.radians(e["argument_of_periapsis_deg"]),
        true_anomaly_rad=np.radians(e["true_anomaly_deg"]),
    )


def lpf_state(moon_state_m: np.ndarray, gm_moon: float) -> np.ndarray:
    """LPF's geocentric state: the Table LPF elements about the Moon plus the Moon's state."""
    return moon_state_m + frames.keplerian_to_cartesian(lpf_elements(), gm_moon)


def synodic_to_geocentric(state_nd: np.ndarray, moon_state_m: np.ndarray, mass_ratio: float):
    """Map a CRTBP rotating nondimensional state through the instantaneous Earth-Moon frame
    (x to the Moon, z along the Moon's orbital angular momentum, unit length the Earth-Moon
    distance, unit rate the Moon's angular rate) to a geocentric state, m and m/s."""
    r, v = moon_state_m[:3], moon_state_m[3:]
    dist = np.linalg.norm(r)
    h = np.cross(r, v)
    x = r / dist
    z = h / np.linalg.norm(h)
    C = np.stack([x, np.cross(z, x), z], axis=1)
    rate = np.linalg.norm(h) / dist**2
    rel = dist * C @ (state_nd[:3] - np.array([-mass_ratio, 0.0, 0.0]))
    vel = (r @ v / dist**2) * rel + rate * np.cross(z, rel) + dist * rate * C @ state_nd[3:]
    return np.concatenate([rel, vel])


def lumio_state(moon_state_m: np.ndarray, gm_earth: float, gm_moon: float) -> np.ndarray:
    """LUMIO's geocentric state: the paper's CRTBP halo state (Table ICTable) mapped at the
    epoch (an EML2-region state, not a corrected quasi-halo)."""
    mu = gm_moon / (gm_earth + gm_moon)
    return synodic_to_geocentric(LUMIO_STATE_ROT_ND, moon_state_m, mu)


# ---------------------------------------------------------------------------------------------
# A small SPK (DAF) type-2 writer, through jplephem's own DAF class
# ---------------------------------------------------------------------------------------------


def write_spk(path: Path, segments) -> None:
    """Write an SPK kernel of type-2 (Chebyshev position) segments.

    ``segments``: ``(center, target, init_s, intlen_s, coefficients_km)`` with coefficients
    ``(n, 3, n_coef)`` lowest degree first and ``init_s`` seconds past J2000 TDB; each record
    is ``MID, RADIUS, x..., y..., z...`` and the segment ends with ``INIT, INTLEN, RSIZE, N``
    (NAIF SPK Required Reading, type 2).
    """
    from jplephem.daf import DAF, FTPSTR

    file_record = struct.pack(
        "<8sII60sIII8s603s28s297s",
        b"DAF/SPK ",
        2,
        6,
        b"liaison test kernel".ljust(60),
        2,
        2,
        3 * 1024 // 8 + 1,
        b"LTL-IEEE",
        b"\0" * 603,
        FTPSTR,
        b"\0" * 297,
    )
    with open(path, "wb+") as f:
        f.write(file_record)
        f.write(struct.pack("<ddd", 0.0, 0.0, 0.0).ljust(1024, b"\0"))  # summary record
        f.write(b" " * 1024)  # name record
        f.flush()
        daf = DAF(f)
        for center, target, init, intlen, coefficients in segments:
            n, _, n_coef = coefficients.shape
            mid = init + (np.arange(n) + 0.5) * intlen
            records = np.concatenate(
                [mid[:, None], np.full((n, 1), intlen / 2), coefficients.reshape(n, 3 * n_coef)],
                axis=1,
            )
            data = np.concatenate([records.ravel(), [init, intlen, 2 + 3 * n_coef, n]])
            summary = (init, init + n * intlen, target, center, 1, 2, 0, 0)
            daf.add_array(f"{center}->{target}".encode(), summary, data)


def lanes_step(model_id, rows, states_nd, h, n_steps, *, with_cr=False):
    """One ``integrate_fixed_lanes`` call from ``states_nd`` (LANES, 6) over ``n_steps`` steps
    of ``h`` (canonical): STMs from the identity (and, with ``with_cr``, the Cr column from
    zero), lane ``l`` with ``rows[l]``; returns (LANES, 42) or (LANES, 48). Called from Python:
    no test-only numba kernel to compile, the filter's compiled integrator is reused."""
    from liaison_cli.dynamics.lanes import LANE_SCRATCH_SIZE, LANES, integrate_fixed_lanes

    n = 48 if with_cr else 42
    y = np.zeros((n, LANES))
    y[:6] = np.asarray(states_nd, dtype=float).T
    y[6:42] = np.eye(6).reshape(36, 1)
    y = y.reshape(-1)
    K = np.empty((13, n * LANES))
    S = np.zeros(LANE_SCRATCH_SIZE)
    integrate_fixed_lanes(model_id, rows, y, 0.0, h, n_steps, True, with_cr, K, S)
    return y.reshape(n, LANES).T.copy()
