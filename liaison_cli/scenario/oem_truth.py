"""A spacecraft's truth from a CCSDS OEM (issue 13 item 5): ``trajectory: {oem: FILE,
object: NAME}`` in the scenario's spacecraft block, instead of ``initial_state``.

The object's segment is interpolated as its metadata says (``INTERPOLATION`` LAGRANGE,
HERMITE or LINEAR with ``INTERPOLATION_DEGREE``; absent: LAGRANGE of degree 7, what liaison
writes), in the OEM's frame (EME2000 about the Earth: smooth, inertial), at TDB seconds past
the scenario epoch, then mapped to the dynamics' frame (SI: m, m/s). Lagrange: the
polynomial through the ``degree + 1`` nearest states, position and velocity alike; Hermite:
through the ``degree // 2 + 1`` nearest states with their velocities as the position's
derivatives, the velocity that polynomial's derivative (the usual OEM reading: Orekit's,
GMAT's). Both vectorised over the query epochs (one window per epoch); tests check them
against scipy's ``BarycentricInterpolator`` and ``KroghInterpolator`` on the same nodes.

The map to the dynamics' frame is ``dynamics.state_frame.StateFrame``, the one of `liaison
export`: to the CRTBP's rotating frame by ``eme2000_to_crtbp`` at each query's epoch, or to
the ephemeris model's GCRF by the IERS frame bias.

Errors are located at the scenario's ``spacecraft[i].trajectory`` keys (ScenarioError): an
unreadable OEM (its own located CcsdsError), an unknown object, a frame or centre other than
EME2000 / EARTH, a CRTBP scenario without epoch, an OEM not covering ``0 .. duration_s``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from liaison_cli.ccsds import read_oem
from liaison_cli.dynamics.state_frame import FrameMappingError, StateFrame
from liaison_cli.errors import InputError, ScenarioError
from liaison_cli.scenario.model import OemTrajectory, Scenario

#: What an OEM without INTERPOLATION metadata is read with (what liaison's writer states).
DEFAULT_INTERPOLATION = ("LAGRANGE", 7)


@dataclass(frozen=True, slots=True, kw_only=True)
class OemTruth:
    """One object's OEM states and how to interpolate and map them; call it with TDB seconds
    past the scenario epoch ``(T,)`` for ``(T, 6)`` states in the dynamics' frame (SI)."""

    name: str
    t_s: np.ndarray  # (n,) TDB s past the scenario epoch
    states_m: np.ndarray  # (n, 6) EME2000, m and m/s
    method: str
    degree: int
    frame: StateFrame  # EME2000 <-> the dynamics' frame at the scenario epoch

    def inertial(self, t_s: np.ndarray) -> np.ndarray:
        """``(T, 6)`` interpolated EME2000 states (m, m/s)."""
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        lo, hi = self.t_s[0], self.t_s[-1]
        if t_s.size and (t_s.min() < lo - 1e-6 or t_s.max() > hi + 1e-6):
            raise InputError(
                f"OEM object {self.name}: states from {lo:.3f} s to {hi:.3f} s past the epoch, "
                f"asked for {t_s.min():.3f} s to {t_s.max():.3f} s"
            )
        if self.method == "HERMITE":
            return hermite(self.t_s, self.states_m, t_s, self.degree)
        return lagrange(self.t_s, self.states_m, t_s, self.degree)

    def __call__(self, t_s: np.ndarray) -> np.ndarray:
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        return self.frame.from_eme2000(self.inertial(t_s), t_s)


def _windows(nodes: np.ndarray, t: np.ndarray, size: int) -> np.ndarray:
    """``(T, size)`` indices of the ``size`` nodes around each query (centred, clipped)."""
    size = min(size, nodes.size)
    start = np.searchsorted(nodes, t) - size // 2
    start = np.clip(start, 0, nodes.size - size)
    return start[:, None] + np.arange(size)


def lagrange(nodes: np.ndarray, values: np.ndarray, t: np.ndarray, degree: int) -> np.ndarray:
    """``(T, d)`` the degree-``degree`` Lagrange interpolant of ``values`` ``(n, d)`` at ``t``
    through the ``degree + 1`` nearest nodes (LINEAR is degree 1)."""
    idx = _windows(nodes, t, degree + 1)
    X = nodes[idx]  # (T, k)
    dt = t[:, None] - X
    k = X.shape[1]
    weights = np.ones_like(X)
    for j in range(k):
        for m in range(k):
            if m != j:
                weights[:, j] *= dt[:, m] / (X[:, j] - X[:, m])
    return np.einsum("tk,tkd->td", weights, values[idx])


def hermite(nodes: np.ndarray, states: np.ndarray, t: np.ndarray, degree: int) -> np.ndarray:
    """``(T, 6)`` Hermite interpolation of states ``(n, 6)`` at ``t``: position through the
    ``degree // 2 + 1`` nearest nodes with velocity as its derivative (polynomial degree
    ``2 k - 1``), velocity the derivative of that polynomial."""
    idx = _windows(nodes, t, degree // 2 + 1)
    X = nodes[idx]
    dt = t[:, None] - X  # (T, k)
    k = X.shape[1]
    L = np.ones_like(X)  # L_j(t)
    dL = np.zeros_like(X)  # L_j'(t)
    dLj = np.zeros_like(X)  # L_j'(t_j) = sum_{m != j} 1 / (t_j - t_m)
    for j in range(k):
        for m in range(k):
            if m == j:
                continue
            d = X[:, j] - X[:, m]
            L[:, j] *= dt[:, m] / d
            dLj[:, j] += 1.0 / d
            term = 1.0 / d  # d/dt of factor m, times the product of the others
            for q in range(k):
                if q not in (j, m):
                    term = term * dt[:, q] / (X[:, j] - X[:, q])
            dL[:, j] += term
    a = 1.0 - 2.0 * dLj * dt
    h_pos = a * L**2  # basis of the values
    h_vel = dt * L**2  # basis of the derivatives
    dh_pos = -2.0 * dLj * L**2 + a * 2.0 * L * dL
    dh_vel = L**2 + dt * 2.0 * L * dL
    r, v = states[idx, :3], states[idx, 3:]  # (T, k, 3)
    position = np.einsum("tk,tkd->td", h_pos, r) + np.einsum("tk,tkd->td", h_vel, v)
    velocity = np.einsum("tk,tkd->td", dh_pos, r) + np.einsum("tk,tkd->td", dh_vel, v)
    return np.concatenate([position, velocity], axis=1)


#: A step between two OEM states more than this many times both neighbouring steps (or its one
#: neighbour at an end) is a gap: a variable-step ephemeris changes its step gradually (GMAT's,
#: at LPF's perilune, by less than 2 from one step to the next), a hole in the data at once.
GAP_RATIO = 10.0


def first_gap(t_s: np.ndarray) -> int | None:
    """Index ``k`` of the first step ``t_s[k] -> t_s[k + 1]`` longer than :data:`GAP_RATIO`
    times its neighbouring steps, or None."""
    steps = np.diff(np.asarray(t_s, dtype=float))
    if steps.size < 2:
        return None
    before = np.concatenate([[0.0], steps[:-1]])
    after = np.concatenate([steps[1:], [0.0]])
    neighbours = np.maximum(before, after)
    gaps = np.flatnonzero(steps > GAP_RATIO * neighbours)
    return int(gaps[0]) if gaps.size else None


def oem_truth(source: OemTrajectory, system, scenario: Scenario, key: str) -> OemTruth:
    """Read and check ``source`` for the scenario's spacecraft at key path ``key``
    (``spacecraft[i].trajectory``); raise a located ScenarioError when it cannot serve."""

    def fail(sub: str, expected: str, got: str, hint: str | None = None):
        return ScenarioError([scenario.issue(f"{key}.{sub}", expected, got, hint)])

    base = scenario.source_path.parent if scenario.source_path else Path.cwd()
    path = Path(source.oem) if Path(source.oem).is_absolute() else base / source.oem
    if not path.is_file():
        raise fail(
            "oem", "an OEM file (relative to the scenario's directory)", f"{path}: no such file"
        )
    try:
        frame = StateFrame.of_dynamics(system, scenario.epoch, where=str(path))
    except FrameMappingError as exc:
        raise fail(
            "oem", "a scenario with 'epoch_utc' (the OEM's EME2000 states are mapped to the "
            "dynamics' frame at that epoch)", f"{system.frame.value} dynamics, epoch "
            f"{scenario.epoch}", str(exc),
        ) from None  # fmt: skip
    oem = read_oem(path)  # its own located CcsdsError (file, line, keyword)
    segments = [s for s in oem.segments if s.object_name == source.object_name]
    names = sorted({s.object_name for s in oem.segments})
    if not segments:
        raise fail(
            "object", f"an OBJECT_NAME of {path} ({', '.join(names)})", repr(source.object_name)
        )
    if len(segments) > 1:
        raise fail("object", "an object with one segment in the OEM", f"{len(segments)} segments")
    segment = segments[0]
    if segment.ref_frame != "EME2000" or segment.center_name != "EARTH":
        raise fail(
            "oem", "states in EME2000 about the EARTH",
            f"REF_FRAME {segment.ref_frame}, CENTER_NAME {segment.center_name} in {path}",
        )  # fmt: skip
    from liaison_cli.scenario.tracking_reader import tdb_seconds_since

    t = tdb_seconds_since(segment.epochs, scenario.epoch)
    if t[0] > 1e-6 or t[-1] < scenario.duration_s - 1e-6:
        raise fail(
            "oem", f"states covering the scenario's span 0 .. {scenario.duration_s:g} s",
            f"{t[0]:.3f} .. {t[-1]:.3f} s past the epoch in {path}",
        )  # fmt: skip
    gap = first_gap(t)
    if gap is not None:
        line = f"line {segment.state_lines[gap + 1]} of " if segment.state_lines else ""
        steps = np.diff(t)
        near = ", ".join(f"{s:.6g} s" for s in steps[max(gap - 1, 0) : gap + 2] if s != steps[gap])
        raise fail(
            "oem", f"states without a gap: no step more than {GAP_RATIO:g} times its neighbours' "
            "(an OEM segment is interpolated across every step)",
            f"a {steps[gap]:.6g} s step before the state at {line}{path} (next to {near})",
            "give the states across the gap, or make the scenario's span end before it",
        )  # fmt: skip
    method, degree = DEFAULT_INTERPOLATION
    if segment.interpolation is not None:
        method = segment.interpolation
        degree = 1 if method == "LINEAR" else int(segment.interpolation_degree)
    if (method == "HERMITE" and segment.states_si.shape[0] < degree // 2 + 1) or degree < 1:
        raise fail("oem", f"enough states for {method} of degree {degree}", str(len(t)))
    return OemTruth(
        name=source.object_name,
        t_s=np.asarray(t, dtype=float),
        states_m=np.asarray(segment.states_si, dtype=float),
        method=method,
        degree=degree,
        frame=frame,
    )


def initial_state_si(source: OemTrajectory, system, scenario: Scenario, key: str) -> np.ndarray:
    """``(6,)`` the state at t = 0 of an OEM trajectory in the dynamics' frame (SI: the
    CRTBP's rotating frame, or the ephemeris model's GCRF)."""
    return oem_truth(source, system, scenario, key)(np.zeros(1))[0]


def truth_trajectories(scenario: Scenario, system) -> tuple:
    """Per spacecraft: its :class:`OemTruth` when its trajectory is an OEM, else None."""
    return tuple(
        oem_truth(sc.initial_state, system, scenario, f"spacecraft[{i}].trajectory")
        if isinstance(sc.initial_state, OemTrajectory)
        else None
        for i, sc in enumerate(scenario.spacecraft)
    )
