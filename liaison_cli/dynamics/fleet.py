"""Propagating a scenario's spacecraft when the force model gives each its own parameters.

The ephemeris model's solar radiation pressure depends on each spacecraft's Cr, area and mass,
so its scenario model is a *fleet* (``EphemerisSystem.for_fleet``): ``kernel_params`` is
``(n_sc, p)``, one row per spacecraft, which the filter's per-lane integrator takes as it is.
:func:`~liaison_cli.dynamics.propagate.propagate` takes one parameter array per call, so
:func:`propagate_fleet` calls it once per spacecraft (a loop over a scenario's few
spacecraft, never over runs or epochs). A model with one parameter row (the CRTBP) goes
through in one call, unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from liaison_cli.dynamics.model import Dynamics
from liaison_cli.dynamics.propagate import Propagation, propagate
from liaison_cli.errors import InputError


def is_fleet(dynamics: Dynamics) -> bool:
    """True when ``dynamics.kernel_params`` has one row per spacecraft."""
    return np.ndim(dynamics.kernel_params) == 2


def spacecraft_dynamics(dynamics: Dynamics, i: int) -> Dynamics:
    """The one-spacecraft model of spacecraft ``i`` (``dynamics`` itself when not a fleet)."""
    return dynamics.for_spacecraft(i) if is_fleet(dynamics) else dynamics


def propagate_fleet(
    dynamics: Dynamics,
    initial_states_si: np.ndarray,
    t_s: np.ndarray,
    *,
    with_stm: bool = False,
    parameters: Sequence[str] = (),
    rtol: float = 1e-13,
    atol: float = 1e-13,
    steps_per_interval: int | None = None,
) -> Propagation:
    """:func:`~liaison_cli.dynamics.propagate.propagate` of ``(n_sc, ..., 6)`` states, the
    leading axis the spacecraft of ``dynamics`` (each with its own parameter row when it is a
    fleet)."""
    kwargs = dict(
        with_stm=with_stm,
        parameters=parameters,
        rtol=rtol,
        atol=atol,
        steps_per_interval=steps_per_interval,
    )
    if not is_fleet(dynamics):
        return propagate(dynamics, initial_states_si, t_s, **kwargs)
    x = np.asarray(initial_states_si, dtype=float)
    n_sc = np.shape(dynamics.kernel_params)[0]
    if x.ndim < 2 or x.shape[0] != n_sc:
        raise InputError(
            f"a fleet of {n_sc} spacecraft needs initial states (n_sc={n_sc}, ..., 6), "
            f"got {x.shape}"
        )
    each = [propagate(dynamics.for_spacecraft(i), x[i], t_s, **kwargs) for i in range(n_sc)]
    stms = None if each[0].stms is None else np.stack([p.stms for p in each])
    return Propagation(
        t=each[0].t,
        states=np.stack([p.states for p in each]),
        stms=stms,
        parameter_names=each[0].parameter_names,
    )
