"""Ephemeris force model: Earth, Moon and Sun point masses (JPL ephemeris) and cannonball solar
radiation pressure with a conical or cylindrical shadow of the Earth and the Moon.

The frame is Earth-centred with the ephemeris' axes (ICRF for DE405 / DE421 / DE44x, so GCRF;
EME2000 differs by the IERS frame bias: docs/design/ephemeris.md).  The acceleration of a
spacecraft at ``r`` (geocentric) is

    a = -GM_E r / |r|^3 + sum_{b = Moon, Sun} GM_b [ (r_b - r) / |r_b - r|^3 - r_b / |r_b|^3 ]
        + nu P0 (AU / rho)^2 Cr A / m  (r - r_S) / rho,        rho = |r - r_S|,

the second term with the indirect (Earth-acceleration) part, the last the solar radiation
pressure along the Sun-to-spacecraft line, ``nu`` in [0, 1] the fraction of the solar disc
visible (1 in full sun).  The kernel works in the canonical Earth-Moon units of the CRTBP
(so the propagator's tolerances mean the same for both models) and converts to SI inside.

Kernel parameters, one flat float64 array ``[model header | shared ephemeris table |
per-spacecraft (Cr, area_m2, mass_kg)]``: the header (units, GMs, switches, radii, SRP
constants, the spacecraft block's offset), then the packed Chebyshev table
(ephemeris_data.pack_tables), then the three spacecraft numbers last, so that per-lane
parameters ``(lanes, p)`` differ only in their tail (``params[P_SPACECRAFT]`` says where).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import ClassVar

import numba
import numpy as np

from liaison_cli import constants, frames
from liaison_cli.dynamics import ephemeris_data
from liaison_cli.dynamics.ephemeris_data import Ephemeris, body_positions
from liaison_cli.dynamics.model import DynamicParameter
from liaison_cli.errors import InputError
from liaison_cli.frames import CanonicalUnits, Frame, Primary

#: Model identifier of the ephemeris model in the propagator's dispatch (dynamics/propagate.py).
EPHEMERIS_MODEL_ID = 1

#: Shadow models (``shadow:`` in a scenario) and their kernel codes.
SHADOW_CODES = {"none": 0, "cylindrical": 1, "conical": 2}
_SHADOW_NONE, _SHADOW_CYLINDRICAL, _SHADOW_CONICAL = 0, 1, 2

# Header of the kernel parameters (indices).
P_LENGTH_M = 0  # canonical length unit, m
P_TIME_S = 1  # canonical time unit, s
P_GM_EARTH = 2  # m^3/s^2
P_GM_MOON = 3
P_GM_SUN = 4
P_SRP = 5  # 1.0: solar radiation pressure on
P_SHADOW = 6  # SHADOW_CODES
P_RADIUS_EARTH = 7  # m (shadow)
P_RADIUS_MOON = 8
P_RADIUS_SUN = 9
P_SRP_1AU = 10  # P0 AU^2, N m^2 / m^2 * m^2 = N (pressure at 1 AU times AU^2)
P_TABLE = 11  # offset of the packed ephemeris table
P_SPACECRAFT = 12  # offset of the per-spacecraft block (Cr, area_m2, mass_kg)
MODEL_HEADER_SIZE = 13
#: Length of the per-spacecraft block at the end of the kernel parameters.
SPACECRAFT_SIZE = 3
_NO_PARAMETERS: Mapping[str, DynamicParameter] = MappingProxyType({})


@dataclass(frozen=True, slots=True, kw_only=True)
class SpacecraftSurface:
    """A spacecraft's cannonball solar-radiation-pressure properties.

    Parameters
    ----------
    reflectivity : float
        ``Cr`` in [1, 2] for a physical surface (1 absorbs, 2 mirrors); any value >= 0 is
        accepted (an estimated Cr may wander).
    area_m2 : float
        Cross-section facing the Sun, m^2, >= 0.
    mass_kg : float
        Mass, kg, > 0.
    """

    reflectivity: float
    area_m2: float
    mass_kg: float

    def __post_init__(self) -> None:
        for name, value, ok in (
            ("reflectivity", self.reflectivity, self.reflectivity >= 0),
            ("area_m2", self.area_m2, self.area_m2 >= 0),
            ("mass_kg", self.mass_kg, self.mass_kg > 0),
        ):
            if not (math.isfinite(value) and ok):
                raise InputError(
                    f"SpacecraftSurface.{name} must be a finite number "
                    f"{'> 0' if name == 'mass_kg' else '>= 0'}, got {value!r}"
                )

    def as_array(self) -> np.ndarray:
        """``(3,)`` the kernel's per-spacecraft block: Cr, area (m^2), mass (kg)."""
        return np.array([self.reflectivity, self.area_m2, self.mass_kg], dtype=np.float64)


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class EphemerisSystem:
    """The ephemeris force model over one arc, as the propagator sees it.

    Build it with :meth:`create`.  States are Earth-centred, the ephemeris' axes (GCRF for the
    JPL DE files), SI at the propagator's boundary (``propagate``), canonical Earth-Moon units
    inside (``units``); times are seconds past ``epoch_tdb_jd``.

    Attributes
    ----------
    ephemeris_name : str
    epoch_tdb_jd : tuple[float, float]
        The epoch of ``t = 0``, a two-part TDB Julian date.
    span_s : tuple[float, float]
        The arc the packed table covers, s past the epoch (a propagation outside it fails
        with a non-finite state).
    gm_earth_m3_s2, gm_moon_m3_s2, gm_sun_m3_s2 : float
    solar_radiation_pressure : bool
    shadow : str
        ``none``, ``cylindrical`` or ``conical``.
    spacecraft : SpacecraftSurface | None
        Whose SRP the kernel applies (required when ``solar_radiation_pressure``).
    units : CanonicalUnits
    table : np.ndarray
        The packed Chebyshev table (ephemeris_data.pack_tables).
    fleet : tuple[SpacecraftSurface | None, ...]
        The surfaces of a scenario's spacecraft, in scenario order (:meth:`for_fleet`); empty
        for a model of one spacecraft. With a fleet, :attr:`kernel_params` is ``(n_sc, p)``,
        one row per spacecraft (what the filter's per-lane parameters take), and
        :func:`liaison_cli.dynamics.fleet.propagate_fleet` propagates each spacecraft with its
        own row (``propagate`` takes one parameter array per call).

    The Dynamics protocol (dynamics/model.py): the frame is Earth-centred inertial with the
    ephemeris' axes (GCRF for the JPL DE files), which does not rotate
    (``frame_rate_rad_s = 0``); the model depends on time (``is_autonomous = False``); it has
    with solar radiation pressure on, one STM parameter column: ``reflectivity`` (each
    spacecraft's Cr, dimensionless; :func:`ephemeris_parameter_partials`), which the filter
    estimates or considers (docs/design/filters.md, "Dynamic parameters").
    """

    ephemeris_name: str
    epoch_tdb_jd: tuple[float, float]
    span_s: tuple[float, float]
    gm_earth_m3_s2: float
    gm_moon_m3_s2: float
    gm_sun_m3_s2: float
    solar_radiation_pressure: bool
    shadow: str
    spacecraft: SpacecraftSurface | None
    units: CanonicalUnits
    table: np.ndarray = field(repr=False)
    name: str = "ephemeris"
    model_id: int = EPHEMERIS_MODEL_ID
    fleet: tuple[SpacecraftSurface | None, ...] = ()

    # -- the Dynamics protocol (dynamics/model.py) -------------------------------------------
    model: ClassVar[str] = "ephemeris"
    frame: ClassVar[Frame] = Frame.EARTH_CENTRED_INERTIAL
    frame_rate_rad_s: ClassVar[float] = 0.0
    is_autonomous: ClassVar[bool] = False

    @property
    def parameters(self) -> Mapping[str, DynamicParameter]:
        """``reflectivity`` (Cr, the first number of the spacecraft block) with solar radiation
        pressure on; none without it (the acceleration does not depend on Cr then)."""
        if not self.solar_radiation_pressure:
            return _NO_PARAMETERS
        index = MODEL_HEADER_SIZE + self.table.size
        return MappingProxyType({"reflectivity": DynamicParameter(index=index, unit="1")})

    def body_position_m(self, body: Primary, t_s: np.ndarray | float) -> np.ndarray:
        """Return ``(*shape(t_s), 3)`` geocentric positions (m, ephemeris axes) of the Earth
        (zero: the frame's origin) or the Moon (the packed ephemeris) at ``t_s`` s past the
        epoch."""
        t = np.asarray(t_s, dtype=float)
        if Primary(body) is Primary.EARTH:
            return np.zeros(t.shape + (3,))
        moon = self.body_states_m(t.reshape(-1))[:, 0, :3]
        return moon.reshape(t.shape + (3,))

    @property
    def n_spacecraft(self) -> int:
        """Rows of :attr:`kernel_params` (1 without a fleet)."""
        return max(1, len(self.fleet))

    def for_fleet(self, surfaces: tuple[SpacecraftSurface | None, ...]) -> EphemerisSystem:
        """The same model for several spacecraft, each with its own surface (None: no SRP
        data, allowed only with SRP off)."""
        if self.solar_radiation_pressure and any(s is None for s in surfaces):
            raise InputError("solar radiation pressure needs every spacecraft's surface")
        return replace(self, fleet=tuple(surfaces), spacecraft=None)

    def for_spacecraft(self, i: int) -> EphemerisSystem:
        """The one-spacecraft model of fleet member ``i`` (itself without a fleet)."""
        if not self.fleet:
            return self
        return replace(self, spacecraft=self.fleet[i], fleet=())

    @classmethod
    def create(
        cls,
        ephemeris: Ephemeris | str,
        *,
        epoch_tdb_jd: tuple[float, float],
        span_s: tuple[float, float],
        solar_radiation_pressure: bool = False,
        shadow: str = "conical",
        spacecraft: SpacecraftSurface | None = None,
        gm_overrides_m3_s2: dict[str, float] | None = None,
    ) -> EphemerisSystem:
        """Load (if a name or path) and cut the ephemeris for the arc ``span_s`` (s past the
        epoch).  ``gm_overrides_m3_s2`` may replace ``earth``, ``moon``, ``sun`` GMs.

        Raises
        ------
        EphemerisError
            Unknown ephemeris, unreadable kernel, or an arc outside its coverage.
        InputError
            Unknown shadow model or GM key, SRP on without a spacecraft.
        """
        eph = (
            ephemeris
            if isinstance(ephemeris, Ephemeris)
            else ephemeris_data.load_ephemeris(ephemeris)
        )
        if shadow not in SHADOW_CODES:
            raise InputError(f"shadow must be one of {', '.join(SHADOW_CODES)}, got {shadow!r}")
        if solar_radiation_pressure and spacecraft is None:
            raise InputError(
                "solar radiation pressure needs the spacecraft's reflectivity, area_m2 and "
                "mass_kg (a SpacecraftSurface)"
            )
        gms = {"earth": eph.gm_earth_m3_s2, "moon": eph.gm_moon_m3_s2, "sun": eph.gm_sun_m3_s2}
        for key, value in (gm_overrides_m3_s2 or {}).items():
            if key not in gms:
                raise InputError(f"GM override key must be one of {', '.join(gms)}, got {key!r}")
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"GM override {key!r} must be a positive number, got {value!r}")
            gms[key] = float(value)
        lo, hi = sorted(float(s) for s in span_s)
        return cls(
            ephemeris_name=eph.name,
            epoch_tdb_jd=(float(epoch_tdb_jd[0]), float(epoch_tdb_jd[1])),
            span_s=(lo, hi),
            gm_earth_m3_s2=gms["earth"],
            gm_moon_m3_s2=gms["moon"],
            gm_sun_m3_s2=gms["sun"],
            solar_radiation_pressure=bool(solar_radiation_pressure),
            shadow=shadow,
            spacecraft=spacecraft,
            units=CanonicalUnits(
                length_m=constants.EARTH_MOON_LENGTH_UNIT_M,
                time_s=constants.EARTH_MOON_TIME_UNIT_S,
            ),
            table=ephemeris_data.pack_tables(eph, epoch_tdb_jd, lo, hi),
        )

    def with_spacecraft(self, spacecraft: SpacecraftSurface) -> EphemerisSystem:
        """The same model for another spacecraft (its Cr, area and mass)."""
        return replace(self, spacecraft=spacecraft)

    # -- the propagator's view (dynamics/propagate.py) --------------------------------------
    @property
    def model_header(self) -> np.ndarray:
        """``(MODEL_HEADER_SIZE,)`` the header of :attr:`kernel_params`."""
        h = np.zeros(MODEL_HEADER_SIZE)
        h[P_LENGTH_M] = self.units.length_m
        h[P_TIME_S] = self.units.time_s
        h[P_GM_EARTH] = self.gm_earth_m3_s2
        h[P_GM_MOON] = self.gm_moon_m3_s2
        h[P_GM_SUN] = self.gm_sun_m3_s2
        h[P_SRP] = 1.0 if self.solar_radiation_pressure else 0.0
        h[P_SHADOW] = SHADOW_CODES[self.shadow]
        h[P_RADIUS_EARTH] = constants.RADIUS_EARTH_EQUATORIAL_M
        h[P_RADIUS_MOON] = constants.RADIUS_MOON_M
        h[P_RADIUS_SUN] = constants.RADIUS_SUN_M
        h[P_SRP_1AU] = (
            constants.SOLAR_RADIATION_PRESSURE_1AU_N_M2 * constants.ASTRONOMICAL_UNIT_M**2
        )
        h[P_TABLE] = MODEL_HEADER_SIZE
        h[P_SPACECRAFT] = MODEL_HEADER_SIZE + self.table.size
        return h

    @property
    def kernel_params(self) -> np.ndarray:
        """``[model header | shared ephemeris table | Cr, area_m2, mass_kg]`` (module doc);
        ``(n_sc, p)``, one row per fleet member, with a fleet."""
        if self.fleet:
            return np.stack([self.for_spacecraft(i)._params() for i in range(len(self.fleet))])
        return self._params()

    def _params(self) -> np.ndarray:
        sc = self.spacecraft.as_array() if self.spacecraft is not None else np.zeros(3)
        return np.concatenate([self.model_header, self.table, sc])

    # -- plain-numpy views for checks and tools ----------------------------------------------
    def body_states_m(self, t_s: np.ndarray) -> np.ndarray:
        """``(n, 2, 6)`` geocentric Moon and Sun states (m, m/s) at ``t_s`` (s past the epoch)."""
        return ephemeris_data.geocentric_moon_sun(self.table, t_s)

    def moon_acceleration_m_s2(self, t_s: np.ndarray) -> np.ndarray:
        """``(n, 3)`` the geocentric Moon's acceleration (m/s^2) at ``t_s`` (s past the epoch):
        the central difference of the ephemeris' own velocities over +-10 s (truncation
        ~(10 s x 2.7e-6 rad/s)^2 / 6 ~ 1e-10 relative; the table is cut with 1 min to spare)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        h = 10.0
        ahead = self.body_states_m(t + h)[:, 0, 3:]
        behind = self.body_states_m(t - h)[:, 0, 3:]
        return (ahead - behind) / (2.0 * h)

    def em_synodic_to_geocentric(self, state_rot_nd: np.ndarray, t_s: float = 0.0) -> np.ndarray:
        """Map ``(..., 6)`` CRTBP rotating nondimensional states to geocentric states (m, m/s)
        through the instantaneous Earth-Moon frame at ``t_s``: origin at the barycentre
        (``mu = GM_M / (GM_E + GM_M)`` of this model), x to the ephemeris' Moon, z along its
        orbital angular momentum, unit length the Earth-Moon distance, unit rate the Moon's
        instantaneous angular rate (the rate of change of the frame's pulsation and its
        plane's turn are taken at the instant).  The CRTBP halo mapped at the epoch, before any
        correction (issue 12 item 4)."""
        moon = self.body_states_m(np.atleast_1d(float(t_s)))[0, 0]
        return frames.synodic_to_geocentric(state_rot_nd, moon, self.mass_ratio)

    @property
    def mass_ratio(self) -> float:
        """``mu = GM_M / (GM_E + GM_M)`` of this model's GMs."""
        return self.gm_moon_m3_s2 / (self.gm_earth_m3_s2 + self.gm_moon_m3_s2)

    def acceleration_si(self, t_s: float, state_si: np.ndarray) -> tuple[np.ndarray, ...]:
        """Return ``(a (3,), da/dr (3, 3), da/dv (3, 3))`` in SI at one time and state."""
        params = self._params()
        acc, dadr, dadv = np.empty(3), np.empty((3, 3)), np.empty((3, 3))
        y = np.asarray(state_si, dtype=np.float64) / self.units.state_scale
        ephemeris_acceleration_partials(
            float(t_s) / self.units.time_s, y, params, acc, dadr, dadv, True
        )
        T, L = self.units.time_s, self.units.length_m
        return acc * L / T**2, dadr / T**2, dadv / T

    def shadow_factor(self, t_s: float, position_m: np.ndarray) -> float:
        """``nu`` in [0, 1], the visible fraction of the solar disc at a geocentric position."""
        p = self._params()
        mx, my, mz, sx, sy, sz = body_positions(p, int(p[P_TABLE]), float(t_s))
        r = np.asarray(position_m, dtype=np.float64)
        return float(
            shadow_factor(r[0], r[1], r[2], mx, my, mz, sx, sy, sz, SHADOW_CODES[self.shadow], p)
        )

    def shadow_gradient(self, t_s: float, position_m: np.ndarray) -> tuple[float, np.ndarray]:
        """``(nu, dnu/dr (3,) in 1/m)`` at a geocentric position: what the STM's SRP partial
        uses (zero gradient for the cylinder and in full sun or umbra)."""
        p = self._params()
        mx, my, mz, sx, sy, sz = body_positions(p, int(p[P_TABLE]), float(t_s))
        r = np.asarray(position_m, dtype=np.float64)
        nu, gx, gy, gz = shadow_factor_gradient(
            r[0], r[1], r[2], mx, my, mz, sx, sy, sz, SHADOW_CODES[self.shadow], p
        )
        return float(nu), np.array([gx, gy, gz])


# ---------------------------------------------------------------------------------------------
# Shadow functions (Montenbruck & Gill, Satellite Orbits, 2000, section 3.4.2)
# ---------------------------------------------------------------------------------------------


#: How far below ``cos(a + b)`` the cosine of the discs' separation must be for
#: :func:`conical_fraction_gradient` to take full sun without evaluating ``a``, ``b``, ``c``.
FULL_SUN_MARGIN = 1e-10


@numba.njit(cache=True, inline="always")
def conical_fraction_gradient(dx, dy, dz, sx, sy, sz, body_radius, sun_radius):
    """Fraction ``nu`` of the solar disc visible past one spherical body (conical model) and
    its gradient with respect to the spacecraft position: ``(nu, dnu/dx, dnu/dy, dnu/dz)``.

    ``d`` is the spacecraft relative to the occulting body, ``s`` the Sun relative to the
    spacecraft (m).  With the apparent radii ``a = asin(R_sun / |s|)``, ``b = asin(R / |d|)``
    and separation ``c`` between the body's and the Sun's centres seen from the spacecraft:
    1 if ``c >= a + b`` (taken first from ``cos c < cos(a + b)`` when clearly so: no inverse
    trigonometry in full sun), 0 if ``c <= b - a`` (umbra), ``1 - b^2 / a^2`` if ``c <= a - b``
    (annular), otherwise ``1 - A / (pi a^2)`` with ``A`` the lens where the two discs overlap.
    The gradient uses ``dA/da = 2 a alpha``, ``dA/db = 2 b beta``, ``dA/dc = -2 y`` (``alpha``,
    ``beta`` the half-angles of the lens' arcs, ``2 y`` its chord) and the gradients of
    ``a``, ``b``, ``c`` in ``r`` (``d`` and ``s`` both move with it).
    """
    dn = math.sqrt(dx * dx + dy * dy + dz * dz)
    sn = math.sqrt(sx * sx + sy * sy + sz * sz)
    if dn <= body_radius:
        return 0.0, 0.0, 0.0, 0.0  # inside the body
    sin_a = min(1.0, sun_radius / sn)
    sin_b = body_radius / dn
    cos_c = -(dx * sx + dy * sy + dz * sz) / (dn * sn)
    cos_c = max(-1.0, min(1.0, cos_c))
    # full sun without the inverse trigonometry: c > a + b <=> cos c < cos(a + b), with a
    # margin (1e-10 in cos, >= 1e-10 rad) far above the rounding of either side
    cos_ab = math.sqrt((1.0 - sin_a * sin_a) * (1.0 - sin_b * sin_b)) - sin_a * sin_b
    if cos_c < cos_ab - FULL_SUN_MARGIN:
        return 1.0, 0.0, 0.0, 0.0
    a = math.asin(sin_a)
    b = math.asin(sin_b)
    c = math.acos(cos_c)
    if c >= a + b:
        return 1.0, 0.0, 0.0, 0.0
    if c <= b - a:
        return 0.0, 0.0, 0.0, 0.0
    if c <= a - b:
        nu = 1.0 - (b * b) / (a * a)
        nu_a = 2.0 * b * b / (a * a * a)
        nu_b = -2.0 * b / (a * a)
        nu_c = 0.0
    else:
        x = (c * c + a * a - b * b) / (2.0 * c)
        y = math.sqrt(max(0.0, a * a - x * x))
        alpha = math.acos(max(-1.0, min(1.0, x / a)))
        beta = math.acos(max(-1.0, min(1.0, (c - x) / b)))
        area = a * a * alpha + b * b * beta - c * y
        nu = 1.0 - area / (math.pi * a * a)
        if nu <= 0.0 or nu >= 1.0:
            return min(1.0, max(0.0, nu)), 0.0, 0.0, 0.0
        nu_a = 2.0 * (area - a * a * alpha) / (math.pi * a * a * a)
        nu_b = -2.0 * b * beta / (math.pi * a * a)
        nu_c = 2.0 * y / (math.pi * a * a)
    # unit vectors; grad a = R_S / (|s|^2 cos a) s_hat, grad b = -R / (|d|^2 cos b) d_hat
    ux, uy, uz = dx / dn, dy / dn, dz / dn
    wx, wy, wz = sx / sn, sy / sn, sz / sn
    ka = sun_radius / (sn * sn * math.cos(a))
    kb = -body_radius / (dn * dn * math.cos(b))
    gx = nu_a * ka * wx + nu_b * kb * ux
    gy = nu_a * ka * wy + nu_b * kb * uy
    gz = nu_a * ka * wz + nu_b * kb * uz
    sin_c = math.sqrt(max(0.0, 1.0 - cos_c * cos_c))
    if nu_c != 0.0 and sin_c > 0.0:
        # cos c = -d_hat . s_hat; d(d_hat)/dr = (I - d d^T)/|d|, d(s_hat)/dr = -(I - s s^T)/|s|
        q = ux * wx + uy * wy + uz * wz
        kc = nu_c / sin_c  # grad c = -grad(cos c) / sin c = grad(d_hat . s_hat) / sin c
        gx += kc * ((wx - q * ux) / dn - (ux - q * wx) / sn)
        gy += kc * ((wy - q * uy) / dn - (uy - q * wy) / sn)
        gz += kc * ((wz - q * uz) / dn - (uz - q * wz) / sn)
    return nu, gx, gy, gz


@numba.njit(cache=True, inline="always")
def conical_visible_fraction(dx, dy, dz, sx, sy, sz, body_radius, sun_radius):
    """``nu`` alone of :func:`conical_fraction_gradient`."""
    return conical_fraction_gradient(dx, dy, dz, sx, sy, sz, body_radius, sun_radius)[0]


@numba.njit(cache=True, inline="always")
def cylindrical_visible_fraction(dx, dy, dz, ux, uy, uz, body_radius):
    """1 or 0: is the spacecraft (``d`` relative to the body, m) outside the cylinder of radius
    ``body_radius`` behind the body along the Sun direction ``u`` (unit vector from the body
    to the Sun)?"""
    along = dx * ux + dy * uy + dz * uz
    if along >= 0.0:
        return 1.0
    px = dx - along * ux
    py = dy - along * uy
    pz = dz - along * uz
    return 1.0 if px * px + py * py + pz * pz > body_radius * body_radius else 0.0


@numba.njit(cache=True)
def shadow_factor(rx, ry, rz, mx, my, mz, sx, sy, sz, model, params):
    """``nu`` for a geocentric spacecraft position ``r`` with the Moon at ``m`` and the Sun at
    ``s`` (geocentric, m): the product of the Earth's and the Moon's visible fractions (a
    spacecraft eclipsed by both at once is rare; the product is then an upper bound of the
    darkness, docs/design/ephemeris.md)."""
    if model == _SHADOW_NONE:
        return 1.0
    re = params[P_RADIUS_EARTH]
    rm = params[P_RADIUS_MOON]
    if model == _SHADOW_CONICAL:
        rs = params[P_RADIUS_SUN]
        ex, ey, ez = sx - rx, sy - ry, sz - rz  # Sun relative to the spacecraft
        nu = conical_visible_fraction(rx, ry, rz, ex, ey, ez, re, rs)
        if nu > 0.0:
            nu *= conical_visible_fraction(rx - mx, ry - my, rz - mz, ex, ey, ez, rm, rs)
        return nu
    # cylindrical: the Sun's direction from each body
    sn = math.sqrt(sx * sx + sy * sy + sz * sz)
    nu = cylindrical_visible_fraction(rx, ry, rz, sx / sn, sy / sn, sz / sn, re)
    if nu > 0.0:
        qx, qy, qz = sx - mx, sy - my, sz - mz
        qn = math.sqrt(qx * qx + qy * qy + qz * qz)
        nu *= cylindrical_visible_fraction(rx - mx, ry - my, rz - mz, qx / qn, qy / qn, qz / qn, rm)
    return nu


@numba.njit(cache=True, inline="always")
def shadow_factor_gradient(rx, ry, rz, mx, my, mz, sx, sy, sz, model, params):
    """:func:`shadow_factor` and its gradient in the spacecraft position (zero for the
    cylinder, whose factor is a step): ``(nu, dnu/dx, dnu/dy, dnu/dz)``."""
    if model != _SHADOW_CONICAL:
        return shadow_factor(rx, ry, rz, mx, my, mz, sx, sy, sz, model, params), 0.0, 0.0, 0.0
    rs = params[P_RADIUS_SUN]
    ex, ey, ez = sx - rx, sy - ry, sz - rz
    ne, gex, gey, gez = conical_fraction_gradient(
        rx, ry, rz, ex, ey, ez, params[P_RADIUS_EARTH], rs
    )
    nm, gmx, gmy, gmz = conical_fraction_gradient(
        rx - mx, ry - my, rz - mz, ex, ey, ez, params[P_RADIUS_MOON], rs
    )
    return ne * nm, nm * gex + ne * gmx, nm * gey + ne * gmy, nm * gez + ne * gmz


# ---------------------------------------------------------------------------------------------
# The kernel
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True, inline="always")
def _add_point_mass(gm, dx, dy, dz, acc, dadr, with_partials, sign):
    """``acc += sign * gm d / |d|^3`` and ``dadr += -sign * gm (I/|d|^3 - 3 d d^T / |d|^5)``
    (``d`` = body - spacecraft, so d/dr = -I)."""
    d2 = dx * dx + dy * dy + dz * dz
    d1 = math.sqrt(d2)
    c = gm / (d2 * d1)
    acc[0] += sign * c * dx
    acc[1] += sign * c * dy
    acc[2] += sign * c * dz
    if with_partials:
        k = 3.0 * c / d2
        dv = (dx, dy, dz)
        for i in range(3):
            for j in range(3):
                g = k * dv[i] * dv[j]
                if i == j:
                    g -= c
                dadr[i, j] += sign * g


@numba.njit(cache=True)
def ephemeris_acceleration_partials(t, y, params, acc, dadr, dadv, with_partials):
    """Fill ``acc`` (3,) and, if ``with_partials``, ``dadr``/``dadv`` (3, 3), canonical units.

    ``t`` is the canonical time past the epoch, ``y`` the canonical Earth-centred state.  The
    conical shadow's own gradient is included (the cylinder's is zero almost everywhere);
    ``da/dv = 0``. :func:`ephemeris_stage_bodies` then :func:`ephemeris_acceleration_bodies`.
    """
    b = ephemeris_stage_bodies(t, params)
    ephemeris_acceleration_bodies(y, params, b, acc, dadr, dadv, with_partials)


@numba.njit(cache=True)
def ephemeris_parameter_partials(t, y, params, param_index, dadp):
    """Fill ``dadp[:, c]`` (3, p) with ``d acc / d params[param_index[c]]`` (canonical units):
    the one parameter is the spacecraft's Cr (``params[P_SPACECRAFT]``), whose partial is the
    SRP acceleration per unit Cr, ``nu P0 AU^2 A / m (r - r_S) / rho^3`` (zero in full shadow
    or with SRP off; tests/unit/dynamics/test_reflectivity_column.py checks it and the lanes'
    column against central differences). Any other index gives NaN columns."""
    o = int(params[P_SPACECRAFT])
    L = params[P_LENGTH_M]
    T = params[P_TIME_S]
    cx = cy = cz = 0.0
    if params[P_SRP] != 0.0:
        mx, my, mz, sx, sy, sz = ephemeris_stage_bodies(t, params)
        rx, ry, rz = y[0] * L, y[1] * L, y[2] * L
        model = int(params[P_SHADOW])
        nu = shadow_factor(rx, ry, rz, mx, my, mz, sx, sy, sz, model, params)
        px, py, pz = rx - sx, ry - sy, rz - sz
        rho2 = px * px + py * py + pz * pz
        w = nu * params[P_SRP_1AU] * params[o + 1] / params[o + 2] / (rho2 * math.sqrt(rho2))
        scale = T * T / L
        cx, cy, cz = w * px * scale, w * py * scale, w * pz * scale
    for c in range(param_index.shape[0]):
        ok = param_index[c] == o
        dadp[0, c] = cx if ok else np.nan
        dadp[1, c] = cy if ok else np.nan
        dadp[2, c] = cz if ok else np.nan


@numba.njit(cache=True, inline="always")
def ephemeris_stage_bodies(t, params):
    """``(xm, ym, zm, xs, ys, zs)``: the geocentric Moon and Sun (m) at the canonical time ``t``
    from the table in ``params``: what every state at ``t`` shares (the filter's lanes evaluate
    it once per stage for all lanes with the same table, dynamics/kernels.py)."""
    return body_positions(params, int(params[P_TABLE]), t * params[P_TIME_S])


@numba.njit(cache=True, inline="always")
def ephemeris_same_table(params_a, params_b):
    """Do two kernel parameter rows give the same :func:`ephemeris_stage_bodies` at every time:
    the same time unit, table offset and packed table (they may differ in the rest, e.g. the
    spacecraft block)?"""
    if params_a[P_TIME_S] != params_b[P_TIME_S] or params_a[P_TABLE] != params_b[P_TABLE]:
        return False
    if params_a[P_SPACECRAFT] != params_b[P_SPACECRAFT]:
        return False
    differ = 0  # counted without an early exit, so that the loop vectorises
    for i in range(int(params_a[P_TABLE]), int(params_a[P_SPACECRAFT])):
        differ += params_a[i] != params_b[i]
    return differ == 0


@numba.njit(cache=True, inline="always")
def ephemeris_acceleration_bodies(y, params, bodies, acc, dadr, dadv, with_partials):
    """:func:`ephemeris_acceleration_partials` with the Moon and Sun positions ``bodies`` given
    (:func:`ephemeris_stage_bodies` at the state's time): the same arithmetic."""
    L = params[P_LENGTH_M]
    T = params[P_TIME_S]
    rx, ry, rz = y[0] * L, y[1] * L, y[2] * L
    mx, my, mz, sx, sy, sz = bodies
    for i in range(3):
        acc[i] = 0.0
    if with_partials:
        for i in range(3):
            for j in range(3):
                dadr[i, j] = 0.0
                dadv[i, j] = 0.0
    # central body: d = -r
    _add_point_mass(params[P_GM_EARTH], -rx, -ry, -rz, acc, dadr, with_partials, 1.0)
    # third bodies, direct and indirect (the indirect term does not depend on r)
    for b in range(2):
        gm = params[P_GM_MOON] if b == 0 else params[P_GM_SUN]
        bx, by, bz = (mx, my, mz) if b == 0 else (sx, sy, sz)
        _add_point_mass(gm, bx - rx, by - ry, bz - rz, acc, dadr, with_partials, 1.0)
        b2 = bx * bx + by * by + bz * bz
        cb = gm / (b2 * math.sqrt(b2))
        acc[0] -= cb * bx
        acc[1] -= cb * by
        acc[2] -= cb * bz
    if params[P_SRP] != 0.0:
        o = int(params[P_SPACECRAFT])
        k = params[P_SRP_1AU] * params[o] * params[o + 1] / params[o + 2]
        model = int(params[P_SHADOW])
        if with_partials:
            nu, gx, gy, gz = shadow_factor_gradient(
                rx, ry, rz, mx, my, mz, sx, sy, sz, model, params
            )
        else:
            nu = shadow_factor(rx, ry, rz, mx, my, mz, sx, sy, sz, model, params)
            gx = gy = gz = 0.0
        if nu > 0.0:
            # a = nu k (r - r_S) / rho^3: the same form as a repulsive point mass nu k at the Sun
            _add_point_mass(nu * k, sx - rx, sy - ry, sz - rz, acc, dadr, with_partials, -1.0)
        if with_partials and (gx != 0.0 or gy != 0.0 or gz != 0.0):
            # the shadow's own partial: k (r - r_S) / rho^3 (grad nu)^T
            px, py, pz = rx - sx, ry - sy, rz - sz
            rho2 = px * px + py * py + pz * pz
            c = k / (rho2 * math.sqrt(rho2))
            pv = (px, py, pz)
            gv = (gx, gy, gz)
            for i in range(3):
                for j in range(3):
                    dadr[i, j] += c * pv[i] * gv[j]
    scale = T * T / L
    for i in range(3):
        acc[i] *= scale
    if with_partials:
        for i in range(3):
            for j in range(3):
                dadr[i, j] *= T * T


# ---------------------------------------------------------------------------------------------
# CRTBP results at a real epoch: the rotating frame mapped to EME2000 (exports, OPM a priori)
# ---------------------------------------------------------------------------------------------

#: What :func:`crtbp_to_eme2000` does, in words an OEM's COMMENT lines can carry.
CRTBP_TO_EME2000_METHOD = (
    "CRTBP rotating states mapped at each epoch through the instantaneous Earth-Moon frame of "
    "the {ephemeris} Moon (x Earth->Moon, z along the Moon's orbital angular momentum, unit "
    "length the Earth-Moon distance, CRTBP time unit {time_unit_s:.3f} s), geocentric, then "
    "rotated from ICRF to EME2000 by the IERS 2003 frame bias (ERFA bp00)"
)


def moon_states_m(
    ephemeris: EphemerisSystem | Ephemeris | str,
    t_s: np.ndarray,
    *,
    epoch_tdb_jd: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the geocentric Moon's states ``(n, 6)`` (m, m/s, the ephemeris' axes) and
    accelerations ``(n, 3)`` (m/s^2, central difference of its velocities) at ``t_s`` ``(n,)``
    s past the epoch: the instantaneous Earth-Moon frame's inputs
    (``frames.synodic_to_geocentric`` / ``geocentric_to_synodic``).

    ``ephemeris`` is a model (its Moon, over its arc) or an ephemeris name or SPK path
    (``de405``, ``de421``, ``*.bsp``), then cut over ``[min(t_s), max(t_s)]`` at
    ``epoch_tdb_jd`` (required with a name: ValueError without). EphemerisError: an unknown
    or unreadable ephemeris, or epochs outside its coverage.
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


def crtbp_to_eme2000(
    states_rot_nd: np.ndarray,
    t_s: np.ndarray,
    *,
    epoch_tdb_jd: tuple[float, float],
    mass_ratio: float,
    time_unit_s: float,
    ephemeris: Ephemeris | str = "de405",
) -> np.ndarray:
    """Return geocentric EME2000 states ``(n, 6)`` (m, m/s) of CRTBP rotating states
    ``(n, 6)`` (nondimensional) at ``t_s`` (n,) seconds past the epoch (TDB).

    Each sample goes through the instantaneous Earth-Moon frame at its own time
    (frames.synodic_to_geocentric with the CRTBP's ``time_unit_s``, so velocities are the
    derivatives of positions, the plane's turn included), then through the frame bias
    (frames.icrf_to_eme2000).  :data:`CRTBP_TO_EME2000_METHOD` says so in words.
    """
    moon, acc = moon_states_m(ephemeris, t_s, epoch_tdb_jd=epoch_tdb_jd)
    geo = frames.synodic_to_geocentric(states_rot_nd, moon, mass_ratio, time_unit_s, acc)
    return frames.icrf_to_eme2000(geo)


def eme2000_to_crtbp(
    states_m: np.ndarray,
    t_s: np.ndarray,
    *,
    epoch_tdb_jd: tuple[float, float],
    mass_ratio: float,
    time_unit_s: float,
    ephemeris: Ephemeris | str = "de405",
) -> np.ndarray:
    """The inverse of :func:`crtbp_to_eme2000` (same arguments, same conventions)."""
    moon, acc = moon_states_m(ephemeris, t_s, epoch_tdb_jd=epoch_tdb_jd)
    geo = frames.eme2000_to_icrf(states_m)
    return frames.geocentric_to_synodic(geo, moon, mass_ratio, time_unit_s, acc)
