"""Quasi-halo orbits in the ephemeris model: a CRTBP halo mapped to the epoch and corrected by
multiple shooting into a continuous trajectory (issue 12 item 4; a prototype, not yet behind
``liaison halo --model ephemeris``).

Method (docs/design/ephemeris.md, "Quasi-halo"): sample the periodic CRTBP halo at patch points
``t_0 < t_1 < ... < t_{N-1}`` (seconds past the epoch; the CRTBP's nondimensional time is
``t_s / time_unit``), map each sample through the instantaneous Earth-Moon frame of the
ephemeris at its own time (EphemerisSystem.em_synodic_to_geocentric), then solve for the
patch states ``X = (x_0, ..., x_{N-1})`` that make the arcs continuous,

    F_k(X) = phi(x_k; t_k -> t_{k+1}) - x_{k+1} = 0,   k = 0 .. N-2,

by Newton steps of least norm, ``dX = -DF^T (DF DF^T)^-1 F`` with ``DF`` made of the arcs'
STMs and ``-I`` blocks (times fixed: the initial epoch is the scenario's; 6 free states more
than constraints, which the least-norm step spends staying close to the guess).  Work is in
canonical Earth-Moon units, so positions and velocities weigh alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from liaison_cli import frames
from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.ephemeris import EphemerisSystem
from liaison_cli.dynamics.halo import HaloOrbit
from liaison_cli.dynamics.propagate import propagate, propagate_nd
from liaison_cli.errors import InputError, PropagationError


@dataclass(frozen=True, slots=True, eq=False)
class QuasiHalo:
    """A corrected trajectory through patch points.

    Attributes
    ----------
    t_s : np.ndarray
        ``(N,)`` patch times, s past the epoch.
    states_m : np.ndarray
        ``(N, 6)`` geocentric states (ephemeris axes, m and m/s) at the patch times.
    position_residuals_m, velocity_residuals_m_s : np.ndarray
        ``(N - 1,)`` continuity residuals ``|phi(x_k) - x_{k+1}|`` at patch points 1..N-1.
    deviation_from_guess_m : np.ndarray
        ``(N,)`` distance of each corrected patch position from the mapped CRTBP halo.
    iterations : int
        Newton steps taken.
    """

    t_s: np.ndarray
    states_m: np.ndarray
    position_residuals_m: np.ndarray
    velocity_residuals_m_s: np.ndarray
    deviation_from_guess_m: np.ndarray
    iterations: int


def quasi_halo_guess(
    system: EphemerisSystem,
    crtbp: CrtbpSystem,
    halo: HaloOrbit,
    *,
    days: float,
    patches_per_revolution: int = 8,
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(t_s (N,), states_m (N, 6))``: the CRTBP halo sampled at patch points over
    ``days`` and mapped to geocentric states at each patch time."""
    if days <= 0 or patches_per_revolution < 2:
        raise InputError(
            f"days must be > 0 and patches_per_revolution >= 2, got {days}, "
            f"{patches_per_revolution}"
        )
    period_s = halo.period_s(crtbp.units)
    n = max(2, int(np.ceil(days * 86400.0 / period_s * patches_per_revolution)) + 1)
    t_s = np.linspace(0.0, days * 86400.0, n)
    # the halo is periodic: sample one period (it is unstable, so never propagate it for long)
    phase_nd = np.mod(t_s, period_s) / crtbp.units.time_s
    order = np.argsort(phase_nd)
    grid = np.concatenate([[0.0], phase_nd[order]])
    grid = np.unique(grid)
    samples = propagate_nd(crtbp, halo.state_rot_nd, grid).states
    rot = samples[np.searchsorted(grid, phase_nd)]
    states = np.stack([system.em_synodic_to_geocentric(rot[k], t_s[k]) for k in range(n)], axis=0)
    return t_s, states


def _arcs(system: EphemerisSystem, states_m: np.ndarray, t_s: np.ndarray, rtol: float):
    """End states and STMs of the arcs ``t_k -> t_{k+1}`` (SI)."""
    ends, stms = [], []
    for k in range(t_s.size - 1):
        p = propagate(system, states_m[k], t_s[k : k + 2], with_stm=True, rtol=rtol, atol=rtol)
        ends.append(p.states[-1])
        stms.append(p.stms[-1])
    return np.array(ends), np.array(stms)


def correct_quasi_halo(
    system: EphemerisSystem,
    t_s: np.ndarray,
    guess_states_m: np.ndarray,
    *,
    position_tolerance_m: float = 1.0,
    velocity_tolerance_m_s: float = 1e-3,
    max_iterations: int = 25,
    rtol: float = 1e-12,
) -> QuasiHalo:
    """Correct patch states into a continuous trajectory by least-norm multiple shooting.

    Raises
    ------
    PropagationError
        When the iteration does not meet the tolerances within ``max_iterations`` steps (or
        an arc fails): the message gives the largest residuals reached.
    """
    t = np.asarray(t_s, dtype=float)
    X = np.array(guess_states_m, dtype=float)
    if X.shape != (t.size, 6) or t.size < 2:
        raise InputError(f"need (N, 6) states for N >= 2 patch times, got {X.shape} and {t.shape}")
    scale = system.units.state_scale  # canonical units: positions and velocities alike
    n = t.size
    dr = dv = np.array([np.inf])
    for iteration in range(max_iterations + 1):
        ends, stms = _arcs(system, X, t, rtol)
        defect = ends - X[1:]
        dr = np.linalg.norm(defect[:, :3], axis=1)
        dv = np.linalg.norm(defect[:, 3:], axis=1)
        if dr.max() <= position_tolerance_m and dv.max() <= velocity_tolerance_m_s:
            return QuasiHalo(
                t_s=t,
                states_m=X,
                position_residuals_m=dr,
                velocity_residuals_m_s=dv,
                deviation_from_guess_m=np.linalg.norm(X[:, :3] - guess_states_m[:, :3], axis=1),
                iterations=iteration,
            )
        if iteration == max_iterations:
            break
        # DF in canonical units: block row k = [.. Phi_k (column k) .. -I (column k+1) ..]
        DF = np.zeros((6 * (n - 1), 6 * n))
        for k in range(n - 1):
            DF[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = stms[k] * scale[None, :] / scale[:, None]
            DF[6 * k : 6 * k + 6, 6 * k + 6 : 6 * k + 12] = -np.eye(6)
        F = (defect / scale).ravel()
        step = -DF.T @ np.linalg.solve(DF @ DF.T, F)
        X = X + step.reshape(n, 6) * scale
    raise PropagationError(
        f"quasi-halo correction did not converge in {max_iterations} iterations: largest "
        f"continuity residuals {dr.max():.3g} m and {dv.max():.3g} m/s (tolerances "
        f"{position_tolerance_m:g} m, {velocity_tolerance_m_s:g} m/s); try more patch points "
        "or a shorter arc"
    )


def geocentric_to_em_synodic(system: EphemerisSystem, position_m: np.ndarray, t_s: np.ndarray):
    """Positions ``(n, 3)`` (geocentric, m) at times ``t_s`` (n,) in the instantaneous
    Earth-Moon frame: barycentric, x to the Moon, unit length the Earth-Moon distance."""
    moon = system.body_states_m(np.asarray(t_s, dtype=float))[:, 0]
    p = np.concatenate([np.asarray(position_m, dtype=float), np.zeros_like(moon[:, 3:])], axis=1)
    return frames.geocentric_to_synodic(p, moon, system.mass_ratio)[:, :3]
