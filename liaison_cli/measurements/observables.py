"""What a crosslink measures, from the scenario file to the numba kernel: the one
:class:`Observable` enum, the :class:`ObservableSpec` of one observable of one link (its ends
and model) with the kernel code derived from it, and :func:`predict`, the batched Python face
of measurements/kernels.py.

Link ends are named by role everywhere (docs/design/measurements.md): the *initiator* transmits
the uplink and receives the downlink, so the two-way measurement is formed there; the
*transponder* turns the uplink around as the downlink.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from liaison_cli.errors import InputError
from liaison_cli.measurements import kernels


class Observable(enum.Enum):
    """What a two-way crosslink measures; the values are the scenario file's spellings."""

    RANGE = "range"
    RANGE_RATE = "range_rate"

    @property
    def unit(self) -> str:
        """The observable's SI unit: ``"m"`` or ``"m/s"``."""
        return "m" if self is Observable.RANGE else "m/s"

    @property
    def code(self) -> int:
        """The instantaneous model's kernel code (measurements.kernels ``RANGE`` or
        ``RANGE_RATE``); :attr:`ObservableSpec.code` adds the light-time correction."""
        return kernels.RANGE if self is Observable.RANGE else kernels.RANGE_RATE


@dataclass(frozen=True, slots=True, kw_only=True)
class ObservableSpec:
    """One observable of one link: the spacecraft indices of its ends and its model.

    Attributes
    ----------
    initiator, transponder : int
        Indices of the link's ends in the trajectory array (the initiator forms the two-way
        measurement).
    observable : Observable
    light_time : bool
        Range only: the light-time corrected two-way range (kernels.light_time_range).

    Raises
    ------
    InputError
        For a light-time range-rate (not modelled) or one spacecraft at both ends.
    """

    initiator: int
    transponder: int
    observable: Observable
    light_time: bool = False

    def __post_init__(self) -> None:
        if self.light_time and self.observable is not Observable.RANGE:
            raise InputError(
                f"light_time applies to range only; got it for {self.observable.value}"
            )
        if self.initiator == self.transponder:
            raise InputError(
                f"a crosslink needs two ends; got spacecraft {self.initiator} as both the "
                "initiator and the transponder"
            )

    @property
    def code(self) -> int:
        """The kernel code of this observable's model (measurements.kernels)."""
        return kernels.RANGE_LIGHT_TIME if self.light_time else self.observable.code


@dataclass(frozen=True, slots=True)
class Prediction:
    """A predicted observable with its partials.

    Attributes
    ----------
    value : np.ndarray
        ``(...)`` range (m) or range-rate (m/s).
    partials_initiator, partials_transponder : np.ndarray
        ``(..., 6)`` derivative of ``value`` with respect to the initiator's / transponder's
        state (per m and per m/s).
    """

    value: np.ndarray
    partials_initiator: np.ndarray
    partials_transponder: np.ndarray


def predict(
    spec: ObservableSpec, states_si: np.ndarray, *, frame_rate_rad_s: float = 0.0
) -> Prediction:
    """Return ``spec``'s observable and partials along trajectories, by the numba kernel.

    Parameters
    ----------
    spec
        The observable, its ends (indices into ``states_si``'s first axis) and model.
    states_si
        ``(n_spacecraft, ..., 6)`` states at the (reception) epochs, m and m/s, in a frame
        turning at ``frame_rate_rad_s`` about +z.
    frame_rate_rad_s
        Rotation rate of the states' frame, rad/s (light-time range only; the Earth-Moon
        rotating frame turns at ``1 / time_unit_s``, an inertial frame at 0).

    Returns
    -------
    Prediction
        ``value`` ``(...)``, partials ``(..., 6)``.
    """
    x = np.asarray(states_si, dtype=float)
    return predict_between(
        spec.code, x[spec.initiator], x[spec.transponder], frame_rate_rad_s=frame_rate_rad_s
    )


def predict_between(
    code: int,
    states_initiator: np.ndarray,
    states_transponder: np.ndarray,
    *,
    frame_rate_rad_s: float = 0.0,
) -> Prediction:
    """Return the observable of kernel ``code`` between two ends' states ``(..., 6)`` (m, m/s),
    any matching leading axes, and its partials (:class:`Prediction`)."""
    xi = np.asarray(states_initiator, dtype=float)
    xt = np.asarray(states_transponder, dtype=float)
    if xi.shape != xt.shape or xi.shape[-1:] != (6,):
        raise InputError(
            f"expected two arrays of states of one shape (..., 6); got {xi.shape} and {xt.shape}"
        )
    lead = xi.shape[:-1]
    flat_i = np.ascontiguousarray(xi.reshape(-1, 6))
    flat_t = np.ascontiguousarray(xt.reshape(-1, 6))
    values = np.empty(flat_i.shape[0])
    partials = np.empty((flat_i.shape[0], 12))
    kernels.observe_batch(int(code), flat_i, flat_t, float(frame_rate_rad_s), values, partials)
    return Prediction(
        value=values.reshape(lead),
        partials_initiator=partials[:, :6].reshape(lead + (6,)),
        partials_transponder=partials[:, 6:].reshape(lead + (6,)),
    )


def distance_m(states_initiator: np.ndarray, states_transponder: np.ndarray) -> np.ndarray:
    """Return the inter-satellite distance ``(...)`` (m) between states ``(..., 6)`` (m, m/s):
    the instantaneous range of the kernel."""
    return predict_between(kernels.RANGE, states_initiator, states_transponder).value
