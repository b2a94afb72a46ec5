"""The filter's lanes integrator: ``LANES`` fixed-step DOP853 trajectories side by side.

:func:`integrate_fixed_lanes` is :func:`~liaison_cli.dynamics.propagate.integrate_fixed` (the
one propagator's fixed-step mode, same tableau, same step) for ``LANES`` trajectories at once,
stored component-major (structure of arrays) so that the stage sums and the model's right-hand
side vectorise over the lanes. A model with a lanes kernel (the CRTBP, the ephemeris) is one
branch of :func:`_lanes_stage`; any other model runs lane by lane through
:func:`~liaison_cli.dynamics.propagate.derivatives` (the dispatch of dynamics/kernels.py). The
batched filter (estimation/batch_filter.py) propagates its (run, spacecraft) estimates here
(docs/design/propagator.md, "Lanes").
"""

from __future__ import annotations

import numba
import numpy as np

from liaison_cli.dynamics import crtbp_lanes
from liaison_cli.dynamics import dop853_tableau as _dop853
from liaison_cli.dynamics.crtbp import CRTBP_MODEL_ID
from liaison_cli.dynamics.crtbp_lanes_step import crtbp_lanes_step
from liaison_cli.dynamics.ephemeris import (
    EPHEMERIS_MODEL_ID,
    P_GM_EARTH,
    P_GM_MOON,
    P_GM_SUN,
    P_LENGTH_M,
    P_SHADOW,
    P_SPACECRAFT,
    P_SRP,
    P_SRP_1AU,
    P_TIME_S,
    ephemeris_same_table,
    ephemeris_stage_bodies,
    shadow_factor,
    shadow_factor_gradient,
)
from liaison_cli.dynamics.propagate import derivatives
from liaison_cli.errors import InputError

# The DOP853 tableau as the one propagator uses it (dynamics/propagate.py).
_N_STAGES = _dop853.N_STAGES
_C = np.ascontiguousarray(_dop853.C[:_N_STAGES], dtype=np.float64)

#: Trajectories that :func:`integrate_fixed_lanes` advances side by side (its SIMD width).
LANES = 8
_N_MAX = 48  # state + row-major STM + the Cr column (with_cr)
_N_STM = 42  # state + row-major STM
_LANE_IN = 0  # scratch layout: stage input, component-major (component i of lane l at i*LANES+l)
_LANE_OUT = _N_MAX * LANES  # stage derivative, same layout
_LANE_MU = 2 * _N_MAX * LANES  # the lanes' CRTBP mass ratios (copied from the parameter block)
_LANE_ONE = _LANE_MU + LANES  # one lane's y, dy, acc, dadr, dadv (the per-lane fallback)
# The ephemeris lanes kernel's per-lane numbers, each LANES wide from _LANE_EPH + k * LANES:
_E_LEADER = 0  # the first lane with the same table (its Moon and Sun are this lane's)
_E_L, _E_T, _E_GME, _E_GMM, _E_GMS = 1, 2, 3, 4, 5  # units and GMs (the parameter row's)
_E_SRP, _E_KSRP = 6, 7  # SRP on (1.0) and P0 AU^2 Cr A / m
_E_MX, _E_MY, _E_MZ, _E_SX, _E_SY, _E_SZ = 8, 9, 10, 11, 12, 13  # geocentric Moon, Sun (m)
_E_NU, _E_GX, _E_GY, _E_GZ = 14, 15, 16, 17  # shadow factor and its gradient (1/m)
_E_DADR = 18  # 9 entries, row-major
_E_KUNIT = 27  # P0 AU^2 A / m: the SRP constant per unit Cr
_E_DACR = 28  # 3 entries: d acc / d Cr, canonical units (the Cr column's forcing)
_E_FIELDS = _E_DACR + 3
_LANE_EPH = _LANE_ONE + 2 * _N_MAX + 3 + 9 + 9
_LANE_COLUMNS = _LANE_EPH + _E_FIELDS * LANES  # the CRTBP's column-by-column step (crtbp_lanes)
#: Length of the scratch array ``S`` of :func:`integrate_fixed_lanes`.
LANE_SCRATCH_SIZE = _LANE_COLUMNS + crtbp_lanes.COLUMN_SCRATCH_SIZE
if crtbp_lanes.LANES != LANES:
    raise ImportError("dynamics/crtbp_lanes.py must have the lanes integrator's LANES")


# Nonzero coefficients of each tableau row (row _N_STAGES: the weights), the column step's too
_STAGE_NNZ, _STAGE_IDX, _STAGE_COEF, _ = crtbp_lanes.stage_coefficients()


@numba.njit(cache=True, error_model="numpy")
def _stage_sum(out, y, K, h, s, nw):
    """``out[:nw] = y[:nw] + h sum_j c[s, j] K[j, :nw]`` over the nonzero coefficients of tableau
    row ``s`` (``s = _N_STAGES``: the weights), four terms per pass; ``out`` may be ``y``."""
    for m in range(nw):
        out[m] = y[m]
    nnz = _STAGE_NNZ[s]
    p = 0
    while p < nnz:
        r = min(nnz - p, 4)
        j0 = _STAGE_IDX[s, p]
        j1 = _STAGE_IDX[s, p + 1] if r > 1 else 0
        j2 = _STAGE_IDX[s, p + 2] if r > 2 else 0
        j3 = _STAGE_IDX[s, p + 3] if r > 3 else 0
        a0 = h * _STAGE_COEF[s, p]
        a1 = h * _STAGE_COEF[s, p + 1] if r > 1 else 0.0
        a2 = h * _STAGE_COEF[s, p + 2] if r > 2 else 0.0
        a3 = h * _STAGE_COEF[s, p + 3] if r > 3 else 0.0
        if r == 4:
            for m in range(nw):
                out[m] += (a0 * K[j0, m] + a1 * K[j1, m]) + (a2 * K[j2, m] + a3 * K[j3, m])
        elif r == 3:
            for m in range(nw):
                out[m] += (a0 * K[j0, m] + a1 * K[j1, m]) + a2 * K[j2, m]
        elif r == 2:
            for m in range(nw):
                out[m] += a0 * K[j0, m] + a1 * K[j1, m]
        else:
            for m in range(nw):
                out[m] += a0 * K[j0, m]
        p += r


@numba.njit(cache=True, error_model="numpy", inline="always")
def _crtbp_derivatives_lanes(S, with_stm):
    """The CRTBP's :func:`derivatives` for all lanes: ``S[_LANE_IN:]`` -> ``S[_LANE_OUT:]``.

    The same formulas as ``crtbp.crtbp_acceleration_partials`` (the gravity gradient taken
    symmetric), written lane-innermost on one array at fixed offsets so that the loop over lanes
    vectorises (no aliasing to rule out; ``error_model="numpy"`` keeps the divisions
    branch-free: a zero distance gives inf/NaN, as a collision should). Lane ``l``'s mass ratio
    (``params[l, 0]`` of :func:`integrate_fixed_lanes`) is read from its copy at
    ``S[_LANE_MU + l]`` (:func:`_lanes_stage` stages it): read from
    another array inside the loop, every lane's load would have to wait for the previous
    lane's stores (which might alias it) and the loop would not vectorise (twice slower).
    """
    for lane in range(LANES):
        v0 = S[_LANE_IN + 3 * LANES + lane]
        v1 = S[_LANE_IN + 4 * LANES + lane]
        v2 = S[_LANE_IN + 5 * LANES + lane]
        a0, a1, a2, g00, g01, g02, g11, g12, g22 = crtbp_lanes.crtbp_lane_rates(
            S[_LANE_MU + lane],
            S[_LANE_IN + lane],
            S[_LANE_IN + LANES + lane],
            S[_LANE_IN + 2 * LANES + lane],
            v0,
            v1,
            v2,
        )
        S[_LANE_OUT + lane] = v0
        S[_LANE_OUT + LANES + lane] = v1
        S[_LANE_OUT + 2 * LANES + lane] = v2
        S[_LANE_OUT + 3 * LANES + lane] = a0
        S[_LANE_OUT + 4 * LANES + lane] = a1
        S[_LANE_OUT + 5 * LANES + lane] = a2
        if with_stm:
            # d(Phi)/dt = [[0, I], [G, Omega]] Phi, G the (symmetric) gravity gradient
            for j in range(6):
                p0 = S[_LANE_IN + (6 + j) * LANES + lane]
                p1 = S[_LANE_IN + (12 + j) * LANES + lane]
                p2 = S[_LANE_IN + (18 + j) * LANES + lane]
                q0 = S[_LANE_IN + (24 + j) * LANES + lane]
                q1 = S[_LANE_IN + (30 + j) * LANES + lane]
                q2 = S[_LANE_IN + (36 + j) * LANES + lane]
                S[_LANE_OUT + (6 + j) * LANES + lane] = q0
                S[_LANE_OUT + (12 + j) * LANES + lane] = q1
                S[_LANE_OUT + (18 + j) * LANES + lane] = q2
                S[_LANE_OUT + (24 + j) * LANES + lane] = g00 * p0 + g01 * p1 + g02 * p2 + 2.0 * q1
                S[_LANE_OUT + (30 + j) * LANES + lane] = g01 * p0 + g11 * p1 + g12 * p2 - 2.0 * q0
                S[_LANE_OUT + (36 + j) * LANES + lane] = g02 * p0 + g12 * p1 + g22 * p2


@numba.njit(cache=True, inline="always")
def _at(field, lane):
    """Index in ``S`` of the ephemeris lanes kernel's ``field`` (``_E_*``) of lane ``lane``."""
    return _LANE_EPH + field * LANES + lane


@numba.njit(cache=True)
def _ephemeris_lanes_setup(params, S):
    """Stage each lane's units, GMs and SRP constant from its parameter row ``params[l]`` in
    ``S`` (once per :func:`integrate_fixed_lanes` call), and its leader: the first lane with
    the same table (``ephemeris_same_table``), whose Moon and Sun it takes."""
    for lane in range(LANES):
        p = params[lane]
        leader = lane
        for j in range(lane):
            if S[_at(_E_LEADER, j)] == j and ephemeris_same_table(params[j], p):
                leader = j
                break
        S[_at(_E_LEADER, lane)] = leader
        S[_at(_E_L, lane)] = p[P_LENGTH_M]
        S[_at(_E_T, lane)] = p[P_TIME_S]
        S[_at(_E_GME, lane)] = p[P_GM_EARTH]
        S[_at(_E_GMM, lane)] = p[P_GM_MOON]
        S[_at(_E_GMS, lane)] = p[P_GM_SUN]
        on = p[P_SRP] != 0.0
        o = int(p[P_SPACECRAFT])
        S[_at(_E_SRP, lane)] = 1.0 if on else 0.0
        S[_at(_E_KSRP, lane)] = p[P_SRP_1AU] * p[o] * p[o + 1] / p[o + 2] if on else 0.0
        S[_at(_E_KUNIT, lane)] = p[P_SRP_1AU] * p[o + 1] / p[o + 2] if on else 0.0


@numba.njit(cache=True, error_model="numpy", inline="always")
def _point_mass_lane(gm, dx, dy, dz, sign, a, D):
    """``ephemeris._add_point_mass`` on values, the same arithmetic: the acceleration ``a``
    (3-tuple) and its partials ``D`` (9-tuple, row-major) plus a point mass ``gm`` at ``d``
    (body - spacecraft)."""
    d2 = dx * dx + dy * dy + dz * dz
    d1 = np.sqrt(d2)
    c = gm / (d2 * d1)
    k = 3.0 * c / d2
    a = (a[0] + sign * c * dx, a[1] + sign * c * dy, a[2] + sign * c * dz)
    D = (
        D[0] + sign * (k * dx * dx - c),
        D[1] + sign * (k * dx * dy),
        D[2] + sign * (k * dx * dz),
        D[3] + sign * (k * dy * dx),
        D[4] + sign * (k * dy * dy - c),
        D[5] + sign * (k * dy * dz),
        D[6] + sign * (k * dz * dx),
        D[7] + sign * (k * dz * dy),
        D[8] + sign * (k * dz * dz - c),
    )
    return a, D


@numba.njit(cache=True, error_model="numpy", inline="always")
def _ephemeris_bodies_and_shadow(t, S, params, with_stm):
    """The Moon and Sun of every lane at the canonical time ``t``, evaluated once per table
    (the leaders of :func:`_ephemeris_lanes_setup`), and each lit lane's shadow factor with
    its gradient (branches, asin, acos: lane by lane) into ``S``."""
    for lane in range(LANES):
        leader = int(S[_at(_E_LEADER, lane)])
        if leader == lane:
            b = ephemeris_stage_bodies(t, params[lane])
            for i in range(6):
                S[_at(_E_MX + i, lane)] = b[i]
        else:
            for i in range(6):
                S[_at(_E_MX + i, lane)] = S[_at(_E_MX + i, leader)]
    for lane in range(LANES):
        nu, gx, gy, gz = 1.0, 0.0, 0.0, 0.0
        if S[_at(_E_SRP, lane)] != 0.0:
            L = S[_at(_E_L, lane)]
            rx = S[_LANE_IN + lane] * L
            ry = S[_LANE_IN + LANES + lane] * L
            rz = S[_LANE_IN + 2 * LANES + lane] * L
            mx, my, mz = S[_at(_E_MX, lane)], S[_at(_E_MY, lane)], S[_at(_E_MZ, lane)]
            sx, sy, sz = S[_at(_E_SX, lane)], S[_at(_E_SY, lane)], S[_at(_E_SZ, lane)]
            model = int(params[lane, P_SHADOW])
            if with_stm:
                nu, gx, gy, gz = shadow_factor_gradient(
                    rx, ry, rz, mx, my, mz, sx, sy, sz, model, params[lane]
                )
            else:
                nu = shadow_factor(rx, ry, rz, mx, my, mz, sx, sy, sz, model, params[lane])
        S[_at(_E_NU, lane)] = nu
        S[_at(_E_GX, lane)] = gx
        S[_at(_E_GY, lane)] = gy
        S[_at(_E_GZ, lane)] = gz


@numba.njit(cache=True, error_model="numpy", inline="always")
def _ephemeris_derivatives_lanes(t, S, params, with_stm, with_cr):
    """The ephemeris' :func:`derivatives` for all lanes at the canonical time ``t``:
    ``S[_LANE_IN:]`` -> ``S[_LANE_OUT:]``, equal to it bit for bit: the arithmetic of
    ``ephemeris.ephemeris_acceleration_bodies`` and ``propagate._rates`` in the same order,
    lane-innermost so that the loops over lanes vectorise (``lit`` and ``grad`` select what the
    scalar kernel's branches add). ``with_cr``: also the Cr column (components 42-47,
    :func:`_cr_column_lanes`)."""
    _ephemeris_bodies_and_shadow(t, S, params, with_stm)
    if with_stm:  # the loops over lanes without a branch inside, so that they vectorise
        for lane in range(LANES):
            _ephemeris_lane(S, lane, True)
        _variational_lanes(S)
        if with_cr:
            _cr_column_lanes(S)
    else:
        for lane in range(LANES):
            _ephemeris_lane(S, lane, False)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _ephemeris_lane(S, lane, partials):
    """Lane ``lane`` of :func:`_ephemeris_derivatives_lanes`: the acceleration, and with
    ``partials`` its ``da/dr`` into ``S``."""
    L = S[_at(_E_L, lane)]
    T = S[_at(_E_T, lane)]
    rx = S[_LANE_IN + lane] * L
    ry = S[_LANE_IN + LANES + lane] * L
    rz = S[_LANE_IN + 2 * LANES + lane] * L
    mx, my, mz = S[_at(_E_MX, lane)], S[_at(_E_MY, lane)], S[_at(_E_MZ, lane)]
    sx, sy, sz = S[_at(_E_SX, lane)], S[_at(_E_SY, lane)], S[_at(_E_SZ, lane)]
    a = (0.0, 0.0, 0.0)
    D = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    a, D = _point_mass_lane(S[_at(_E_GME, lane)], -rx, -ry, -rz, 1.0, a, D)
    gm = S[_at(_E_GMM, lane)]
    a, D = _point_mass_lane(gm, mx - rx, my - ry, mz - rz, 1.0, a, D)
    b2 = mx * mx + my * my + mz * mz
    cb = gm / (b2 * np.sqrt(b2))
    a = (a[0] - cb * mx, a[1] - cb * my, a[2] - cb * mz)
    gm = S[_at(_E_GMS, lane)]
    a, D = _point_mass_lane(gm, sx - rx, sy - ry, sz - rz, 1.0, a, D)
    b2 = sx * sx + sy * sy + sz * sz
    cb = gm / (b2 * np.sqrt(b2))
    a = (a[0] - cb * sx, a[1] - cb * sy, a[2] - cb * sz)
    # SRP where lit: a repulsive point mass nu k at the Sun, then the shadow's own partial
    k = S[_at(_E_KSRP, lane)]
    nu = S[_at(_E_NU, lane)]
    lit = (S[_at(_E_SRP, lane)] != 0.0) & (nu > 0.0)
    a2, D2 = _point_mass_lane(nu * k, sx - rx, sy - ry, sz - rz, -1.0, a, D)
    scale = T * T / L
    S[_LANE_OUT + 3 * LANES + lane] = (a2[0] if lit else a[0]) * scale
    S[_LANE_OUT + 4 * LANES + lane] = (a2[1] if lit else a[1]) * scale
    S[_LANE_OUT + 5 * LANES + lane] = (a2[2] if lit else a[2]) * scale
    for i in range(3):
        S[_LANE_OUT + i * LANES + lane] = S[_LANE_IN + (3 + i) * LANES + lane]
    if partials:
        g0, g1, g2 = S[_at(_E_GX, lane)], S[_at(_E_GY, lane)], S[_at(_E_GZ, lane)]
        grad = (g0 != 0.0) | (g1 != 0.0) | (g2 != 0.0)
        p0, p1, p2 = rx - sx, ry - sy, rz - sz
        rho2 = p0 * p0 + p1 * p1 + p2 * p2
        c = k / (rho2 * np.sqrt(rho2))
        D = D2 if lit else D
        tt = T * T
        # d acc / d Cr: the SRP acceleration per unit Cr (ephemeris_parameter_partials)
        w = nu * S[_at(_E_KUNIT, lane)] / (rho2 * np.sqrt(rho2)) * scale if lit else 0.0
        S[_at(_E_DACR, lane)] = w * p0
        S[_at(_E_DACR + 1, lane)] = w * p1
        S[_at(_E_DACR + 2, lane)] = w * p2
        _store_dadr(S, lane, 0, D[0] + c * p0 * g0 if grad else D[0], tt)
        _store_dadr(S, lane, 1, D[1] + c * p0 * g1 if grad else D[1], tt)
        _store_dadr(S, lane, 2, D[2] + c * p0 * g2 if grad else D[2], tt)
        _store_dadr(S, lane, 3, D[3] + c * p1 * g0 if grad else D[3], tt)
        _store_dadr(S, lane, 4, D[4] + c * p1 * g1 if grad else D[4], tt)
        _store_dadr(S, lane, 5, D[5] + c * p1 * g2 if grad else D[5], tt)
        _store_dadr(S, lane, 6, D[6] + c * p2 * g0 if grad else D[6], tt)
        _store_dadr(S, lane, 7, D[7] + c * p2 * g1 if grad else D[7], tt)
        _store_dadr(S, lane, 8, D[8] + c * p2 * g2 if grad else D[8], tt)


@numba.njit(cache=True, inline="always")
def _store_dadr(S, lane, m, value, tt):
    """``da/dr`` entry ``m`` (row-major) of lane ``lane``, scaled to canonical units."""
    S[_at(_E_DADR + m, lane)] = value * tt


@numba.njit(cache=True, error_model="numpy", inline="always")
def _variational_lanes(S):
    """``d(Phi)/dt = [[0, I], [da/dr, 0]] Phi`` for all lanes, ``da/dr`` from ``S``: the sums of
    ``propagate._rates`` in its order, ``da/dv = 0`` terms included (bit for bit)."""
    for lane in range(LANES):
        d00, d01, d02 = S[_at(_E_DADR, lane)], S[_at(_E_DADR + 1, lane)], S[_at(_E_DADR + 2, lane)]
        d10, d11, d12 = (
            S[_at(_E_DADR + 3, lane)],
            S[_at(_E_DADR + 4, lane)],
            S[_at(_E_DADR + 5, lane)],
        )
        d20, d21, d22 = (
            S[_at(_E_DADR + 6, lane)],
            S[_at(_E_DADR + 7, lane)],
            S[_at(_E_DADR + 8, lane)],
        )
        for j in range(6):
            p0 = S[_LANE_IN + (6 + j) * LANES + lane]
            p1 = S[_LANE_IN + (12 + j) * LANES + lane]
            p2 = S[_LANE_IN + (18 + j) * LANES + lane]
            q0 = S[_LANE_IN + (24 + j) * LANES + lane]
            q1 = S[_LANE_IN + (30 + j) * LANES + lane]
            q2 = S[_LANE_IN + (36 + j) * LANES + lane]
            S[_LANE_OUT + (6 + j) * LANES + lane] = q0
            S[_LANE_OUT + (12 + j) * LANES + lane] = q1
            S[_LANE_OUT + (18 + j) * LANES + lane] = q2
            S[_LANE_OUT + (24 + j) * LANES + lane] = (
                (0.0 + (d00 * p0 + 0.0 * q0)) + (d01 * p1 + 0.0 * q1)
            ) + (d02 * p2 + 0.0 * q2)
            S[_LANE_OUT + (30 + j) * LANES + lane] = (
                (0.0 + (d10 * p0 + 0.0 * q0)) + (d11 * p1 + 0.0 * q1)
            ) + (d12 * p2 + 0.0 * q2)
            S[_LANE_OUT + (36 + j) * LANES + lane] = (
                (0.0 + (d20 * p0 + 0.0 * q0)) + (d21 * p1 + 0.0 * q1)
            ) + (d22 * p2 + 0.0 * q2)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _cr_column_lanes(S):
    """The Cr column ``psi = d x / d Cr`` (components 42-47 of each lane, canonical units):
    ``d(psi)/dt = [[0, I], [da/dr, 0]] psi + [0; da/dCr]``, ``psi(t_0) = 0``, ``da/dr`` and
    ``da/dCr`` from ``S`` (the one propagator's parameter column, ``propagate._rates``)."""
    for lane in range(LANES):
        d00, d01, d02 = S[_at(_E_DADR, lane)], S[_at(_E_DADR + 1, lane)], S[_at(_E_DADR + 2, lane)]
        d10, d11, d12 = (
            S[_at(_E_DADR + 3, lane)],
            S[_at(_E_DADR + 4, lane)],
            S[_at(_E_DADR + 5, lane)],
        )
        d20, d21, d22 = (
            S[_at(_E_DADR + 6, lane)],
            S[_at(_E_DADR + 7, lane)],
            S[_at(_E_DADR + 8, lane)],
        )
        p0 = S[_LANE_IN + _N_STM * LANES + lane]
        p1 = S[_LANE_IN + (_N_STM + 1) * LANES + lane]
        p2 = S[_LANE_IN + (_N_STM + 2) * LANES + lane]
        S[_LANE_OUT + _N_STM * LANES + lane] = S[_LANE_IN + (_N_STM + 3) * LANES + lane]
        S[_LANE_OUT + (_N_STM + 1) * LANES + lane] = S[_LANE_IN + (_N_STM + 4) * LANES + lane]
        S[_LANE_OUT + (_N_STM + 2) * LANES + lane] = S[_LANE_IN + (_N_STM + 5) * LANES + lane]
        S[_LANE_OUT + (_N_STM + 3) * LANES + lane] = (
            d00 * p0 + d01 * p1 + d02 * p2 + S[_at(_E_DACR, lane)]
        )
        S[_LANE_OUT + (_N_STM + 4) * LANES + lane] = (
            d10 * p0 + d11 * p1 + d12 * p2 + S[_at(_E_DACR + 1, lane)]
        )
        S[_LANE_OUT + (_N_STM + 5) * LANES + lane] = (
            d20 * p0 + d21 * p1 + d22 * p2 + S[_at(_E_DACR + 2, lane)]
        )


@numba.njit(cache=True)
def _derivatives_lanes_one_by_one(model_id, t, S, params, with_stm):
    """Any model's :func:`derivatives` for all lanes, one lane at a time (no SIMD), lane ``l``
    with its parameters ``params[l]`` (``params`` (LANES, p))."""
    n = 42 if with_stm else 6
    o = _LANE_ONE
    y = S[o : o + n]
    dy = S[o + _N_MAX : o + _N_MAX + n]
    acc = S[o + 2 * _N_MAX : o + 2 * _N_MAX + 3]
    dadr = S[o + 2 * _N_MAX + 3 : o + 2 * _N_MAX + 12].reshape((3, 3))
    dadv = S[o + 2 * _N_MAX + 12 : o + 2 * _N_MAX + 21].reshape((3, 3))
    for lane in range(LANES):
        for i in range(n):
            y[i] = S[_LANE_IN + i * LANES + lane]
        derivatives(model_id, t, y, params[lane], dy, with_stm, acc, dadr, dadv)
        for i in range(n):
            S[_LANE_OUT + i * LANES + lane] = dy[i]


@numba.njit(cache=True, error_model="numpy")
def _lanes_stage(model_id, t, S, params, with_stm, with_cr, K, s, nw):
    """``K[s] = f(t, S[_LANE_IN:])`` for all lanes: the lanes version of the dispatch point
    :func:`model_acceleration` (a model without a lanes kernel goes lane by lane; a model
    without Cr keeps a zero Cr column)."""
    if model_id == CRTBP_MODEL_ID:
        if s == 0:  # a step's first stage: stage the lanes' mass ratios in S
            for lane in range(LANES):
                S[_LANE_MU + lane] = params[lane, 0]
        _crtbp_derivatives_lanes(S, with_stm)
    elif model_id == EPHEMERIS_MODEL_ID:
        _ephemeris_derivatives_lanes(t, S, params, with_stm, with_cr)
    else:
        _derivatives_lanes_one_by_one(model_id, t, S, params, with_stm)
    if with_cr and model_id != EPHEMERIS_MODEL_ID:
        for m in range(_N_STM * LANES, _N_MAX * LANES):
            S[_LANE_OUT + m] = 0.0
    for m in range(nw):
        K[s, m] = S[_LANE_OUT + m]


@numba.njit(cache=True, error_model="numpy")
def integrate_fixed_lanes(model_id, params, y, t0, t1, n_steps, with_stm, with_cr, K, S):
    """:func:`~liaison_cli.dynamics.propagate.integrate_fixed` for ``LANES`` trajectories at
    once, equal to it to rounding.

    ``y`` (``n * LANES``, ``n`` = 42 with the STM, 48 with the STM and the Cr column
    (``with_cr``, which needs ``with_stm``), 6 with neither) holds the lanes component-major:
    component ``i`` of lane ``l`` at ``y[i * LANES + l]``; it is advanced in place from ``t0`` to
    ``t1`` in ``n_steps`` equal DOP853 steps: components 0-5 the state, 6-41 the row-major
    6 x 6 STM, 42-47 the Cr column ``d x / d Cr`` (the ephemeris' SRP coefficient, row
    ``params[l, params[l, P_SPACECRAFT]]``; zero for a model without one; start it at 0).
    ``K`` is ``(13, n * LANES)`` workspace and ``S``
    ``(LANE_SCRATCH_SIZE,)``. Lanes are independent: fill unused ones with any finite state.
    ``params`` ``(LANES, p)`` holds each lane's model parameters (the model's
    ``kernel_params``, one row per trajectory: the ephemeris' rows differ in the spacecraft's
    Cr, area and mass, the CRTBP repeats its ``mu``), so one batch may mix parameter values.
    The lanes kernels' right-hand sides equal ``derivatives`` lane by lane (the ephemeris' bit
    for bit, tests/unit/dynamics/test_ephemeris_propagation.py; the CRTBP's to rounding, its
    gravity gradient taken symmetric).
    The stage sums add up to four stages per pass (fewer loads and stores), so results differ
    from ``integrate_fixed`` in the last bits only
    (tests/unit/estimation/test_batch_filter_speed_equivalence.py). Each step evaluates its first
    stage afresh (no first-same-as-last reuse), so a single step costs 12 evaluations, not 13.
    """
    h = (t1 - t0) / n_steps
    if model_id == CRTBP_MODEL_ID and with_stm and not with_cr:
        # the same bits, 1.65-1.8x faster: the STM column by column (dynamics/crtbp_lanes.py)
        C = S[_LANE_COLUMNS:]
        for lane in range(LANES):
            C[crtbp_lanes.O_MU + lane] = params[lane, 0]
        for _ in range(n_steps):
            crtbp_lanes_step(y, h, C)
    else:
        _integrate_stages(model_id, params, y, t0, h, n_steps, with_stm, with_cr, K, S)


@numba.njit(cache=True, error_model="numpy")
def _integrate_stages(model_id, params, y, t0, h, n_steps, with_stm, with_cr, K, S):
    """:func:`integrate_fixed_lanes`' ``n_steps`` steps of length ``h`` from ``t0``, stage by
    stage over every component (any model; the CRTBP with its STM takes the column-by-column
    step of dynamics/crtbp_lanes.py instead, with the same results)."""
    nw = (_N_MAX if with_cr else _N_STM if with_stm else 6) * LANES
    t = t0
    if model_id == EPHEMERIS_MODEL_ID:
        _ephemeris_lanes_setup(params, S)
    for _ in range(n_steps):
        # one call site of _lanes_stage with a run-time stage index: a literal 0 for the
        # first stage compiled a second version of it (numba types a constant argument as a
        # literal), ~20 s of every cold compile
        for s in range(_N_STAGES):
            if s == 0:
                for m in range(nw):
                    S[_LANE_IN + m] = y[m]
            else:
                _stage_sum(S, y, K, h, s, nw)
            _lanes_stage(model_id, t + _C[s] * h, S, params, with_stm, with_cr, K, s, nw)
        _stage_sum(y, y, K, h, _N_STAGES, nw)
        t += h


@numba.njit(cache=True, parallel=True)
def _fixed_step_stms(model_id, params, y0, length, n_steps, with_cr):
    """Each row of ``y0`` (N, 6) propagated over ``length`` (internal units) in ``n_steps``
    equal DOP853 steps with an identity STM, ``LANES`` at a time: returns ``(N, 6, 6)`` STMs
    (NaN rows where a lane's result is not finite). ``with_cr`` must be False; it is an
    argument so that the integrator is called with the filter kernel's argument types (one
    compiled version of it serves both)."""
    N = y0.shape[0]
    p = params.shape[0]
    out = np.empty((N, 6, 6))
    for g in numba.prange((N + LANES - 1) // LANES):
        y = np.empty(_N_MAX * LANES)
        K = np.empty((_N_STAGES + 1, _N_MAX * LANES))
        S = np.zeros(LANE_SCRATCH_SIZE)
        PL = np.empty((LANES, p))
        for lane in range(LANES):
            b = min(g * LANES + lane, N - 1)  # idle lanes: a copy of the last row
            for i in range(p):
                PL[lane, i] = params[i]
            for i in range(6):
                y[i * LANES + lane] = y0[b, i]
            for i in range(36):
                y[(6 + i) * LANES + lane] = 0.0
            for i in range(6):
                y[(6 + 7 * i) * LANES + lane] = 1.0
        integrate_fixed_lanes(model_id, PL, y, 0.0, length, n_steps, True, with_cr, K, S)
        for lane in range(LANES):
            b = g * LANES + lane
            if b >= N:
                break
            ok = True
            for i in range(_N_STM):
                if not np.isfinite(y[i * LANES + lane]):
                    ok = False
            for i in range(6):
                for j in range(6):
                    out[b, i, j] = y[(6 + 6 * i + j) * LANES + lane] if ok else np.nan
    return out


def fixed_step_transitions(
    model_id: int, params: np.ndarray, states: np.ndarray, length: float, n_steps: int
) -> np.ndarray:
    """Return ``Phi(length, 0)`` ``(N, 6, 6)`` of each state ``(N, 6)`` (the model's internal
    units, ``params`` its ``kernel_params`` row), from ``n_steps`` fixed DOP853 steps of the
    lanes integrator, parallel over groups of ``LANES``; NaN for a state whose propagation is
    not finite.

    Raises
    ------
    InputError
        For ``params`` other than one row (a fleet's per-spacecraft rows: one call per row).
    """
    row = np.ascontiguousarray(params, dtype=np.float64)
    if row.ndim != 1:
        raise InputError(f"params must be one kernel_params row (p,), got shape {row.shape}")
    return _fixed_step_stms(
        int(model_id),
        row,
        np.ascontiguousarray(states, dtype=np.float64).reshape(-1, 6),
        float(length),
        int(n_steps),
        False,
    )
