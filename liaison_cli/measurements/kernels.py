"""The one crosslink measurement model: numba range, range-rate and light-time corrected
two-way range, with their partials with respect to both ends' states, scalar and batched.

Every user computes its observables here: the measurement simulator (measurements/simulate.py),
the filter kernel (estimation/batch_filter.py), the observability Gramian and through it the
Cramér-Rao bound (analysis/observability.py, analysis/crlb.py). The numpy functions of
measurements/crosslink.py are this module's test oracle only (docs/design/measurements.md).

Legend: the *initiator* transmits the uplink and receives the downlink, so it forms the two-way
measurement; the *transponder* turns the signal around. ``x_i``, ``x_t`` are their states
``[r (m), v (m/s)]`` in one frame at the reception epoch; ``d = r_i - r_t``, ``rho = |d|``,
``u = d / rho`` the line of sight, ``w = v_i - v_t``. Partials ``d (12,)``: ``d[0:6]`` with
respect to ``x_i`` (per m, per m/s), ``d[6:12]`` with respect to ``x_t``.

Kernel codes (:data:`RANGE`, :data:`RANGE_RATE`, :data:`RANGE_LIGHT_TIME`) are what the numba
code dispatches on; ``measurements.observables.ObservableSpec.code`` derives them from the
scenario's ``Observable`` and ``light_time``, nowhere else.

The kernels use numpy's error model: coincident ends give inf/NaN (which the filter flags as a
diverged run) instead of raising.

The scalar range and range-rate functions and :func:`observe` are inline="always" (numba
inlines them into their callers, the filter kernel's measurement update among them: a call
would bind each array argument with an atomic reference count; docs/design/numba.md, "Reference
counts").
"""

from __future__ import annotations

import numba
import numpy as np

from liaison_cli.constants import SPEED_OF_LIGHT_M_S

#: Kernel code: instantaneous geometric range ``|r_i - r_t|``, m.
RANGE = 0
#: Kernel code: instantaneous range-rate ``u . w``, m/s.
RANGE_RATE = 1
#: Kernel code: light-time corrected two-way range, m (:func:`light_time_range`).
RANGE_LIGHT_TIME = 2

#: Fixed-point iterations of one light-time leg at most; each gains ``-log10(|v| / c)`` (about
#: 5) digits, so 3 suffice for cislunar speeds and the limit is only a guard (|v| >= c, NaN).
LIGHT_TIME_MAX_ITERATIONS = 20
#: A leg's light time has converged when an iteration changes it by at most this fraction
#: (a few units in the last place of a float64: 1e-15 of 0.3 s is 1e-7 m of range).
LIGHT_TIME_RELATIVE_TOLERANCE = 4e-16


@numba.njit(cache=True, error_model="numpy", inline="always")
def range_partials(x_i, x_t, d):
    """Return the instantaneous range ``|r_i - r_t|`` (m); its partials into ``d`` (12,).

    Parameters
    ----------
    x_i, x_t
        ``(6,)`` initiator and transponder states, m and m/s.
    d
        ``(>= 12,)`` output: ``d[0:6]`` = ``[u, 0]``, ``d[6:12]`` = ``[-u, 0]``.

    Notes
    -----
    The paper's model (section "Measurement Model"): light time ignored, ``c >> v``.
    """
    dr0 = x_i[0] - x_t[0]
    dr1 = x_i[1] - x_t[1]
    dr2 = x_i[2] - x_t[2]
    rho = np.sqrt(dr0 * dr0 + dr1 * dr1 + dr2 * dr2)
    u0, u1, u2 = dr0 / rho, dr1 / rho, dr2 / rho
    d[0], d[1], d[2] = u0, u1, u2
    d[3], d[4], d[5] = 0.0, 0.0, 0.0
    d[6], d[7], d[8] = -u0, -u1, -u2
    d[9], d[10], d[11] = 0.0, 0.0, 0.0
    return rho


@numba.njit(cache=True, error_model="numpy", inline="always")
def range_rate_partials(x_i, x_t, d):
    """Return the instantaneous range-rate ``u . w`` (m/s); its partials into ``d`` (12,).

    Notes
    -----
    Paper, section "Measurement Model": ``d rhodot / d r_i = (w - rhodot u) / rho``,
    ``d rhodot / d v_i = u``, and their negatives for the transponder.
    """
    dr0 = x_i[0] - x_t[0]
    dr1 = x_i[1] - x_t[1]
    dr2 = x_i[2] - x_t[2]
    rho = np.sqrt(dr0 * dr0 + dr1 * dr1 + dr2 * dr2)
    u0, u1, u2 = dr0 / rho, dr1 / rho, dr2 / rho
    w0 = x_i[3] - x_t[3]
    w1 = x_i[4] - x_t[4]
    w2 = x_i[5] - x_t[5]
    h = u0 * w0 + u1 * w1 + u2 * w2
    p0, p1, p2 = (w0 - h * u0) / rho, (w1 - h * u1) / rho, (w2 - h * u2) / rho
    d[0], d[1], d[2] = p0, p1, p2
    d[3], d[4], d[5] = u0, u1, u2
    d[6], d[7], d[8] = -p0, -p1, -p2
    d[9], d[10], d[11] = -u0, -u1, -u2
    return h


@numba.njit(cache=True, error_model="numpy")
def _leg(D0, D1, D2, v0, v1, v2):
    """Light time ``tau`` (s) of one leg: the root of ``|D + tau v| = c tau``, by fixed-point
    iteration from ``tau = |D| / c``; NaN when it does not converge.

    ``D`` is the far end's offset at ``tau = 0`` (m) and ``v`` its velocity (m/s), straight-line
    motion. The map ``tau -> |D + tau v| / c`` contracts by ``|v| / c``.
    """
    c = SPEED_OF_LIGHT_M_S
    tau = np.sqrt(D0 * D0 + D1 * D1 + D2 * D2) / c
    for _ in range(LIGHT_TIME_MAX_ITERATIONS):
        e0, e1, e2 = D0 + tau * v0, D1 + tau * v1, D2 + tau * v2
        new = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2) / c
        if abs(new - tau) <= LIGHT_TIME_RELATIVE_TOLERANCE * new:
            return new
        tau = new
    return np.nan


@numba.njit(cache=True, error_model="numpy")
def light_time_range(x_i, x_t, frame_rate_rad_s, d):
    """Return the light-time corrected two-way range (m), received by the initiator at the
    states' epoch ``t``; its partials into ``d`` (12,).

    Parameters
    ----------
    x_i, x_t
        ``(6,)`` initiator and transponder states at the reception epoch, m and m/s.
    frame_rate_rad_s
        Rotation rate of the states' frame about +z, rad/s (0 for an inertial frame; the
        Earth-Moon rotating frame turns at ``1 / time_unit_s``).
    d
        ``(>= 12,)`` output partials.

    Notes
    -----
    Light travels straight in the inertial frame aligned with the states' frame at ``t``; the
    ends move along straight lines there with their inertial velocities ``V = v + omega x r``
    over the light time. The acceleration term ``a tau^2 / 2`` this leaves out reaches 8 cm of
    range for the paper's orbits (about 1 m/s^2 at LPF's periselene over a round trip below
    0.6 s; tests/unit/measurements/test_kernels.py measures 7.6 cm against the light-time
    equation solved along the CRTBP truth), against a PN sigma of 2.98 m. With ``tau_d`` the
    downlink (transponder at ``t - tau_d`` to initiator at ``t``) and ``tau_u`` the uplink
    (initiator at ``t - tau_d - tau_u`` to transponder at ``t - tau_d``)::

        |r_i - r_t + tau_d V_t| = c tau_d
        |r_t - tau_d V_t - r_i + (tau_d + tau_u) V_i| = c tau_u
        range = c (tau_d + tau_u) / 2

    each leg solved by fixed-point iteration to :data:`LIGHT_TIME_RELATIVE_TOLERANCE`
    (:func:`_leg`; NaN if a leg does not converge in :data:`LIGHT_TIME_MAX_ITERATIONS`).
    Partials by implicit differentiation of each leg's equation ``F = |E| - c tau = 0``, ``E``
    its offset at the root, ``g = E / |E|``: ``d tau = g . dE|_tau / (c - g . V)``, with
    ``dV / dr = [omega x]`` (so ``g . [omega x] dr = (g x omega) . dr``) and the uplink
    depending on the downlink through ``dE_u / d tau_d = V_i - V_t``.
    """
    c = SPEED_OF_LIGHT_M_S
    om = frame_rate_rad_s
    ri0, ri1, ri2 = x_i[0], x_i[1], x_i[2]
    rt0, rt1, rt2 = x_t[0], x_t[1], x_t[2]
    # inertial velocities, in the frame's axes at t: v + omega x r, omega = (0, 0, om)
    Vi0, Vi1, Vi2 = x_i[3] - om * ri1, x_i[4] + om * ri0, x_i[5]
    Vt0, Vt1, Vt2 = x_t[3] - om * rt1, x_t[4] + om * rt0, x_t[5]
    # downlink: the transponder transmitted tau_d before t
    td = _leg(ri0 - rt0, ri1 - rt1, ri2 - rt2, Vt0, Vt1, Vt2)
    Ed0, Ed1, Ed2 = ri0 - rt0 + td * Vt0, ri1 - rt1 + td * Vt1, ri2 - rt2 + td * Vt2
    nd = np.sqrt(Ed0 * Ed0 + Ed1 * Ed1 + Ed2 * Ed2)
    gd0, gd1, gd2 = Ed0 / nd, Ed1 / nd, Ed2 / nd
    # uplink: the initiator transmitted tau_u before the transponder's turnaround
    Du0 = rt0 - td * Vt0 - ri0 + td * Vi0
    Du1 = rt1 - td * Vt1 - ri1 + td * Vi1
    Du2 = rt2 - td * Vt2 - ri2 + td * Vi2
    tu = _leg(Du0, Du1, Du2, Vi0, Vi1, Vi2)
    Eu0, Eu1, Eu2 = Du0 + tu * Vi0, Du1 + tu * Vi1, Du2 + tu * Vi2
    nu = np.sqrt(Eu0 * Eu0 + Eu1 * Eu1 + Eu2 * Eu2)
    gu0, gu1, gu2 = Eu0 / nu, Eu1 / nu, Eu2 / nu

    # d tau_d: E_d = r_i - r_t + tau_d V_t
    kd = 1.0 / (c - (gd0 * Vt0 + gd1 * Vt1 + gd2 * Vt2))
    # g x omega = (g1 om, -g0 om, 0)
    xd0, xd1 = gd1 * om, -gd0 * om
    dtd_ri0, dtd_ri1, dtd_ri2 = gd0 * kd, gd1 * kd, gd2 * kd
    dtd_rt0 = (-gd0 + td * xd0) * kd
    dtd_rt1 = (-gd1 + td * xd1) * kd
    dtd_rt2 = -gd2 * kd
    dtd_vt0, dtd_vt1, dtd_vt2 = td * gd0 * kd, td * gd1 * kd, td * gd2 * kd
    # d tau_u: E_u = r_t - tau_d V_t - r_i + (tau_d + tau_u) V_i, through tau_d as well
    ku = 1.0 / (c - (gu0 * Vi0 + gu1 * Vi1 + gu2 * Vi2))
    s = td + tu
    xu0, xu1 = gu1 * om, -gu0 * om
    gdv = gu0 * (Vi0 - Vt0) + gu1 * (Vi1 - Vt1) + gu2 * (Vi2 - Vt2)  # g_u . dE_u / d tau_d
    dtu_ri0 = (-gu0 + s * xu0 + gdv * dtd_ri0) * ku
    dtu_ri1 = (-gu1 + s * xu1 + gdv * dtd_ri1) * ku
    dtu_ri2 = (-gu2 + gdv * dtd_ri2) * ku
    dtu_vi0, dtu_vi1, dtu_vi2 = s * gu0 * ku, s * gu1 * ku, s * gu2 * ku
    dtu_rt0 = (gu0 - td * xu0 + gdv * dtd_rt0) * ku
    dtu_rt1 = (gu1 - td * xu1 + gdv * dtd_rt1) * ku
    dtu_rt2 = (gu2 + gdv * dtd_rt2) * ku
    dtu_vt0 = (-td * gu0 + gdv * dtd_vt0) * ku
    dtu_vt1 = (-td * gu1 + gdv * dtd_vt1) * ku
    dtu_vt2 = (-td * gu2 + gdv * dtd_vt2) * ku

    h = 0.5 * c
    d[0], d[1], d[2] = h * (dtd_ri0 + dtu_ri0), h * (dtd_ri1 + dtu_ri1), h * (dtd_ri2 + dtu_ri2)
    d[3], d[4], d[5] = h * dtu_vi0, h * dtu_vi1, h * dtu_vi2
    d[6], d[7], d[8] = h * (dtd_rt0 + dtu_rt0), h * (dtd_rt1 + dtu_rt1), h * (dtd_rt2 + dtu_rt2)
    d[9], d[10], d[11] = h * (dtd_vt0 + dtu_vt0), h * (dtd_vt1 + dtu_vt1), h * (dtd_vt2 + dtu_vt2)
    return h * (td + tu)


@numba.njit(cache=True, error_model="numpy", inline="always")
def observe(code, x_i, x_t, frame_rate_rad_s, d):
    """Return the observable of kernel ``code`` (m or m/s) and write its partials into ``d``.

    ``x_i``, ``x_t`` ``(6,)`` states (m, m/s), ``frame_rate_rad_s`` the frame's rotation rate
    (light-time range only), ``d`` ``(>= 12,)`` the partials (module legend).
    """
    if code == RANGE:
        return range_partials(x_i, x_t, d)
    if code == RANGE_RATE:
        return range_rate_partials(x_i, x_t, d)
    return light_time_range(x_i, x_t, frame_rate_rad_s, d)


@numba.njit(cache=True, error_model="numpy")
def observe_batch(code, states_i, states_t, frame_rate_rad_s, values, partials):
    """Batched :func:`observe`: ``states_i``, ``states_t`` ``(N, 6)`` (m, m/s) into ``values``
    ``(N,)`` (m or m/s) and ``partials`` ``(N, 12)`` (initiator's six, transponder's six)."""
    for k in range(states_i.shape[0]):
        values[k] = observe(code, states_i[k], states_t[k], frame_rate_rad_s, partials[k])
