"""Constant parameters of the measurement model (a bias, a clock offset or drift) and of the
dynamics (a spacecraft's SRP coefficient Cr), and how the filter treats each: estimated (in
the state), considered (Schmidt-Kalman) or neglected.

A parameter enters observables through its measurement terms: term ``(j, c0, c1)`` adds
``(c0 + c1 t) p`` to observable ``j`` (``t`` s since the a-priori epoch), so ``c0 + c1 t`` is
its partial (docs/design/filters.md, "Measurement-model parameters"). The filter kernel takes
the terms as tables: :func:`term_tables` builds them from parameters, :func:`parameter_terms`
normalises hand-made ones.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from liaison_cli.errors import InputError


class ParameterRole(enum.Enum):
    """How the filter treats a parameter (the values are the results file's strings)."""

    ESTIMATED = "estimated"  # in the state: H gets its partial, Phi a 1
    CONSIDERED = "considered"  # Schmidt-Kalman: a-priori value and covariance, not estimated
    NEGLECTED = "neglected"  # the filter ignores it (it is still in the measurements)


class ParameterKind(enum.Enum):
    """What a parameter is (its measurement terms follow from it)."""

    BIAS = "bias"  # an observable's constant bias: 1 on that observable
    CLOCK_OFFSET = "clock_offset"  # c dt_0: 1 on the link's ranges
    CLOCK_DRIFT = "clock_drift"  # c d(dt)/dt: t on the link's ranges, 1 on its range-rates
    REFLECTIVITY = "reflectivity"  # a spacecraft's Cr: no measurement term, an STM column


class MeasurementTerm(NamedTuple):
    """One observable a parameter enters, with the partial ``constant + per_s t`` (t in s)."""

    observable: int
    constant: float
    per_s: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Parameter:
    """A constant parameter of the measurement model.

    Attributes
    ----------
    name : str
        e.g. ``"LUMIO-LPF.range.bias"``, ``"LUMIO-LPF.clock_drift"``.
    kind : ParameterKind
    unit : str
        Its unit, the unit of every value and sigma below (``m`` or ``m/s``).
    a_priori_sigma : float
        The filter's a-priori 1-sigma (and the spread of a per-run draw).
    true_value : float
        The true value, in every run (plus ``a_priori_sigma`` times a standard normal when
        ``drawn_per_run``).
    role : ParameterRole
    terms : tuple[MeasurementTerm, ...]
        The observables it enters and its partials there.
    drawn_per_run : bool
        True: each run draws its true value from ``N(true_value, a_priori_sigma^2)``.
    spacecraft : int
        A dynamic parameter's spacecraft (index in the scenario; -1 for a measurement
        parameter).
    a_priori_value : float
        The filter's a-priori value (0 for a bias or clock; a Cr's: the filter model's Cr).
    """

    name: str
    kind: ParameterKind
    unit: str
    a_priori_sigma: float
    true_value: float
    role: ParameterRole
    terms: tuple[MeasurementTerm, ...]
    drawn_per_run: bool = False
    spacecraft: int = -1
    a_priori_value: float = 0.0


def parameter_partials(parameters: tuple[Parameter, ...], m: int, t_s: np.ndarray) -> np.ndarray:
    """Return ``(K, m, p)``: each parameter's partial of each of ``m`` observables at epochs
    ``t_s`` ``(K,)`` (s since the a-priori epoch); units of the observable per unit of the
    parameter (1, or s for a clock drift on a range)."""
    out = np.zeros((t_s.size, m, len(parameters)))
    for p, par in enumerate(parameters):
        for j, c0, c1 in par.terms:
            out[:, j, p] = c0 + c1 * t_s
    return out


def term_tables(
    parameters: tuple[Parameter, ...], m: int, first_index: int
) -> tuple[np.ndarray, np.ndarray]:
    """Return the filter kernel's ``(m, E)`` indices and ``(m, E, 2)`` coefficients of
    ``parameters`` over ``m`` observables, numbered from ``first_index`` (-1 and 0: no term;
    :func:`parameter_terms`)."""
    slots = [[] for _ in range(m)]
    for p, par in enumerate(parameters):
        for j, c0, c1 in par.terms:
            slots[j].append((first_index + p, c0, c1))
    width = max(1, max((len(row) for row in slots), default=0))
    idx = np.full((m, width), -1, dtype=np.int64)
    coef = np.zeros((m, width, 2))
    for j, row in enumerate(slots):
        for e, (i, c0, c1) in enumerate(row):
            idx[j, e] = i
            coef[j, e] = (c0, c1)
    return idx, coef


def parameter_terms(
    index: np.ndarray, coef: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Return the kernel's ``(m, E)`` parameter indices and ``(m, E, 2)`` coefficients.

    ``index`` is ``(m,)`` (one parameter per observable, -1: none) or ``(m, E)``; ``coef``
    ``(m, E, 2)`` gives each term's partial ``coef[..., 0] + coef[..., 1] (t - t_0)`` (t in s;
    None: constant partials of 1, additive biases).

    Raises
    ------
    InputError
        When ``index`` is not 1-D or 2-D, or ``coef`` does not match it.
    """
    idx = np.asarray(index, dtype=np.int64)
    if idx.ndim == 1:
        idx = idx[:, None]
    if idx.ndim != 2:
        raise InputError(
            f"parameter indices of shape {idx.shape}, expected (m,) or (m, E): one row per "
            "observable"
        )
    if coef is None:
        coef = np.zeros((*idx.shape, 2))
        coef[..., 0] = 1.0
    coef = np.asarray(coef, dtype=float)
    if coef.shape != (*idx.shape, 2):
        raise InputError(
            f"parameter coefficients of shape {coef.shape}, expected {(*idx.shape, 2)}"
        )
    return np.ascontiguousarray(idx), np.ascontiguousarray(coef)
