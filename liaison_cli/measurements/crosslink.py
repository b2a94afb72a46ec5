"""The numpy TEST ORACLE of the crosslink measurement model (measurements/kernels.py):
instantaneous range and range-rate with analytic partials, and the light-time corrected
two-way range solved in closed form with complex-step partials, batched over any leading axes.

No module of the package uses it (tests/unit/measurements/test_kernels.py checks): the
simulator, the filter, the Gramian and the CRLB all call the numba kernels. It is written
independently of them (numpy broadcasting, a closed-form light time, complex-step
derivatives) so that the tests and benchmarks/reference_ekf.py can compare against it.

Legend: the *initiator* transmits and receives (it forms the two-way measurement), the
*transponder* turns the signal around; states are ``(..., 6)`` ``[r (m), v (m/s)]`` in one
frame at one epoch; ``i`` and ``t`` mark the two ends. ``u = (r_i - r_t) / rho`` is the
line-of-sight unit vector.
"""

from __future__ import annotations

import numpy as np

from liaison_cli.constants import SPEED_OF_LIGHT_M_S

# the container only: the oracle's numbers are its own
from liaison_cli.measurements.observables import Prediction


def predict_range(state_initiator: np.ndarray, state_transponder: np.ndarray) -> Prediction:
    """Return the instantaneous geometric range ``|r_i - r_t|`` (m) and its partials.

    Notes
    -----
    The paper's model (section "Measurement Model"): light time ignored, ``c >> v``.
    ``d rho / d r_i = u``, ``d rho / d r_t = -u``, no velocity dependence.
    """
    xi, xt = np.asarray(state_initiator, dtype=float), np.asarray(state_transponder, dtype=float)
    d = xi[..., :3] - xt[..., :3]
    rho = np.linalg.norm(d, axis=-1)
    u = d / rho[..., None]
    zeros = np.zeros_like(u)
    return Prediction(
        value=rho,
        partials_initiator=np.concatenate([u, zeros], axis=-1),
        partials_transponder=np.concatenate([-u, zeros], axis=-1),
    )


def predict_range_rate(state_initiator: np.ndarray, state_transponder: np.ndarray) -> Prediction:
    """Return the instantaneous range-rate ``(dr . dv) / rho`` (m/s) and its partials.

    Notes
    -----
    Paper, section "Measurement Model". With ``d = r_i - r_t``, ``w = v_i - v_t``:
    ``d rhodot / d r_i = (w - rhodot u) / rho``, ``d rhodot / d v_i = u``, and the negatives
    for the transponder.
    """
    xi, xt = np.asarray(state_initiator, dtype=float), np.asarray(state_transponder, dtype=float)
    d = xi[..., :3] - xt[..., :3]
    w = xi[..., 3:] - xt[..., 3:]
    rho = np.linalg.norm(d, axis=-1)
    u = d / rho[..., None]
    rho_dot = np.sum(u * w, axis=-1)
    d_dr = (w - rho_dot[..., None] * u) / rho[..., None]
    return Prediction(
        value=rho_dot,
        partials_initiator=np.concatenate([d_dr, u], axis=-1),
        partials_transponder=np.concatenate([-d_dr, -u], axis=-1),
    )


def _two_way_light_time_range(xi, xt, frame_rate_rad_s):
    """Two-way range c (tau_down + tau_up) / 2, received by the initiator at the states' epoch.

    Written with operations that are analytic in their inputs (no abs, no conj), so it can be
    differentiated by the complex step.
    """
    c = SPEED_OF_LIGHT_M_S
    omega = np.array([0.0, 0.0, frame_rate_rad_s])

    def inertial_velocity(x):
        # velocity in non-rotating axes, expressed in the frame's axes at the epoch
        r, v = x[..., :3], x[..., 3:]
        wxr = np.stack([-omega[2] * r[..., 1], omega[2] * r[..., 0], np.zeros_like(r[..., 0])], -1)
        return v + wxr

    def leg(d, v):
        # smallest tau > 0 with |d + tau v| = c tau (linear motion of the far end)
        dv = np.sum(d * v, axis=-1)
        dd = np.sum(d * d, axis=-1)
        k = c**2 - np.sum(v * v, axis=-1)
        return (dv + np.sqrt(dv**2 + k * dd)) / k

    ri, rt = xi[..., :3], xt[..., :3]
    vi, vt = inertial_velocity(xi), inertial_velocity(xt)
    # the transponder transmitted at t - tau_down from r_t - tau_down v_t
    tau_down = leg(ri - rt, vt)
    rt_turn = rt - tau_down[..., None] * vt
    # the initiator transmitted tau_up earlier still
    tau_up = leg(rt_turn - ri + tau_down[..., None] * vi, vi)
    return 0.5 * c * (tau_down + tau_up)


def predict_range_light_time(
    state_initiator: np.ndarray, state_transponder: np.ndarray, *, frame_rate_rad_s: float = 0.0
) -> Prediction:
    """Return the light-time corrected two-way range (m) received by the initiator, with partials.

    Parameters
    ----------
    state_initiator, state_transponder
        ``(..., 6)`` states at the reception epoch, m and m/s.
    frame_rate_rad_s
        Rotation rate of the states' frame about +z, rad/s (0 for an inertial frame; the
        Earth-Moon rotating frame turns at ``1 / time_unit_s``). Light travels straight in
        inertial space, so the ends' inertial velocities ``v + omega x r`` are used.

    Notes
    -----
    Each leg solves ``|d + tau v| = c tau`` in closed form under linear motion of the far end
    over the light time (the acceleration term, ``a tau^2 / 2``, reaches 8 cm of range for the
    paper's orbits: 1 m/s^2 at LPF's periselene over a round trip below 0.6 s). Partials by
    the complex step (Martins, Sturdza & Alonso 2003), exact to rounding.
    """
    xi, xt = np.asarray(state_initiator, dtype=float), np.asarray(state_transponder, dtype=float)
    value = _two_way_light_time_range(xi, xt, frame_rate_rad_s)
    h = 1e-30 * max(1.0, float(np.max(np.abs(np.concatenate([xi, xt], axis=-1)))))
    eye = np.eye(6) * (1j * h)
    p_i = _two_way_light_time_range(xi[..., None, :] + eye, xt[..., None, :], frame_rate_rad_s)
    p_t = _two_way_light_time_range(xi[..., None, :], xt[..., None, :] + eye, frame_rate_rad_s)
    return Prediction(
        value=value, partials_initiator=p_i.imag / h, partials_transponder=p_t.imag / h
    )
