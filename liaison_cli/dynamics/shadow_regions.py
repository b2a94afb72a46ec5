"""The pieces on which the shadow factor ``nu`` is smooth: the propagator's switching events.

The conical shadow factor (dynamics/ephemeris.py, ``conical_fraction_gradient``) is continuous,
but its derivative jumps where the spacecraft crosses the edge of a penumbra (``c = a + b``),
of an umbra (``c = b - a``) or of an annulus (``c = a - b``); the cylinder's factor is a step.
An 8th-order step across such an edge loses its order, and the 7th-order dense output inside
it, which the step's error estimate does not cover, is far worse: on the paper's LPF orbit
the interpolated truth was 1.3e-6 m/s off the dynamics next to the shadow edges, which at
3 m ranging made the filter inconsistent (docs/design/ephemeris.md, "Shadow edges").

:func:`ephemeris_region` numbers the pieces, so that the adaptive integrator
(dynamics/propagate.py, ``integrate_adaptive``) can end a step on an edge (where the region
changes) and interpolate only within one piece. The tests mirror ``conical_fraction_gradient``'s
branches one for one (tests/unit/dynamics/test_shadow_regions.py).
"""

from __future__ import annotations

import math

import numba

from liaison_cli.dynamics.ephemeris import (
    FULL_SUN_MARGIN,
    P_LENGTH_M,
    P_RADIUS_EARTH,
    P_RADIUS_MOON,
    P_RADIUS_SUN,
    P_SHADOW,
    P_SRP,
    SHADOW_CODES,
    cylindrical_visible_fraction,
    ephemeris_stage_bodies,
)

#: Region codes of one occulting body: full sun, the lens of a partial eclipse (penumbra),
#: an annular eclipse, the umbra (full shadow; for the cylinder: inside it).
FULL_SUN, PARTIAL, ANNULAR, UMBRA = 0, 1, 2, 3
_NONE, _CONICAL = SHADOW_CODES["none"], SHADOW_CODES["conical"]


@numba.njit(cache=True, inline="always")
def conical_region(dx, dy, dz, sx, sy, sz, body_radius, sun_radius):
    """The branch of ``ephemeris.conical_fraction_gradient`` that the same arguments take
    (``d`` the spacecraft relative to the body, ``s`` the Sun relative to the spacecraft, m):
    :data:`FULL_SUN`, :data:`PARTIAL`, :data:`ANNULAR` or :data:`UMBRA`."""
    dn = math.sqrt(dx * dx + dy * dy + dz * dz)
    sn = math.sqrt(sx * sx + sy * sy + sz * sz)
    if dn <= body_radius:
        return UMBRA
    sin_a = min(1.0, sun_radius / sn)
    sin_b = body_radius / dn
    cos_c = max(-1.0, min(1.0, -(dx * sx + dy * sy + dz * sz) / (dn * sn)))
    cos_ab = math.sqrt((1.0 - sin_a * sin_a) * (1.0 - sin_b * sin_b)) - sin_a * sin_b
    if cos_c < cos_ab - FULL_SUN_MARGIN:
        return FULL_SUN
    a = math.asin(sin_a)
    b = math.asin(sin_b)
    c = math.acos(cos_c)
    if c >= a + b:
        return FULL_SUN
    if c <= b - a:
        return UMBRA
    if c <= a - b:
        return ANNULAR
    return PARTIAL


@numba.njit(cache=True)
def shadow_region(rx, ry, rz, mx, my, mz, sx, sy, sz, model, params):
    """The region of a geocentric spacecraft position ``r`` (Moon at ``m``, Sun at ``s``,
    geocentric, m) for the shadow model ``model``: ``4 * earth + moon`` of the two bodies'
    codes; 0 (full sun) without a shadow. ``nu`` (``ephemeris.shadow_factor``) is smooth
    within a region and continuous (conical) or a step (cylinder) across a change."""
    if model == _NONE:
        return FULL_SUN
    re = params[P_RADIUS_EARTH]
    rm = params[P_RADIUS_MOON]
    if model == _CONICAL:
        rs = params[P_RADIUS_SUN]
        ex, ey, ez = sx - rx, sy - ry, sz - rz
        earth = conical_region(rx, ry, rz, ex, ey, ez, re, rs)
        moon = conical_region(rx - mx, ry - my, rz - mz, ex, ey, ez, rm, rs)
        return 4 * earth + moon
    sn = math.sqrt(sx * sx + sy * sy + sz * sz)
    lit = cylindrical_visible_fraction(rx, ry, rz, sx / sn, sy / sn, sz / sn, re)
    earth = FULL_SUN if lit > 0.0 else UMBRA
    qx, qy, qz = sx - mx, sy - my, sz - mz
    qn = math.sqrt(qx * qx + qy * qy + qz * qz)
    lit = cylindrical_visible_fraction(rx - mx, ry - my, rz - mz, qx / qn, qy / qn, qz / qn, rm)
    return 4 * earth + (FULL_SUN if lit > 0.0 else UMBRA)


@numba.njit(cache=True)
def ephemeris_region(t, y, params):
    """The shadow region (:func:`shadow_region`) of the canonical state ``y`` at the canonical
    time ``t`` (the kernel's units and parameters); 0 with SRP off or no shadow, where the
    acceleration is smooth everywhere."""
    model = int(params[P_SHADOW])
    if params[P_SRP] == 0.0 or model == _NONE:
        return 0
    mx, my, mz, sx, sy, sz = ephemeris_stage_bodies(t, params)
    L = params[P_LENGTH_M]
    return shadow_region(y[0] * L, y[1] * L, y[2] * L, mx, my, mz, sx, sy, sz, model, params)
