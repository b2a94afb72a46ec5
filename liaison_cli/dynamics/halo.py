"""Halo orbits about the collinear points L1 and L2 of the CRTBP, by differential correction.

Richardson's third-order approximation gives a small halo; a symmetric single-shooting
corrector makes it periodic, and pseudo-arclength continuation follows the family to the
requested Jacobi constant or out-of-plane amplitude.  Every trajectory goes through
:func:`~liaison_cli.dynamics.propagate.propagate_nd`.

Legend (nondimensional rotating units throughout): ``p = [x0, z0, vy0, t_half]`` is the
design vector of a symmetric orbit starting at ``(x0, 0, z0, 0, vy0, 0)`` on the xz plane;
``F(p) = [y, vx, vz]`` at ``t_half`` is zero when the orbit crosses the xz plane
perpendicularly there, which by the symmetry ``(x, y, z, t) -> (x, -y, z, -t)`` of the CRTBP
makes it periodic with period ``2 t_half``.  ``C`` is the Jacobi constant.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.propagate import propagate_nd
from liaison_cli.errors import InputError, LiaisonError, PropagationError
from liaison_cli.frames import CanonicalUnits

#: Collinear points with a halo family here, and their index in ``lagrange_points()``.
POINTS = {"L1": 0, "L2": 1}
#: Halo families: the sign of z at the orbit's largest out-of-plane excursion.
FAMILIES = {"north": 1.0, "south": -1.0}

#: Integrator tolerances of the corrector (nondimensional; rtol = atol).
_TOLERANCE = 1e-13
#: Constraint residual at which a corrected orbit is accepted (nondimensional).
_RESIDUAL_TOL = 1e-12
#: Looser residual for the intermediate members of a continuation.
_CONTINUATION_TOL = 1e-10
#: Largest accepted periodicity error ``|x(T) - x(0)|`` (nondimensional).
PERIODICITY_TOL = 1e-8

#: Out-of-plane amplitude of the Richardson seed orbit, as a fraction of gamma (distance from
#: the libration point to the Moon).
_SEED_AZ_OVER_GAMMA = 0.05
#: Pseudo-arclength steps (nondimensional norm of ``p``).
_DS_INITIAL, _DS_MIN, _DS_MAX = 0.005, 1e-6, 0.04
_MAX_MEMBERS = 400
#: Continuation towards the bifurcation stops at this |z0| (nondimensional).
_Z0_MIN = 1e-4
_MAX_NEWTON = 12


@dataclass(frozen=True, slots=True, kw_only=True)
class HaloOrbit:
    """A periodic halo orbit of the CRTBP, given by its state on the xz plane.

    Attributes
    ----------
    point : str
        ``"L1"`` or ``"L2"``.
    family : str
        ``"north"`` (largest out-of-plane excursion above the Earth-Moon plane, z > 0) or
        ``"south"`` (below, z < 0).
    state_rot_nd : np.ndarray
        ``(6,)`` rotating-frame nondimensional state ``(x0, 0, z0, 0, vy0, 0)`` at the
        perpendicular xz-plane crossing of largest ``|z|``: ``z0 > 0`` for ``north`` and
        ``z0 < 0`` for ``south``.  It is the crossing farther from the Moon (the
        apolune side); the other crossing, half a period later, has ``z`` of the opposite
        sign and smaller size.  Read-only.
    period_nd : float
        Period, nondimensional time.
    jacobi : float
        Jacobi constant ``C = 2 U - v^2`` of the orbit (nondimensional).
    z_amplitude_nd : float
        Out-of-plane amplitude ``|z0|``, nondimensional length: the largest ``|z|`` over the
        orbit, reached at ``state_rot_nd``.
    stability_index : float
        ``nu = (|lambda_max| + 1 / |lambda_max|) / 2`` from the monodromy matrix eigenvalues;
        ``nu > 1`` is unstable, ``nu = 1`` linearly stable.
    periodicity_error_nd : float
        ``|x(T) - x(0)|`` (Euclidean norm over the six components, nondimensional) after
        propagating ``state_rot_nd`` for one period.
    monodromy_nd : np.ndarray
        ``(6, 6)`` full-period state transition matrix ``Phi(T, 0)`` (nondimensional); read-only.
    """

    point: str
    family: str
    state_rot_nd: np.ndarray
    period_nd: float
    jacobi: float
    z_amplitude_nd: float
    stability_index: float
    periodicity_error_nd: float
    monodromy_nd: np.ndarray

    def period_s(self, units: CanonicalUnits) -> float:
        """Return the period in seconds, given the system's canonical units."""
        return float(units.time_to_si(self.period_nd))

    def state_rot_si(self, units: CanonicalUnits) -> np.ndarray:
        """Return ``state_rot_nd`` in m and m/s (rotating frame), shape ``(6,)``."""
        return units.state_to_si(self.state_rot_nd)

    def z_amplitude_m(self, units: CanonicalUnits) -> float:
        """Return the out-of-plane amplitude in m."""
        return self.z_amplitude_nd * units.length_m


#: Largest out-of-plane amplitude a halo target may have, nondimensional (the primaries'
#: distance): the families of any mass ratio stay well inside it.
MAX_Z_AMPLITUDE_ND = 1.0
#: Jacobi constants a halo target may have: C = 2 Omega - v^2 is close to 3 near the libration
#: points of any mass ratio (3.0681 for the paper's LUMIO state).
JACOBI_RANGE = (0.0, 10.0)


def design_halo(
    system: CrtbpSystem,
    *,
    point: str,
    family: str,
    jacobi: float | None = None,
    z_amplitude_nd: float | None = None,
) -> HaloOrbit:
    """Return the periodic halo orbit of a family with a given Jacobi constant or amplitude.

    Parameters
    ----------
    system
        The CRTBP (its ``mass_ratio`` is used; all quantities are nondimensional).
    point
        ``"L1"`` or ``"L2"``.
    family
        ``"north"`` or ``"south"`` (see :class:`HaloOrbit`).
    jacobi
        Target Jacobi constant (nondimensional).
    z_amplitude_nd
        Target out-of-plane amplitude ``|z0|`` (nondimensional length, > 0).  Give exactly one
        of ``jacobi`` and ``z_amplitude_nd``.

    Returns
    -------
    HaloOrbit
        The orbit, with its period, stability index and verified periodicity.

    Raises
    ------
    ValueError
        For an unknown point or family, or unless exactly one target is given.
    LiaisonError
        When the target is outside the range the family reaches from its bifurcation with
        the planar Lyapunov family (the message gives the range), or when the correction or
        the periodicity check fails.

    Notes
    -----
    1. Seed: Richardson's third-order solution at ``Az = 0.05 gamma`` (Richardson 1980), at
       phase 0, corrected with ``z0`` fixed (Newton on ``x0, vy0, t_half``).
    2. The crossing of larger ``|z|`` is kept, mirrored ``z -> -z`` to the requested family.
    3. Pseudo-arclength continuation (Keller 1977) on ``p`` with the 3 x 4 Jacobian
       ``dF/dp = [Phi[r, (0, 2, 4)], f(x(t_half))[r]]``, ``r = (y, vx, vz)``, whose null
       vector is the family tangent, walks along the family towards the target (towards the
       bifurcation if the target lies on that side of the seed) until it is bracketed.
    4. The bracketed member is corrected on the square system ``[F(p); g(p)] = 0`` with
       ``g = C(x0, z0, vy0) - C_target`` or ``g = |z0| - A_target``, to ``|F|, |g| <= 1e-12``.
    5. One full period is propagated with the STM: the monodromy matrix gives the stability
       index, and ``|x(T) - x(0)|`` must not exceed 1e-8.

    The Jacobi constant along a halo family is not monotonic: from its largest value at the
    bifurcation it falls, and in the near-rectilinear range it rises again.  A Jacobi target
    returns the first member reached from the bifurcation; amplitude targets likewise.

    References
    ----------
    D. L. Richardson, "Analytic construction of periodic orbits about the collinear points",
    Celestial Mechanics 22, 241-253 (1980).
    K. C. Howell, "Three-dimensional, periodic, 'halo' orbits", Celestial Mechanics 32,
    53-71 (1984).
    """
    if point not in POINTS:
        raise InputError(f"point must be one of {sorted(POINTS)}, got {point!r}")
    if family not in FAMILIES:
        raise InputError(f"family must be one of {sorted(FAMILIES)}, got {family!r}")
    if (jacobi is None) == (z_amplitude_nd is None):
        raise InputError(
            "give exactly one target: jacobi (a Jacobi constant) or z_amplitude_nd "
            f"(an out-of-plane amplitude); got jacobi={jacobi!r}, z_amplitude_nd={z_amplitude_nd!r}"
        )
    if z_amplitude_nd is not None and not (np.isfinite(z_amplitude_nd) and z_amplitude_nd > 0):
        raise InputError(f"z_amplitude_nd must be a positive number, got {z_amplitude_nd!r}")
    if jacobi is not None and not np.isfinite(jacobi):
        raise InputError(f"jacobi must be a finite number, got {jacobi!r}")
    # Targets no halo reaches, refused before the continuation: its residuals (value - goal)
    # lose every digit of the value when the goal is 1e300, and the walk takes seconds.
    if z_amplitude_nd is not None and z_amplitude_nd > MAX_Z_AMPLITUDE_ND:
        raise InputError(
            f"z amplitude {z_amplitude_nd:.7g} (nondimensional) is above {MAX_Z_AMPLITUDE_ND:g} "
            "length unit, beyond any halo of the family; choose a smaller amplitude"
        )
    if jacobi is not None and not JACOBI_RANGE[0] < jacobi < JACOBI_RANGE[1]:
        raise InputError(
            f"Jacobi constant {jacobi:.7g} is outside {JACOBI_RANGE[0]:g}-{JACOBI_RANGE[1]:g}, "
            "where no halo of the family lies; choose a Jacobi constant near that of the "
            "libration point (liaison validate prints a state's)"
        )

    sign = FAMILIES[family]
    seed = _seed_member(system, point, sign)
    if jacobi is not None:
        target = _Target(
            "Jacobi constant", float(jacobi), lambda p: _jacobi_and_gradient(system, p)
        )
    else:
        target = _Target("z_amplitude_nd", float(z_amplitude_nd), _amplitude_and_gradient)
    p = _continue_to_target(system, seed, target, point=point, family=family)
    return _finish(system, p, point=point, family=family)


def richardson_halo_state(
    system: CrtbpSystem, *, point: str, z_amplitude_nd: float, class_sign: float = 1.0
) -> tuple[np.ndarray, float]:
    """Return Richardson's third-order halo state at phase 0 and its period (nondimensional).

    Parameters
    ----------
    system
        The CRTBP.
    point
        ``"L1"`` or ``"L2"``.
    z_amplitude_nd
        Out-of-plane amplitude ``Az`` of the approximation (nondimensional length).
    class_sign
        Richardson's ``delta_n = 2 - n``: +1 (class I) or -1 (class II).

    Returns
    -------
    state_rot_nd : np.ndarray
        ``(6,)`` rotating nondimensional state, of the form ``(x, 0, z, 0, vy, 0)``.
    period_nd : float
        Third-order period ``2 pi / (lambda omega)``.

    Notes
    -----
    Coefficients and solution as in Richardson (1980), equations for ``x, y, z`` at
    ``tau_1 = 0`` with the amplitude constraint ``l1 Ax^2 + l2 Az^2 + Delta = 0``; lengths in
    units of ``gamma`` (libration point to the Moon), axes parallel to the rotating frame.
    """
    mu = system.mass_ratio
    x_l = system.lagrange_points()[POINTS[point], 0]
    if point == "L1":
        gamma = 1.0 - mu - x_l
        c = [
            (mu + (-1) ** n * (1 - mu) * gamma ** (n + 1) / (1 - gamma) ** (n + 1)) / gamma**3
            for n in (2, 3, 4)
        ]
    else:
        gamma = x_l - 1.0 + mu
        c = [
            (-1) ** n * (mu + (1 - mu) * gamma ** (n + 1) / (1 + gamma) ** (n + 1)) / gamma**3
            for n in (2, 3, 4)
        ]
    c2, c3, c4 = c
    lam = np.sqrt(0.5 * (2.0 - c2 + np.sqrt(9.0 * c2**2 - 8.0 * c2)))
    k = (lam**2 + 1.0 + 2.0 * c2) / (2.0 * lam)
    delta = lam**2 - c2
    d1 = 3.0 * lam**2 / k * (k * (6.0 * lam**2 - 1.0) - 2.0 * lam)
    d2 = 8.0 * lam**2 / k * (k * (11.0 * lam**2 - 1.0) - 2.0 * lam)
    a21 = 3.0 * c3 * (k**2 - 2.0) / (4.0 * (1.0 + 2.0 * c2))
    a22 = 3.0 * c3 / (4.0 * (1.0 + 2.0 * c2))
    a23 = -3.0 * c3 * lam / (4.0 * k * d1) * (3.0 * k**3 * lam - 6.0 * k * (k - lam) + 4.0)
    a24 = -3.0 * c3 * lam / (4.0 * k * d1) * (2.0 + 3.0 * k * lam)
    b21 = -3.0 * c3 * lam / (2.0 * d1) * (3.0 * k * lam - 4.0)
    b22 = 3.0 * c3 * lam / d1
    d21 = -c3 / (2.0 * lam**2)
    f9p = 9.0 * lam**2 + 1.0 - c2
    f9q = 9.0 * lam**2 + 1.0 + 2.0 * c2
    a31 = -9.0 * lam / (4.0 * d2) * (4.0 * c3 * (k * a23 - b21) + k * c4 * (4.0 + k**2)) + f9p / (
        2.0 * d2
    ) * (3.0 * c3 * (2.0 * a23 - k * b21) + c4 * (2.0 + 3.0 * k**2))
    a32 = -9.0 * lam / (4.0 * d2) * (4.0 * c3 * (k * a24 - b22) + k * c4) - 3.0 / (
        2.0 * d2
    ) * f9p * (c3 * (k * b22 + d21 - 2.0 * a24) - c4)
    b31 = (
        3.0
        / (8.0 * d2)
        * (
            8.0 * lam * (3.0 * c3 * (k * b21 - 2.0 * a23) - c4 * (2.0 + 3.0 * k**2))
            + f9q * (4.0 * c3 * (k * a23 - b21) + k * c4 * (4.0 + k**2))
        )
    )
    b32 = (
        9.0 * lam * (c3 * (k * b22 + d21 - 2.0 * a24) - c4)
        + 3.0 / 8.0 * f9q * (4.0 * c3 * (k * a24 - b22) + k * c4)
    ) / d2
    d31 = 3.0 / (64.0 * lam**2) * (4.0 * c3 * a24 + c4)
    d32 = 3.0 / (64.0 * lam**2) * (4.0 * c3 * (a23 - d21) + c4 * (4.0 + k**2))
    denom = 2.0 * lam * (lam * (1.0 + k**2) - 2.0 * k)
    s1 = (
        1.5 * c3 * (2.0 * a21 * (k**2 - 2.0) - a23 * (k**2 + 2.0) - 2.0 * k * b21)
        - 0.375 * c4 * (3.0 * k**4 - 8.0 * k**2 + 8.0)
    ) / denom
    s2 = (
        1.5 * c3 * (2.0 * a22 * (k**2 - 2.0) + a24 * (k**2 + 2.0) + 2.0 * k * b22 + 5.0 * d21)
        + 0.375 * c4 * (12.0 - k**2)
    ) / denom
    l1 = -1.5 * c3 * (2.0 * a21 + a23 + 5.0 * d21) - 0.375 * c4 * (12.0 - k**2) + 2 * lam**2 * s1
    l2 = 1.5 * c3 * (a24 - 2.0 * a22) + 1.125 * c4 + 2.0 * lam**2 * s2

    az = z_amplitude_nd / gamma
    ax_sq = -(l2 * az**2 + delta) / l1
    if ax_sq <= 0.0:
        raise LiaisonError(
            f"Richardson's amplitude constraint has no solution for z_amplitude_nd="
            f"{z_amplitude_nd:g} at {point}; use a smaller amplitude"
        )
    ax = np.sqrt(ax_sq)
    omega = 1.0 + s1 * ax**2 + s2 * az**2
    dn = class_sign
    # tau_1 = 0: sin terms vanish, so y = vx = vz = 0 (a perpendicular xz-plane crossing).
    x = (
        a21 * ax**2
        + a22 * az**2
        - ax
        + (a23 * ax**2 - a24 * az**2)
        + (a31 * ax**3 - a32 * ax * az**2)
    )
    z = dn * az + dn * d21 * ax * az * (1.0 - 3.0) + dn * (d32 * az * ax**2 - d31 * az**3)
    vy = (
        lam
        * omega
        * (k * ax + 2.0 * (b21 * ax**2 - b22 * az**2) + 3.0 * (b31 * ax**3 - b32 * ax * az**2))
    )
    state = np.array([x_l + gamma * x, 0.0, gamma * z, 0.0, gamma * vy, 0.0])
    return state, float(2.0 * np.pi / (lam * omega))


# ---------------------------------------------------------------------------------------------
# Corrector
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class _Target:
    """The scalar condition ``g(p) = value(p) - goal`` that picks one member of the family."""

    name: str
    goal: float
    value_and_gradient: Callable[[np.ndarray], tuple[float, np.ndarray]]

    def residual(self, p: np.ndarray) -> tuple[float, np.ndarray]:
        value, gradient = self.value_and_gradient(p)
        return value - self.goal, gradient


def _initial_state(p: np.ndarray) -> np.ndarray:
    return np.array([p[0], 0.0, p[1], 0.0, p[2], 0.0])


def _half_period_map(system: CrtbpSystem, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``F(p)`` (3,) and ``dF/dp`` (3, 4) for ``p = [x0, z0, vy0, t_half]``."""
    if not p[3] > 0.0:
        raise PropagationError(f"half period must be positive, got {p[3]:g}")
    prop = propagate_nd(
        system,
        _initial_state(p),
        np.array([0.0, p[3]]),
        with_stm=True,
        rtol=_TOLERANCE,
        atol=_TOLERANCE,
    )
    x_half, phi = prop.states[-1], prop.stms[-1]
    rows = [1, 3, 5]
    f_half = system.derivatives_nd(x_half)
    jac = np.column_stack([phi[rows][:, [0, 2, 4]], f_half[rows]])
    return x_half[rows], jac


def _jacobi_and_gradient(system: CrtbpSystem, p: np.ndarray) -> tuple[float, np.ndarray]:
    """Return ``C`` and ``dC/dp`` at the initial state of ``p``."""
    state = _initial_state(p)
    # With vx = 0 the x acceleration is 2 vy + dU/dx; the z acceleration is dU/dz.
    acc = system.derivatives_nd(state)[3:]
    grad = np.array([2.0 * (acc[0] - 2.0 * p[2]), 2.0 * acc[2], -2.0 * p[2], 0.0])
    return float(system.jacobi_constant(state)), grad


def _amplitude_and_gradient(p: np.ndarray) -> tuple[float, np.ndarray]:
    return abs(p[1]), np.array([0.0, np.sign(p[1]), 0.0, 0.0])


def _newton(
    system: CrtbpSystem,
    p: np.ndarray,
    extra: Callable[[np.ndarray], tuple[float, np.ndarray]],
    tol: float,
) -> tuple[np.ndarray, int] | None:
    """Solve ``[F(p); extra(p)] = 0`` by Newton's method; None if it does not converge.

    Returns the solution and the number of iterations.
    """
    p = np.array(p, dtype=float)
    previous = np.inf
    for iteration in range(_MAX_NEWTON):
        try:
            F, DF = _half_period_map(system, p)
        except PropagationError:
            return None
        g, dg = extra(p)
        residual = np.append(F, g)
        norm = float(np.max(np.abs(residual)))
        if norm <= tol:
            return p, iteration
        if not np.isfinite(norm) or (iteration > 2 and norm > previous):
            return None
        previous = norm
        try:
            p = p - np.linalg.solve(np.vstack([DF, dg]), residual)
        except np.linalg.LinAlgError:
            return None
    return None


def _seed_member(system: CrtbpSystem, point: str, sign: float) -> np.ndarray:
    """Return the corrected Richardson seed ``p`` of the family with the given z sign."""
    mu = system.mass_ratio
    x_l = system.lagrange_points()[POINTS[point], 0]
    gamma = abs(x_l - (1.0 - mu))
    state, period = richardson_halo_state(
        system, point=point, z_amplitude_nd=_SEED_AZ_OVER_GAMMA * gamma
    )
    guess = np.array([state[0], state[2], state[4], period / 2.0])
    z_fixed = state[2]

    def fix_z0(p: np.ndarray) -> tuple[float, np.ndarray]:
        return p[1] - z_fixed, np.array([0.0, 1.0, 0.0, 0.0])

    solved = _newton(system, guess, fix_z0, _RESIDUAL_TOL)
    if solved is None:
        raise LiaisonError(
            f"the {point} halo seed from Richardson's approximation did not converge "
            f"(mass_ratio={mu}); this system may be outside the method's range"
        )
    p = solved[0]
    # Keep the crossing of larger |z|: the other perpendicular crossing is at t_half.
    x_half = propagate_nd(
        system, _initial_state(p), np.array([0.0, p[3]]), rtol=_TOLERANCE, atol=_TOLERANCE
    ).states[-1]
    if abs(x_half[2]) > abs(p[1]):
        p = np.array([x_half[0], x_half[2], x_half[4], p[3]])
    if np.sign(p[1]) != sign:
        p[1] = -p[1]  # the CRTBP is symmetric under z -> -z
    return p


def _tangent(DF: np.ndarray, previous: np.ndarray | None, sign: float) -> np.ndarray:
    """Return the unit null vector of ``DF`` (3, 4), oriented along ``previous`` if given, or
    else towards larger ``|z0|`` (``sign`` is the sign of ``z0``)."""
    t = np.linalg.svd(DF)[2][-1]
    reference = previous if previous is not None else np.array([0.0, sign, 0.0, 0.0])
    return t if t @ reference >= 0.0 else -t


def _continue_to_target(
    system: CrtbpSystem, p: np.ndarray, target: _Target, *, point: str, family: str
) -> np.ndarray:
    """Walk along the family from ``p`` until ``target`` is bracketed, then solve on it."""
    sign = FAMILIES[family]
    label = f"{point} {family} halo"
    _, DF = _half_period_map(system, p)
    tangent = _tangent(DF, None, sign)
    g, dg = target.residual(p)
    slope = dg @ tangent
    if g * slope > 0.0:
        tangent = -tangent  # the target lies towards the bifurcation
        slope = -slope
    ds = _DS_INITIAL
    seen = [target.goal + g]
    for _ in range(_MAX_MEMBERS):
        if g == 0.0:
            return p
        step = None
        while ds >= _DS_MIN:
            predicted = p + ds * tangent

            def arclength(q: np.ndarray, base=p, t=tangent, h=ds) -> tuple[float, np.ndarray]:
                return float(t @ (q - base) - h), t

            step = _newton(system, predicted, arclength, _CONTINUATION_TOL)
            if step is not None and np.sign(step[0][1]) == sign:
                break
            step = None
            ds /= 2.0
        if step is None:
            raise LiaisonError(
                f"continuation of the {label} family stalled at {target.name} "
                f"{target.goal + g:.7g} (x0={p[0]:.6f}, z0={p[1]:.6f}) before reaching the "
                f"target {target.goal:.7g}; choose a target between {min(seen):.7g} and "
                f"{max(seen):.7g}"
            )
        q, iterations = step
        _, DF_q = _half_period_map(system, q)
        tangent_q = _tangent(DF_q, tangent, sign)
        g_q, dg_q = target.residual(q)
        seen.append(target.goal + g_q)
        if np.sign(g_q) != np.sign(g):
            return _solve_on_target(system, p, g, q, g_q, target, label)
        slope_q = dg_q @ tangent_q
        towards_bifurcation = tangent_q[1] * sign < 0.0
        if np.sign(slope_q) != np.sign(slope) or (towards_bifurcation and abs(q[1]) < _Z0_MIN):
            raise _out_of_range(target, label, seen)
        p, g, tangent = q, g_q, tangent_q
        if iterations <= 3:
            ds = min(1.5 * ds, _DS_MAX)
    raise LiaisonError(
        f"the {label} family did not reach {target.name} {target.goal:.6f} within "
        f"{_MAX_MEMBERS} continuation steps (it reached {seen[-1]:.6f})"
    )


def _out_of_range(target: _Target, label: str, seen: list[float]) -> InputError:
    """The error for a target the family does not reach: name the extreme value it reaches."""
    above = target.goal > max(seen)
    extreme = max(seen) if above else min(seen)
    return InputError(
        f"{target.name} {target.goal:.6f} is {'above' if above else 'below'} the "
        f"{'largest' if above else 'smallest'} value of the {label} family, about "
        f"{extreme:.6f} (followed from its bifurcation with the planar Lyapunov family); "
        f"choose a {target.name} {'below' if above else 'above'} {extreme:.6f}"
    )


def _solve_on_target(
    system: CrtbpSystem,
    p: np.ndarray,
    g: float,
    q: np.ndarray,
    g_q: float,
    target: _Target,
    label: str,
) -> np.ndarray:
    """Correct ``[F; g] = 0`` from the member interpolated between ``p`` and ``q``."""
    guess = p + (q - p) * g / (g - g_q)
    for start in (guess, p if abs(g) < abs(g_q) else q):
        solved = _newton(system, start, target.residual, _RESIDUAL_TOL)
        if solved is not None:
            return solved[0]
    raise LiaisonError(
        f"the {label} correction on {target.name} {target.goal:.6f} did not converge to "
        f"{_RESIDUAL_TOL:g}; try a nearby target"
    )


def _finish(system: CrtbpSystem, p: np.ndarray, *, point: str, family: str) -> HaloOrbit:
    """Propagate one period: monodromy matrix, stability index and periodicity check."""
    state = _initial_state(p)
    period = 2.0 * p[3]
    prop = propagate_nd(
        system, state, np.array([0.0, period]), with_stm=True, rtol=_TOLERANCE, atol=_TOLERANCE
    )
    error = float(np.linalg.norm(prop.states[-1] - state))
    if not error <= PERIODICITY_TOL:
        raise LiaisonError(
            f"the {point} {family} halo (x0={p[0]:.9f}, z0={p[1]:.9f}, vy0={p[2]:.9f}) returns "
            f"within {error:.3g} of its initial state after one period, above the "
            f"{PERIODICITY_TOL:g} allowed; the orbit is too unstable for single shooting at "
            "this target, choose a nearby target"
        )
    monodromy = prop.stms[-1]
    lam_max = float(np.max(np.abs(np.linalg.eigvals(monodromy))))
    state.setflags(write=False)
    monodromy.setflags(write=False)
    return HaloOrbit(
        point=point,
        family=family,
        state_rot_nd=state,
        period_nd=float(period),
        jacobi=float(system.jacobi_constant(state)),
        z_amplitude_nd=float(abs(p[1])),
        stability_index=0.5 * (lam_max + 1.0 / lam_max),
        periodicity_error_nd=error,
        monodromy_nd=monodromy,
    )
