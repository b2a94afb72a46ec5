"""Frames, canonical units and orbital elements: every conversion between them lives here.

Legend
------
``rot``  Earth-Moon barycentric rotating (synodic) frame of the CRTBP: +x from the barycentre
         to the Moon, +z along the orbital angular momentum.
``in``   Earth-Moon barycentric inertial frame, aligned with ``rot`` at t = 0 (the paper's
         assumption that "the two frames coincide at the initial time").
``mci``  Moon-centred inertial, ``eci`` Earth-centred inertial: ``in`` shifted to a primary.
``nd``   CRTBP nondimensional units (length unit, time unit, mass ratio); ``si`` m, m/s, s.

States are ``(..., 6)`` arrays ``[x, y, z, vx, vy, vz]``; any leading axes broadcast.
See docs/design/frames.md for the derivation of the rotation-rate matrix and the notes on
the paper's typos.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import erfa
import numpy as np


class Frame(enum.Enum):
    """Reference frames a state can be expressed in."""

    EM_ROTATING = "em_rotating"
    EM_INERTIAL = "em_inertial"
    MOON_CENTRED_INERTIAL = "moon_centred_inertial"
    EARTH_CENTRED_INERTIAL = "earth_centred_inertial"


class Primary(enum.Enum):
    """A primary body of the Earth-Moon CRTBP."""

    EARTH = "earth"
    MOON = "moon"


# ---------------------------------------------------------------------------------------------
# Canonical units: the one place where nondimensional and SI quantities meet.
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class CanonicalUnits:
    """Length and time units of a nondimensional system, and the conversions they define.

    Parameters
    ----------
    length_m : float
        Length unit, m.
    time_s : float
        Time unit, s (the inverse of the mean motion of the primaries).
    """

    length_m: float
    time_s: float

    @property
    def velocity_m_s(self) -> float:
        """Velocity unit, m/s."""
        return self.length_m / self.time_s

    @property
    def state_scale(self) -> np.ndarray:
        """Diagonal of ``S = diag(L, L, L, L/T, L/T, L/T)`` with ``state_si = S @ state_nd``."""
        v = self.velocity_m_s
        return np.array([self.length_m] * 3 + [v] * 3)

    def state_to_si(self, state_nd: np.ndarray) -> np.ndarray:
        """Return ``(..., 6)`` nondimensional states in m and m/s."""
        return np.asarray(state_nd, dtype=float) * self.state_scale

    def state_from_si(self, state_si: np.ndarray) -> np.ndarray:
        """Return ``(..., 6)`` states in m and m/s as nondimensional states."""
        return np.asarray(state_si, dtype=float) / self.state_scale

    def time_to_si(self, t_nd: np.ndarray | float) -> np.ndarray | float:
        """Return nondimensional times in seconds."""
        return np.asarray(t_nd, dtype=float) * self.time_s

    def time_from_si(self, t_s: np.ndarray | float) -> np.ndarray | float:
        """Return times in seconds as nondimensional times."""
        return np.asarray(t_s, dtype=float) / self.time_s

    def stm_to_si(self, stm_nd: np.ndarray) -> np.ndarray:
        """Return ``(..., 6, 6)`` nondimensional STMs in SI: ``Phi_si = S Phi_nd S^-1``."""
        s = self.state_scale
        return np.asarray(stm_nd, dtype=float) * s[:, None] / s[None, :]

    def stm_from_si(self, stm_si: np.ndarray) -> np.ndarray:
        """Return ``(..., 6, 6)`` SI STMs in nondimensional form: ``Phi_nd = S^-1 Phi_si S``."""
        s = self.state_scale
        return np.asarray(stm_si, dtype=float) * s[None, :] / s[:, None]

    def gm_from_si(self, gm_m3_s2: float) -> float:
        """Return a gravitational parameter in m^3/s^2 in nondimensional units."""
        return gm_m3_s2 * self.time_s**2 / self.length_m**3


# ---------------------------------------------------------------------------------------------
# Rotating <-> inertial (barycentric), nondimensional: the frame rotates at unit rate.
# ---------------------------------------------------------------------------------------------


def rotation_matrices(t_nd: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``L(t)`` and ``dL/dt`` with ``r_in = L r_rot``, each of shape ``(..., 3, 3)``.

    Notes
    -----
    ``L`` is the rotation about +z by the angle ``t`` (unit angular rate in nondimensional
    time).  Its derivative has a zero (3, 3) entry; the paper prints a 1 there, a typo
    (docs/design/frames.md).
    """
    t = np.asarray(t_nd, dtype=float)
    c, s = np.cos(t), np.sin(t)
    zero, one = np.zeros_like(t), np.ones_like(t)
    L = np.stack(
        [np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)],
        -2,
    )
    L_dot = np.stack(
        [np.stack([-s, -c, zero], -1), np.stack([c, -s, zero], -1), np.stack([zero] * 3, -1)],
        -2,
    )
    return L, L_dot


def rotating_to_inertial(state_rot_nd: np.ndarray, t_nd: np.ndarray | float) -> np.ndarray:
    """Return barycentric inertial states from rotating ones (nondimensional, ``(..., 6)``).

    ``X_in = T X_rot`` with ``T = [[L, 0], [dL/dt, L]]`` (paper, section "Dynamical Model").
    """
    x = np.asarray(state_rot_nd, dtype=float)
    L, L_dot = rotation_matrices(t_nd)
    r, v = x[..., :3], x[..., 3:]
    r_in = np.einsum("...ij,...j->...i", L, r)
    v_in = np.einsum("...ij,...j->...i", L_dot, r) + np.einsum("...ij,...j->...i", L, v)
    return np.concatenate([r_in, v_in], axis=-1)


def inertial_to_rotating(state_in_nd: np.ndarray, t_nd: np.ndarray | float) -> np.ndarray:
    """Return rotating states from barycentric inertial ones (nondimensional, ``(..., 6)``).

    ``T^-1 = [[L^T, 0], [-L^T dL/dt L^T, L^T]]``.
    """
    x = np.asarray(state_in_nd, dtype=float)
    L, L_dot = rotation_matrices(t_nd)
    Lt = np.swapaxes(L, -1, -2)
    r_in, v_in = x[..., :3], x[..., 3:]
    r = np.einsum("...ij,...j->...i", Lt, r_in)
    v = np.einsum("...ij,...j->...i", Lt, v_in - np.einsum("...ij,...j->...i", L_dot, r))
    return np.concatenate([r, v], axis=-1)


def primary_position_rot_nd(primary: Primary, mass_ratio: float) -> np.ndarray:
    """Return the fixed rotating-frame position of a primary: Earth at -mu, Moon at 1 - mu.

    The paper writes the Earth-centred shift as ``X_rot - [mu, 0, 0]``; the Earth sits at
    ``x = -mu``, so the shift is ``X_rot + [mu, 0, 0]`` (a sign typo, docs/design/frames.md).
    """
    x = -mass_ratio if primary is Primary.EARTH else 1.0 - mass_ratio
    return np.array([x, 0.0, 0.0])


def rotating_to_primary_centred_rotating(
    state_rot_nd: np.ndarray, primary: Primary, mass_ratio: float
) -> np.ndarray:
    """Return rotating-frame states relative to a primary (position shift only)."""
    x = np.array(state_rot_nd, dtype=float)
    x[..., :3] -= primary_position_rot_nd(primary, mass_ratio)
    return x


def primary_centred_rotating_to_rotating(
    state_pcr_nd: np.ndarray, primary: Primary, mass_ratio: float
) -> np.ndarray:
    """Inverse of :func:`rotating_to_primary_centred_rotating`."""
    x = np.array(state_pcr_nd, dtype=float)
    x[..., :3] += primary_position_rot_nd(primary, mass_ratio)
    return x


def primary_state_in_nd(
    primary: Primary, mass_ratio: float, t_nd: np.ndarray | float
) -> np.ndarray:
    """Return the barycentric inertial state ``(..., 6)`` of a primary at time ``t_nd``."""
    r_rot = np.broadcast_to(
        np.concatenate([primary_position_rot_nd(primary, mass_ratio), np.zeros(3)]),
        np.shape(t_nd) + (6,),
    )
    return rotating_to_inertial(r_rot, t_nd)


def primary_centred_inertial_to_rotating(
    state_pci_nd: np.ndarray, primary: Primary, mass_ratio: float, t_nd: np.ndarray | float = 0.0
) -> np.ndarray:
    """Return barycentric rotating states from primary-centred inertial ones (nondimensional).

    The primary-centred inertial frame is the barycentric inertial frame translated to the
    primary (axes parallel, aligned with ``rot`` at t = 0).  The barycentric inertial state
    is ``X_pci + X_primary(t)``; rotating it with ``T^-1`` removes the frame-rotation term
    ``omega x r``, so the rotating velocity relative to the primary is ``v_pci - z x r_pci``.
    """
    x_in = np.asarray(state_pci_nd, dtype=float) + primary_state_in_nd(primary, mass_ratio, t_nd)
    return inertial_to_rotating(x_in, t_nd)


def rotating_to_primary_centred_inertial(
    state_rot_nd: np.ndarray, primary: Primary, mass_ratio: float, t_nd: np.ndarray | float = 0.0
) -> np.ndarray:
    """Inverse of :func:`primary_centred_inertial_to_rotating`."""
    x_in = rotating_to_inertial(state_rot_nd, t_nd)
    return x_in - primary_state_in_nd(primary, mass_ratio, t_nd)


# ---------------------------------------------------------------------------------------------
# Keplerian elements <-> Cartesian (any consistent units; angles in radians).
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class KeplerianElements:
    """Classical elements of an ellipse (``e < 1``), SI and radians; fields may be arrays.

    Parameters
    ----------
    semi_major_axis_m, eccentricity, inclination_rad, raan_rad, argument_of_periapsis_rad,
    true_anomaly_rad
        The elements; ``raan`` is the right ascension of the ascending node.
    """

    semi_major_axis_m: np.ndarray | float
    eccentricity: np.ndarray | float
    inclination_rad: np.ndarray | float
    raan_rad: np.ndarray | float
    argument_of_periapsis_rad: np.ndarray | float
    true_anomaly_rad: np.ndarray | float


def keplerian_to_cartesian(elements: KeplerianElements, gm_m3_s2: float) -> np.ndarray:
    """Return the inertial Cartesian state ``(..., 6)`` in m and m/s of an elliptic orbit.

    Notes
    -----
    Perifocal position and velocity rotated by ``R3(-raan) R1(-i) R3(-argp)``
    (Vallado, *Fundamentals of Astrodynamics*, 4th ed., algorithm 10 "COE2RV").
    """
    a = np.asarray(elements.semi_major_axis_m, dtype=float)
    e = np.asarray(elements.eccentricity, dtype=float)
    i = np.asarray(elements.inclination_rad, dtype=float)
    raan = np.asarray(elements.raan_rad, dtype=float)
    argp = np.asarray(elements.argument_of_periapsis_rad, dtype=float)
    nu = np.asarray(elements.true_anomaly_rad, dtype=float)
    p = a * (1.0 - e**2)
    r = p / (1.0 + e * np.cos(nu))
    r_pf = np.stack([r * np.cos(nu), r * np.sin(nu), np.zeros_like(r)], -1)
    sqrt_gm_p = np.sqrt(gm_m3_s2 / p)
    v_pf = np.stack([-sqrt_gm_p * np.sin(nu), sqrt_gm_p * (e + np.cos(nu)), np.zeros_like(r)], -1)
    cO, sO, ci, si, cw, sw = (
        np.cos(raan),
        np.sin(raan),
        np.cos(i),
        np.sin(i),
        np.cos(argp),
        np.sin(argp),
    )
    rot = np.stack(
        [
            np.stack([cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si], -1),
            np.stack([sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si], -1),
            np.stack([sw * si, cw * si, ci], -1),
        ],
        -2,
    )
    pos = np.einsum("...ij,...j->...i", rot, r_pf)
    vel = np.einsum("...ij,...j->...i", rot, v_pf)
    return np.concatenate([pos, vel], axis=-1)


def cartesian_to_keplerian(state_m: np.ndarray, gm_m3_s2: float) -> KeplerianElements:
    """Return the classical elements of inertial states ``(..., 6)`` in m and m/s.

    Valid for elliptic, non-circular, non-equatorial orbits (the node and the periapsis must
    be defined); angles are returned in ``[0, 2 pi)``.

    Notes
    -----
    Vallado, *Fundamentals of Astrodynamics*, 4th ed., algorithm 9 "RV2COE".
    """
    x = np.asarray(state_m, dtype=float)
    r, v = x[..., :3], x[..., 3:]
    r_norm = np.linalg.norm(r, axis=-1)
    h = np.cross(r, v)
    h_norm = np.linalg.norm(h, axis=-1)
    node = np.cross(np.array([0.0, 0.0, 1.0]), h)
    node_norm = np.linalg.norm(node, axis=-1)
    e_vec = np.cross(v, h) / gm_m3_s2 - r / r_norm[..., None]
    e = np.linalg.norm(e_vec, axis=-1)
    energy = 0.5 * np.sum(v * v, axis=-1) - gm_m3_s2 / r_norm
    a = -gm_m3_s2 / (2.0 * energy)
    i = np.arccos(np.clip(h[..., 2] / h_norm, -1.0, 1.0))
    raan = np.mod(np.arctan2(node[..., 1], node[..., 0]), 2 * np.pi)
    argp = np.arccos(np.clip(np.sum(node * e_vec, -1) / (node_norm * e), -1.0, 1.0))
    argp = np.where(e_vec[..., 2] < 0.0, 2 * np.pi - argp, argp)
    nu = np.arccos(np.clip(np.sum(e_vec * r, -1) / (e * r_norm), -1.0, 1.0))
    nu = np.where(np.sum(r * v, -1) < 0.0, 2 * np.pi - nu, nu)
    return KeplerianElements(
        semi_major_axis_m=a,
        eccentricity=e,
        inclination_rad=i,
        raan_rad=raan,
        argument_of_periapsis_rad=argp,
        true_anomaly_rad=nu,
    )


def elements_to_rotating_nd(
    elements: KeplerianElements,
    primary: Primary,
    *,
    gm_m3_s2: float,
    mass_ratio: float,
    units: CanonicalUnits,
    t_nd: float = 0.0,
) -> np.ndarray:
    """Return the CRTBP rotating nondimensional state of an orbit given by primary-centred
    inertial elements (the paper's MCI -> Earth-Moon barycentric rotating conversion).

    Parameters
    ----------
    elements
        Elements about ``primary`` in its inertial frame (axes aligned with the rotating frame
        at ``t_nd``; the paper's "frames coincide at t0").
    gm_m3_s2
        The primary's GM used to turn the elements into a Cartesian state, m^3/s^2.  The
        scenario chooses which (docs/design/frames.md discusses the choice).
    """
    state_pci_si = keplerian_to_cartesian(elements, gm_m3_s2)
    return primary_centred_inertial_to_rotating(
        units.state_from_si(state_pci_si), primary, mass_ratio, t_nd
    )


def rotating_nd_to_elements(
    state_rot_nd: np.ndarray,
    primary: Primary,
    *,
    gm_m3_s2: float,
    mass_ratio: float,
    units: CanonicalUnits,
    t_nd: float = 0.0,
) -> KeplerianElements:
    """Inverse of :func:`elements_to_rotating_nd`."""
    state_pci_nd = rotating_to_primary_centred_inertial(state_rot_nd, primary, mass_ratio, t_nd)
    return cartesian_to_keplerian(units.state_to_si(state_pci_nd), gm_m3_s2)


# ---------------------------------------------------------------------------------------------
# The instantaneous (pulsating) Earth-Moon frame of a real Moon, and the IERS frame bias.
# ---------------------------------------------------------------------------------------------


def earth_moon_axes(
    moon_state_m: np.ndarray, moon_acceleration_m_s2: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(C (..., 3, 3), distance_m (...), rate_rad_s (...), omega_rad_s (..., 3))`` of
    the instantaneous Earth-Moon frame given geocentric Moon states ``(..., 6)`` (m, m/s,
    inertial axes).

    The columns of ``C`` are the frame's axes in the inertial frame: x from the Earth to the
    Moon, z along the Moon's orbital angular momentum ``h = r x v``, y completing the triad;
    ``rate = |h| / |r|^2`` is the Moon's instantaneous angular rate about z.  ``omega`` is the
    frame's angular velocity, ``rate z + omega_x x``: the turn of the orbital plane about x,
    ``omega_x = -(dz/dt) . y`` with ``dh/dt = r x a``, needs the Moon's acceleration ``a``
    (``(..., 3)``); without it ``omega_x = 0`` (a few 1e-9 rad/s, from the Sun's pull on the
    Moon's orbit).
    """
    moon = np.asarray(moon_state_m, dtype=float)
    r, v = moon[..., :3], moon[..., 3:]
    dist = np.linalg.norm(r, axis=-1)
    h = np.cross(r, v)
    h_norm = np.linalg.norm(h, axis=-1)
    x = r / dist[..., None]
    z = h / h_norm[..., None]
    y = np.cross(z, x)
    C = np.stack([x, y, z], axis=-1)
    rate = h_norm / dist**2
    omega = rate[..., None] * z
    if moon_acceleration_m_s2 is not None:
        h_dot = np.cross(r, np.asarray(moon_acceleration_m_s2, dtype=float))
        omega_x = -np.sum(h_dot * y, axis=-1) / h_norm
        omega = omega + omega_x[..., None] * x
    return C, dist, rate, omega


def synodic_to_geocentric(
    state_rot_nd: np.ndarray,
    moon_state_m: np.ndarray,
    mass_ratio: float,
    time_unit_s: float | None = None,
    moon_acceleration_m_s2: np.ndarray | None = None,
) -> np.ndarray:
    """Map CRTBP rotating states ``(..., 6)`` to geocentric inertial states (m, m/s) through
    the instantaneous Earth-Moon frame of ``moon_state_m`` (``(..., 6)``, geocentric, m, m/s).

    Position: ``r = d C (rho + [mu, 0, 0])`` (the Earth sits at ``-mu``; unit length the
    instantaneous Earth-Moon distance ``d``).  Velocity: the derivative of that position,
    ``v = (d'/d) r + omega x r + d C rho' / T``, with ``omega`` the frame's angular velocity
    (:func:`earth_moon_axes`; its plane-turn part only when ``moon_acceleration_m_s2`` is
    given) and ``T`` the time unit: ``time_unit_s`` (the CRTBP's fixed unit, so that an
    exported trajectory's velocities are the derivatives of its positions), or ``1 / rate``
    when None (the pulsating frame's own time, how a CRTBP orbit is first placed in an
    ephemeris model).
    """
    C, dist, rate, omega = earth_moon_axes(moon_state_m, moon_acceleration_m_s2)
    s = np.asarray(state_rot_nd, dtype=float)
    moon = np.asarray(moon_state_m, dtype=float)
    rho = s[..., :3] + np.array([mass_ratio, 0.0, 0.0])
    r = dist[..., None] * np.einsum("...ij,...j->...i", C, rho)
    d_rate = np.sum(moon[..., :3] * moon[..., 3:], axis=-1) / dist**2  # d'/d
    scale = dist * rate if time_unit_s is None else dist / time_unit_s
    v = (
        d_rate[..., None] * r
        + np.cross(omega, r)
        + scale[..., None] * np.einsum("...ij,...j->...i", C, s[..., 3:])
    )
    return np.concatenate([r, v], axis=-1)


def geocentric_to_synodic(
    state_m: np.ndarray,
    moon_state_m: np.ndarray,
    mass_ratio: float,
    time_unit_s: float | None = None,
    moon_acceleration_m_s2: np.ndarray | None = None,
) -> np.ndarray:
    """The inverse of :func:`synodic_to_geocentric` (same arguments, same conventions)."""
    C, dist, rate, omega = earth_moon_axes(moon_state_m, moon_acceleration_m_s2)
    x = np.asarray(state_m, dtype=float)
    moon = np.asarray(moon_state_m, dtype=float)
    r, v = x[..., :3], x[..., 3:]
    d_rate = np.sum(moon[..., :3] * moon[..., 3:], axis=-1) / dist**2
    scale = dist * rate if time_unit_s is None else dist / time_unit_s
    rho = np.einsum("...ji,...j->...i", C, r) / dist[..., None]
    w = v - d_rate[..., None] * r - np.cross(omega, r)
    rho_dot = np.einsum("...ji,...j->...i", C, w) / scale[..., None]
    return np.concatenate([rho - np.array([mass_ratio, 0.0, 0.0]), rho_dot], axis=-1)


def _frame_bias() -> np.ndarray:
    """The IERS 2003 frame bias ``B`` (ERFA ``bp00``), ``r_EME2000 = B r_GCRF``: a fixed
    rotation of about 23 mas (ICRS pole offset -16.6 and -6.8 mas, right-ascension origin
    offset -14.6 mas); constant, so any date gives it."""
    rb, _, _ = erfa.bp00(2451545.0, 0.0)
    return np.ascontiguousarray(rb)


#: ``r_EME2000 = ICRF_TO_EME2000 @ r_GCRF`` (the JPL DE ephemerides' axes are the ICRF's).
ICRF_TO_EME2000 = _frame_bias()


def icrf_to_eme2000(state: np.ndarray) -> np.ndarray:
    """Rotate ``(..., 6)`` states from ICRF/GCRF axes to EME2000 (mean equator and equinox of
    J2000) by the frame bias; position and velocity alike (the bias does not turn)."""
    x = np.asarray(state, dtype=float)
    B = ICRF_TO_EME2000
    return np.concatenate([x[..., :3] @ B.T, x[..., 3:] @ B.T], axis=-1)


def eme2000_to_icrf(state: np.ndarray) -> np.ndarray:
    """The inverse of :func:`icrf_to_eme2000`."""
    x = np.asarray(state, dtype=float)
    B = ICRF_TO_EME2000
    return np.concatenate([x[..., :3] @ B, x[..., 3:] @ B], axis=-1)
