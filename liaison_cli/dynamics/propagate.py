"""The one propagator: states and state transition matrices on a time grid, batched.

Every trajectory in liaison (truth, filter prediction, observability, CRLB, halo design) goes
through :func:`propagate` (SI) or :func:`propagate_nd` (the model's internal units).  The
integrator is the Dormand-Prince 8(5,3) pair (DOP853; Hairer, Norsett & Wanner, *Solving
Ordinary Differential Equations I*, 2nd ed., section II.10) compiled with numba:

* adaptive steps with the DOP853 error estimate (the same controller as scipy's ``DOP853``)
  and its 7th-order dense output at the output times, for free propagation;
* a fixed number of 8th-order sub-steps per output interval (``steps_per_interval``), for
  filters whose measurement grid sets the intervals.

Batches of initial states (Monte Carlo copies, several spacecraft) run in parallel over the
leading axes (``numba.prange``).  Each state carries its own 6x6 STM: spacecraft are independent,
so there is never a dense 12x12 propagation.  On request (``parameters=``) the STM carries
``p`` dynamic-parameter columns, ``6 x (6 + p)`` (``d x / d p``, e.g. the CRTBP mass ratio);
without them nothing changes (docs/design/propagator.md, "Parameter columns").

A dynamics model plugs in through the :class:`~liaison_cli.dynamics.model.Dynamics` protocol:
``model_id`` (its branch of the dispatch in dynamics/kernels.py, ``model_acceleration`` and
``model_parameter_partials``), ``kernel_params`` (a float64 array given to the kernel),
``parameters`` (which of them may get STM columns) and ``units`` (a
:class:`~liaison_cli.frames.CanonicalUnits` mapping internal units to SI; ``length_m = time_s =
1`` for a model that works in SI).  The kernel signature has the time in it, so a
time-dependent (ephemeris) model needs no change in any caller.  The kernels take the model as
a :data:`KernelModel` and their scratch arrays as a :data:`Workspace` (namedtuples of arrays).
"""

from __future__ import annotations

from collections import namedtuple
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from liaison_cli.dynamics import dop853_tableau as _dop853
from liaison_cli.dynamics.kernels import (
    model_acceleration,
    model_parameter_partials,
    model_region,
)
from liaison_cli.dynamics.model import Dynamics, parameter_columns
from liaison_cli.errors import InputError, PropagationError

# Butcher tableau of DOP853 (the published coefficients, as tabulated by scipy).
_N_STAGES = _dop853.N_STAGES
_A = np.ascontiguousarray(_dop853.A[:_N_STAGES, :_N_STAGES], dtype=np.float64)
_B = np.ascontiguousarray(_dop853.B, dtype=np.float64)
_C = np.ascontiguousarray(_dop853.C[:_N_STAGES], dtype=np.float64)
_E3 = np.ascontiguousarray(_dop853.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_dop853.E5, dtype=np.float64)
# Dense output (7th-order continuous extension): three extra stages and the matrix D.
_N_STAGES_EXT = _dop853.N_STAGES_EXTENDED
_A_EXT = np.ascontiguousarray(_dop853.A, dtype=np.float64)
_C_EXT = np.ascontiguousarray(_dop853.C, dtype=np.float64)
_D = np.ascontiguousarray(_dop853.D, dtype=np.float64)
_INTERPOLATOR_POWER = _dop853.INTERPOLATOR_POWER

# Step-size controller (as in scipy.integrate.DOP853).
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_ERROR_EXPONENT = -1.0 / 8.0

STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_UNDERFLOW = 2
STATUS_NOT_FINITE = 3
_STATUS_TEXT = {
    STATUS_MAX_STEPS: "too many steps",
    STATUS_STEP_UNDERFLOW: "step size underflow",
    STATUS_NOT_FINITE: "non-finite state",
}


#: Most dynamic-parameter columns an STM may carry (6 x (6 + p)).
MAX_PARAMETER_COLUMNS = 8

#: The model as the kernels see it: ``model_id`` (int), ``params`` ``(p_all,)`` float64 (the
#: model's ``kernel_params``), ``param_index`` ``(p,)`` int64: the entries of ``params`` whose
#: STM columns are integrated (empty: plain 6 x 6 STMs).
KernelModel = namedtuple("KernelModel", ["model_id", "params", "param_index"])
#: One trajectory's scratch arrays: ``K`` (16, n) stages, ``y_new``, ``y_old``, ``work`` (n,),
#: ``F`` (7, n) dense-output coefficients, ``acc`` (3,), ``dadr``, ``dadv`` (3, 3), ``dadp``
#: (3, p); ``n = 6 + 6 (6 + p)`` with the STM, 6 without.
Workspace = namedtuple(
    "Workspace", ["K", "y_new", "y_old", "work", "F", "acc", "dadr", "dadv", "dadp"]
)

#: ``param_index`` of a model without parameter columns (read only: never written).
_NO_PARAMETERS = np.zeros(0, dtype=np.int64)


@dataclass(frozen=True, slots=True)
class Propagation:
    """States (and STMs) on a time grid.

    Attributes
    ----------
    t : np.ndarray
        ``(n_times,)`` output times (s for :func:`propagate`, internal units for
        :func:`propagate_nd`); ``t[0]`` is the initial epoch.
    states : np.ndarray
        ``(..., n_times, 6)`` states; the leading axes are those of the initial states.
    stms : np.ndarray | None
        ``(..., n_times, 6, 6 + p)`` ``[Phi(t_k, t_0), d x(t_k) / d p]``, or None when not
        requested; ``p = len(parameter_names)`` (0 by default: plain 6 x 6 STMs).
    parameter_names : tuple[str, ...]
        The dynamic parameters of the STM's last ``p`` columns, in order.
    """

    t: np.ndarray
    states: np.ndarray
    stms: np.ndarray | None
    parameter_names: tuple[str, ...] = ()

    @property
    def state_stms(self) -> np.ndarray | None:
        """``(..., n_times, 6, 6)`` ``Phi(t_k, t_0)`` alone."""
        return None if self.stms is None else self.stms[..., :6]

    @property
    def parameter_stms(self) -> np.ndarray | None:
        """``(..., n_times, 6, p)`` ``d x(t_k) / d p`` alone (the parameter columns)."""
        return None if self.stms is None else self.stms[..., 6:]


# ---------------------------------------------------------------------------------------------
# Kernels
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _rates(model, t, y, dy, with_stm, acc, dadr, dadv, dadp):
    """Fill ``dy`` with d/dt of ``y`` = state (6,) or state + row-major ``6 x (6 + p)`` STM.

    ``d(Phi)/dt = A Phi + [0, 0; 0, da/dp]`` with ``A = [[0, I], [da/dr, da/dv]]``: the
    variational equations with the parameter columns (``Phi(t_0) = [I, 0]``).
    """
    model_acceleration(model.model_id, t, y, model.params, acc, dadr, dadv, with_stm)
    for i in range(3):
        dy[i] = y[3 + i]
        dy[3 + i] = acc[i]
    if with_stm:
        p = model.param_index.shape[0]
        nc = 6 + p
        if p > 0:
            model_parameter_partials(model.model_id, t, y, model.params, model.param_index, dadp)
        # Phi rows start at y[6], each nc long
        for j in range(nc):
            for i in range(3):
                dy[6 + nc * i + j] = y[6 + nc * (3 + i) + j]
            for i in range(3):
                s = 0.0
                for k in range(3):
                    s += dadr[i, k] * y[6 + nc * k + j] + dadv[i, k] * y[6 + nc * (3 + k) + j]
                if j >= 6:
                    s += dadp[i, j - 6]
                dy[6 + nc * (3 + i) + j] = s


@numba.njit(cache=True)
def derivatives(model_id, t, y, params, dy, with_stm, acc, dadr, dadv):
    """Fill ``dy`` with d/dt of ``y`` = state (6,) or state + row-major 6 x 6 STM (42,)."""
    model = KernelModel(model_id, params, _NO_PARAMETERS)
    _rates(model, t, y, dy, with_stm, acc, dadr, dadv, dadr[:, :0])


@numba.njit(cache=True)
def _dop853_step(model, t, y, h, with_stm, ws):
    """One DOP853 step from ``(t, y)`` with ``ws.K[0] = f(t, y)`` already filled; writes
    ``ws.y_new`` and ``ws.K[_N_STAGES] = f(t + h, y_new)``."""
    n = y.shape[0]
    K, y_new, work = ws.K, ws.y_new, ws.work
    # axpy order (stage outer, component inner) so that the inner loops vectorise
    for s in range(1, _N_STAGES):
        for i in range(n):
            work[i] = y[i]
        for j in range(s):
            a = h * _A[s, j]
            if a != 0.0:
                for i in range(n):
                    work[i] += a * K[j, i]
        _rates(model, t + _C[s] * h, work, K[s], with_stm, ws.acc, ws.dadr, ws.dadv, ws.dadp)
    for i in range(n):
        y_new[i] = y[i]
    for j in range(_N_STAGES):
        b = h * _B[j]
        if b != 0.0:
            for i in range(n):
                y_new[i] += b * K[j, i]
    _rates(model, t + h, y_new, K[_N_STAGES], with_stm, ws.acc, ws.dadr, ws.dadv, ws.dadp)


@numba.njit(cache=True)
def _error_norm(y, y_new, K, h, rtol, atol):
    n = y.shape[0]
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        a5 = 0.0
        a3 = 0.0
        for j in range(_N_STAGES + 1):
            a5 += _E5[j] * K[j, i]
            a3 += _E3[j] * K[j, i]
        e5 += (a5 / scale) ** 2
        e3 += (a3 / scale) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * n)


@numba.njit(cache=True)
def _integrate_fixed(model, y, t0, t1, n_steps, with_stm, ws):
    """Advance ``y`` in place from ``t0`` to ``t1`` in ``n_steps`` equal 8th-order steps."""
    n = y.shape[0]
    K = ws.K
    h = (t1 - t0) / n_steps
    t = t0
    _rates(model, t, y, K[0], with_stm, ws.acc, ws.dadr, ws.dadv, ws.dadp)
    for _ in range(n_steps):
        _dop853_step(model, t, y, h, with_stm, ws)
        for i in range(n):
            y[i] = ws.y_new[i]
            K[0, i] = K[_N_STAGES, i]
        t += h


@numba.njit(cache=True)
def integrate_fixed(
    model_id, params, y, t0, t1, n_steps, with_stm, K, y_new, work, acc, dadr, dadv
):
    """Advance ``y`` in place from ``t0`` to ``t1`` in ``n_steps`` equal 8th-order steps.

    The building block of filters that step on a measurement grid (no error control: the
    caller chooses ``n_steps``).  ``K`` is ``(13, n)`` workspace, ``y_new`` and ``work`` ``(n,)``;
    6 x 6 STMs (the parameter columns go through :func:`propagate_nd`).
    """
    ws = Workspace(K, y_new, work, work, K, acc, dadr, dadv, dadr[:, :0])  # y_old, F unused
    model = KernelModel(model_id, params, _NO_PARAMETERS)
    _integrate_fixed(model, y, t0, t1, n_steps, with_stm, ws)


@numba.njit(cache=True)
def _dense_coefficients(model, t_old, y_old, y_new, h, with_stm, ws):
    """Fill ``ws.F`` (7, n), the DOP853 continuous extension of the step just taken (K rows
    0..12 hold its stages, K[12] = f(t_old + h, y_new)); rows 13..15 of K get the extra stages."""
    n = y_old.shape[0]
    K, F, work = ws.K, ws.F, ws.work
    for s in range(_N_STAGES + 1, _N_STAGES_EXT):
        for i in range(n):
            v = 0.0
            for j in range(s):
                v += _A_EXT[s, j] * K[j, i]
            work[i] = y_old[i] + h * v
        _rates(
            model, t_old + _C_EXT[s] * h, work, K[s], with_stm, ws.acc, ws.dadr, ws.dadv, ws.dadp
        )
    for i in range(n):
        dy = y_new[i] - y_old[i]
        F[0, i] = dy
        F[1, i] = h * K[0, i] - dy
        F[2, i] = 2.0 * dy - h * (K[_N_STAGES, i] + K[0, i])
        for r in range(_INTERPOLATOR_POWER - 3):
            v = 0.0
            for j in range(_N_STAGES_EXT):
                v += _D[r, j] * K[j, i]
            F[3 + r, i] = h * v


@numba.njit(cache=True)
def _dense_evaluate(F, y_old, x, out):
    """Evaluate the continuous extension at the step fraction ``x`` in [0, 1] into ``out``."""
    n = y_old.shape[0]
    for i in range(n):
        v = 0.0
        for k in range(_INTERPOLATOR_POWER):
            v += F[_INTERPOLATOR_POWER - 1 - k, i]
            if k % 2 == 0:
                v *= x
            else:
                v *= 1.0 - x
        out[i] = v + y_old[i]


#: A region change (kernels.model_region) is located to this fraction of its step, and the
#: retaken step ends this much further on: past the change even where the dense output the
#: bisection reads is a little off the step's end (a step that straddles a change by 1e-7 of
#: itself commits an error of order its square: nothing).
_EVENT_TOLERANCE = 1e-12
_EVENT_MARGIN = 1e-7


@numba.njit(cache=True)
def _locate_region_change(model, t_old, y_old, x_hi, h, region, ws):
    """Return the step fraction in ``(0, x_hi]`` just past the region change (the dense output
    ``ws.F`` of the step ``h`` from ``(t_old, y_old)`` in region ``region`` at ``t_old``, in
    another at the fraction ``x_hi``): bisection to :data:`_EVENT_TOLERANCE`."""
    lo, hi = 0.0, x_hi
    while hi - lo > _EVENT_TOLERANCE:
        x = 0.5 * (lo + hi)
        _dense_evaluate(ws.F, y_old, x, ws.y_old)
        if model_region(model.model_id, t_old + x * h, ws.y_old, model.params) == region:
            lo = x
        else:
            hi = x
    return hi


@numba.njit(cache=True)
def _region_change(model, t, tc, y, t_new, step, direction, k, region, changed, with_stm, ws):
    """``(x, have_dense)``: the fraction of the step just taken (``tc`` -> ``t_new``,
    ``ws.y_new`` its end) just past its first region change (kernels.model_region), or 2.0
    when it stays in ``region``: at its end (``changed``: it is in another) and at the output
    times ``t[k:]`` inside it, where the dense output would be evaluated; ``have_dense``:
    ``ws.F`` holds the step's dense output."""
    h = direction * step
    x_hi = 2.0
    have_dense = False
    if changed:
        x_hi = 1.0
        _dense_coefficients(model, tc, y, ws.y_new, h, with_stm, ws)
        have_dense = True
    else:
        while k < t.shape[0] and (t[k] - t_new) * direction < 0.0:
            if not have_dense:
                _dense_coefficients(model, tc, y, ws.y_new, h, with_stm, ws)
                have_dense = True
            x = (t[k] - tc) / h
            _dense_evaluate(ws.F, y, x, ws.y_old)
            if model_region(model.model_id, t[k], ws.y_old, model.params) != region:
                x_hi = x
                break
            k += 1
    if x_hi > 1.0:
        return x_hi, have_dense
    return _locate_region_change(model, tc, y, x_hi, h, region, ws), have_dense


@numba.njit(cache=True)
def integrate_adaptive(model, y, t, h, rtol, atol, max_steps, with_stm, out, ws):
    """Integrate ``y`` from ``t[0]`` to ``t[-1]`` with adaptive DOP853 steps, writing the state
    at every ``t[k]`` into ``out[k]`` from the dense output (exact at ``t[-1]``).

    A step that leaves the region it starts in (kernels.model_region: the ephemeris' shadow
    edges, where the acceleration is not smooth), at its end or at an output time inside
    it, is retaken to end just past the change (located on its dense output); so each step,
    and each interpolation, lies within one smooth piece (docs/design/propagator.md,
    "Events").

    ``model`` is a :data:`KernelModel`, ``ws`` a :data:`Workspace` (``K`` (16, n), ``F``
    (7, n)). Returns ``(status, t_failed)``.
    """
    n = y.shape[0]
    n_times = t.shape[0]
    K, y_new, y_old = ws.K, ws.y_new, ws.y_old
    for i in range(n):
        out[0, i] = y[i]
    if n_times == 1:
        return STATUS_OK, t[0]
    direction = 1.0 if t[-1] >= t[0] else -1.0
    t_end = t[-1]
    tc = t[0]
    h = abs(h)
    min_step = 10.0 * np.finfo(np.float64).eps * max(abs(t[0]), abs(t_end), 1.0)
    _rates(model, tc, y, K[0], with_stm, ws.acc, ws.dadr, ws.dadv, ws.dadp)
    region = model_region(model.model_id, tc, y, model.params)
    event_step = 0.0  # > 0: the step to a located region change, being retaken
    h_resume = h
    k = 1
    steps = 0
    while k < n_times:
        remaining = abs(t_end - tc)
        last = event_step == 0.0 and h >= remaining
        step = event_step if event_step > 0.0 else (remaining if last else h)
        if step < min_step:
            return STATUS_STEP_UNDERFLOW, tc
        _dop853_step(model, tc, y, direction * step, with_stm, ws)
        err = _error_norm(y, y_new, K, step, rtol, atol)
        steps += 1
        if steps > max_steps:
            return STATUS_MAX_STEPS, tc
        if not np.isfinite(err):
            return STATUS_NOT_FINITE, tc
        if err >= 1.0:
            h = step * max(_MIN_FACTOR, _SAFETY * err**_ERROR_EXPONENT)
            event_step = 0.0  # the change is located again on the smaller step
            continue
        t_new = t_end if last else tc + direction * step
        r_new = model_region(model.model_id, t_new, y_new, model.params)
        have_dense = False
        if event_step == 0.0:
            x, have_dense = _region_change(
                model, t, tc, y, t_new, step, direction, k, region, r_new != region, with_stm, ws
            )
            if x + _EVENT_MARGIN < 1.0:  # else the change is at the step's end: taken as is
                event_step, h_resume = (x + _EVENT_MARGIN) * step, step
                continue
        while k < n_times and (t[k] - t_new) * direction <= 0.0:
            if t[k] == t_new:
                for i in range(n):
                    out[k, i] = y_new[i]
            else:
                if not have_dense:
                    _dense_coefficients(model, tc, y, y_new, direction * step, with_stm, ws)
                    have_dense = True
                _dense_evaluate(ws.F, y, (t[k] - tc) / (direction * step), y_old)
                for i in range(n):
                    out[k, i] = y_old[i]
            k += 1
        for i in range(n):
            y[i] = y_new[i]
            K[0, i] = K[_N_STAGES, i]
        tc = t_new
        region = r_new
        if event_step > 0.0:  # past the change: back to the step size it interrupted
            event_step, h = 0.0, h_resume
            continue
        factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY * err**_ERROR_EXPONENT)
        h = step * factor
    return STATUS_OK, tc


@numba.njit(cache=True)
def _workspace(n, p):
    """A :data:`Workspace` for ``n`` integrated components and ``p`` parameter columns."""
    K, F = np.empty((_N_STAGES_EXT, n)), np.empty((_INTERPOLATOR_POWER, n))
    y_new, y_old, work = np.empty(n), np.empty(n), np.empty(n)
    return Workspace(
        K, y_new, y_old, work, F, np.empty(3), np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, p))
    )


@numba.njit(cache=True, parallel=True)
def _propagate_batch(model, y0, t, with_stm, rtol, atol, max_steps, fixed_steps):
    """Propagate ``y0`` (batch, 6) over the grid ``t`` (n_times,) with the :data:`KernelModel`
    ``model``: returns states, STMs ``(batch, n_times, 6, 6 + p)``, status, failure times."""
    n_batch = y0.shape[0]
    n_times = t.shape[0]
    p = model.param_index.shape[0]
    nc = 6 + p
    n = 6 + 6 * nc if with_stm else 6
    states = np.empty((n_batch, n_times, 6))
    stms = np.empty((n_batch, n_times if with_stm else 0, 6, nc))
    status = np.zeros(n_batch, dtype=np.int8)
    fail_time = np.full(n_batch, np.nan)
    for b in numba.prange(n_batch):
        y = np.zeros(n)
        y[:6] = y0[b]
        if with_stm:
            for i in range(6):
                y[6 + nc * i + i] = 1.0
        ws = _workspace(n, p)
        out = np.empty((n_times, n))
        if fixed_steps > 0:
            out[0] = y
            for k in range(1, n_times):
                _integrate_fixed(model, y, t[k - 1], t[k], fixed_steps, with_stm, ws)
                if not np.all(np.isfinite(y)):
                    status[b] = STATUS_NOT_FINITE
                    fail_time[b] = t[k - 1]
                    break
                out[k] = y
        else:
            h0 = min(abs(t[-1] - t[0]), 1e-2) if n_times > 1 else 1e-2
            st, t_fail = integrate_adaptive(
                model, y, t, h0, rtol, atol, max_steps, with_stm, out, ws
            )
            if st != STATUS_OK:
                status[b] = st
                fail_time[b] = t_fail
        if status[b] != STATUS_OK:
            states[b] = np.nan
            if with_stm:
                stms[b] = np.nan
            continue
        for k in range(n_times):
            for i in range(6):
                states[b, k, i] = out[k, i]
            if with_stm:
                for i in range(6):
                    for j in range(nc):
                        stms[b, k, i, j] = out[k, 6 + nc * i + j]
    return states, stms, status, fail_time


# ---------------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------------


def propagate_nd(
    dynamics: Dynamics,
    initial_state: np.ndarray,
    t: np.ndarray,
    *,
    with_stm: bool = False,
    parameters: Sequence[str] = (),
    rtol: float = 1e-13,
    atol: float = 1e-13,
    steps_per_interval: int | None = None,
    max_steps: int = 10_000_000,
) -> Propagation:
    """Propagate states given in the model's internal (e.g. CRTBP nondimensional) units.

    Parameters
    ----------
    dynamics
        The force model (dynamics/model.py).
    initial_state
        ``(..., 6)`` states at ``t[0]``, internal units.
    t
        ``(n_times,)`` strictly monotonic output times, internal units.
    with_stm
        Also integrate ``Phi(t_k, t_0)`` per state.
    parameters
        Names of dynamic parameters (``dynamics.parameters``, e.g. ``("mass_ratio",)``) whose
        columns ``d x / d p`` the STMs carry after their 6 state columns (``with_stm`` only;
        at most :data:`MAX_PARAMETER_COLUMNS`). Internal units here. Empty by default: the
        6 x 6 STMs cost nothing more.
    rtol, atol
        Tolerances of the adaptive controller (applied to state and STM components, the
        parameter columns included).
    steps_per_interval
        If given, take this many fixed 8th-order steps per output interval instead.
    max_steps
        Adaptive steps allowed (accepted and rejected) before giving up.

    Raises
    ------
    PropagationError
        When any member of the batch fails; the message names the first failed index and time.
    """
    y0 = np.asarray(initial_state, dtype=np.float64)
    if y0.shape[-1] != 6:
        raise InputError(f"initial_state must have shape (..., 6), got {y0.shape}")
    grid = np.ascontiguousarray(np.asarray(t, dtype=np.float64).ravel())
    if grid.size < 1:
        raise InputError("t must hold at least one time")
    steps = np.diff(grid)
    if grid.size > 1 and not (np.all(steps > 0) or np.all(steps < 0)):
        raise InputError("t must be strictly monotonic")
    if steps_per_interval is not None and steps_per_interval < 1:
        raise InputError(f"steps_per_interval must be >= 1, got {steps_per_interval}")
    names = tuple(parameters)
    if names and not with_stm:
        raise InputError("parameter columns need the STM: pass with_stm=True with parameters")
    if len(names) > MAX_PARAMETER_COLUMNS:
        raise InputError(
            f"at most {MAX_PARAMETER_COLUMNS} parameter columns, got {len(names)}: {list(names)}"
        )
    param_index = parameter_columns(dynamics, names)[0] if names else _NO_PARAMETERS
    batch_shape = y0.shape[:-1]
    flat = np.ascontiguousarray(y0.reshape(-1, 6))
    params = np.ascontiguousarray(dynamics.kernel_params, dtype=np.float64)
    model = KernelModel(int(dynamics.model_id), params, param_index)
    states, stms, status, fail_time = _propagate_batch(
        model,
        flat,
        grid,
        with_stm,
        rtol,
        atol,
        max_steps,
        0 if steps_per_interval is None else int(steps_per_interval),
    )
    failed = np.flatnonzero(status)
    if failed.size:
        b = int(failed[0])
        raise PropagationError(
            f"integration failed for batch member {b} of {flat.shape[0]} at t={fail_time[b]:.9g} "
            f"({_STATUS_TEXT.get(int(status[b]), 'unknown')}); check initial_state (a collision "
            "with a primary?) or loosen rtol/atol",
            member=b,
            t=float(fail_time[b]),
        )
    states = states.reshape(batch_shape + (grid.size, 6))
    nc = 6 + len(names)
    stms_out = stms.reshape(batch_shape + (grid.size, 6, nc)) if with_stm else None
    return Propagation(t=grid, states=states, stms=stms_out, parameter_names=names)


def propagate(
    dynamics: Dynamics,
    initial_state_si: np.ndarray,
    t_s: np.ndarray,
    *,
    with_stm: bool = False,
    parameters: Sequence[str] = (),
    rtol: float = 1e-13,
    atol: float = 1e-13,
    steps_per_interval: int | None = None,
) -> Propagation:
    """Propagate ``(..., 6)`` SI states (m, m/s, in the model's frame) to the times ``t_s`` (s).

    The model's internal units (``dynamics.units``) are used inside; the tolerances apply in
    those units.  Returned states are SI; STMs are ``Phi_si = S Phi S^-1``
    (frames.CanonicalUnits) and the parameter columns ``d x_si / d p_si = S (d x / d p) / c``
    with ``c`` the parameter's ``si_per_internal`` (1 for the CRTBP mass ratio). See
    :func:`propagate_nd` for the parameters.
    """
    units = dynamics.units
    names = tuple(parameters)
    nd = propagate_nd(
        dynamics,
        units.state_from_si(initial_state_si),
        units.time_from_si(np.asarray(t_s, dtype=float)),
        with_stm=with_stm,
        parameters=names,
        rtol=rtol,
        atol=atol,
        steps_per_interval=steps_per_interval,
    )
    stms = None
    if nd.stms is not None:
        stms = np.empty_like(nd.stms)
        stms[..., :6] = units.stm_to_si(nd.stms[..., :6])
        if names:
            per_internal = parameter_columns(dynamics, names)[1]
            stms[..., 6:] = nd.stms[..., 6:] * units.state_scale[:, None] / per_internal
    return Propagation(
        t=np.asarray(t_s, dtype=float).ravel(),
        states=units.state_to_si(nd.states),
        stms=stms,
        parameter_names=names,
    )
