"""The model dispatch of the numba kernels: the one place that maps a dynamics model's
``model_id`` to the functions evaluating its accelerations, their state partials and their
parameter partials (ARCHITECTURE.md, ``dynamics/kernels.py``).

A model adds one branch here (``crtbp.py``: model 0, ``ephemeris.py``: model 1) and no caller
changes: the integrator (propagate.py) and the filter's lanes integrator call these.
"""

from __future__ import annotations

import numba
import numpy as np

from liaison_cli.dynamics.crtbp import (
    CRTBP_MODEL_ID,
    crtbp_acceleration_partials,
    crtbp_parameter_partials,
)
from liaison_cli.dynamics.ephemeris import (
    EPHEMERIS_MODEL_ID,
    ephemeris_acceleration_partials,
    ephemeris_parameter_partials,
)
from liaison_cli.dynamics.shadow_regions import ephemeris_region


@numba.njit(cache=True, inline="always")
def model_acceleration(model_id, t, y, params, acc, dadr, dadv, with_partials):
    """Evaluate the acceleration (and partials) of model ``model_id``: the one dispatch point."""
    if model_id == CRTBP_MODEL_ID:
        crtbp_acceleration_partials(t, y, params, acc, dadr, dadv, with_partials)
    elif model_id == EPHEMERIS_MODEL_ID:
        ephemeris_acceleration_partials(t, y, params, acc, dadr, dadv, with_partials)
    else:
        acc[:] = np.nan


@numba.njit(cache=True, inline="always")
def model_parameter_partials(model_id, t, y, params, param_index, dadp):
    """Fill ``dadp`` (3, p): ``d acc / d params[param_index[c]]``; the dispatch point of the
    parameter columns (only called when ``p > 0``)."""
    if model_id == CRTBP_MODEL_ID:
        crtbp_parameter_partials(t, y, params, param_index, dadp)
    elif model_id == EPHEMERIS_MODEL_ID:
        ephemeris_parameter_partials(t, y, params, param_index, dadp)
    else:
        dadp[:, :] = np.nan


@numba.njit(cache=True, inline="always")
def model_region(model_id, t, y, params):
    """The piece of model ``model_id``'s state space that ``(t, y)`` lies in, on which its
    acceleration is smooth (an int; the ephemeris' shadow regions, dynamics/shadow_regions.py;
    0 everywhere for a smooth model): the adaptive integrator ends a step where it changes."""
    if model_id == EPHEMERIS_MODEL_ID:
        return ephemeris_region(t, y, params)
    return 0
