"""State noise compensation (SNC) of one spacecraft: the numpy form and the filter kernel's
numba form side by side, one :class:`ProcessNoiseForm` for both (docs/design/filters.md).

Each form is the covariance over an interval ``dt`` (s) of a white acceleration acting on the
three axes independently: per axis the 2x2 block ``[[qpp, qpv], [qpv, qvv]]`` (position m^2,
cross m^2/s, velocity m^2/s^2), the same on every axis. The numpy form
(:func:`process_noise_covariance`) serves the Cramér-Rao bound and the tests; the numba form
(:func:`process_noise_terms`, :func:`add_process_noise`) the filter kernel, which adds the three
distinct terms to the diagonal blocks of P without building the 6x6 matrix.

The two numba functions are inline="always" (numba inlines them into the filter kernel: a call
would bind each array argument with an atomic reference count; docs/design/numba.md, "Reference
counts").
"""

from __future__ import annotations

import enum

import numba
import numpy as np


class ProcessNoiseForm(enum.Enum):
    """State noise compensation per spacecraft (docs/design/filters.md).

    ``paper``: the paper's Q_m (Hill 2008): ``[[dt^4/3, dt^3/2], [dt^3/2, dt^2]] sigma^2`` with
    ``sigma`` in m/s^2. ``continuous``: white acceleration of spectral density ``q`` (m^2/s^3):
    ``[[dt^3/3, dt^2/2], [dt^2/2, dt]] q``; the paper's form is ``dt`` times this with
    ``q = sigma^2``. The value strings are the scenario's ``filter.process_noise.form``.
    """

    PAPER = "paper"
    CONTINUOUS = "continuous"

    @property
    def kernel_code(self) -> int:
        """The form's int code in the numba kernels (``Q_FORM_*``)."""
        return _KERNEL_CODES[self]

    @property
    def value_unit(self) -> str:
        """The unit of the form's value: ``sigma`` (m/s^2) or ``q`` (m^2/s^3)."""
        return "m/s^2" if self is ProcessNoiseForm.PAPER else "m^2/s^3"


_KERNEL_CODES = {form: code for code, form in enumerate(ProcessNoiseForm)}
#: The kernels' int codes of the forms (numba compiles them in as constants).
Q_FORM_PAPER = ProcessNoiseForm.PAPER.kernel_code
Q_FORM_CONTINUOUS = ProcessNoiseForm.CONTINUOUS.kernel_code


def process_noise_covariance(form: ProcessNoiseForm, value: float, dt_s: float) -> np.ndarray:
    """Return one spacecraft's state noise compensation ``(6, 6)`` over ``dt_s`` (s), SI.

    ``value`` is ``sigma`` (m/s^2) for ``PAPER`` and ``q`` (m^2/s^3) for ``CONTINUOUS``
    (:class:`ProcessNoiseForm` gives both forms). Rows and columns: x, y, z (m), vx, vy, vz
    (m/s).
    """
    if form is ProcessNoiseForm.PAPER:
        qpp, qpv, qvv = dt_s**4 / 3.0, dt_s**3 / 2.0, dt_s**2
        scale = value**2
    else:
        qpp, qpv, qvv = dt_s**3 / 3.0, dt_s**2 / 2.0, dt_s
        scale = value
    return scale * np.kron(np.array([[qpp, qpv], [qpv, qvv]]), np.eye(3))


@numba.njit(cache=True, inline="always")
def process_noise_terms(Qs, q_value, q_form, dt):
    """Write the state noise compensation of every spacecraft over ``dt`` (s) into ``Qs``.

    Parameters
    ----------
    Qs : np.ndarray
        ``(n_sc, 3)`` output: ``(qpp, qpv, qvv)`` per spacecraft, the position (m^2), cross
        (m^2/s) and velocity (m^2/s^2) terms of every axis.
    q_value : np.ndarray
        ``(n_sc,)`` the form's value per spacecraft: ``sigma`` (m/s^2) or ``q`` (m^2/s^3).
    q_form : int
        ``ProcessNoiseForm.kernel_code`` (``Q_FORM_PAPER`` or ``Q_FORM_CONTINUOUS``).
    dt : float
        The interval, s.
    """
    for s in range(Qs.shape[0]):
        if q_form == Q_FORM_PAPER:
            s2 = q_value[s] * q_value[s]
            Qs[s, 0], Qs[s, 1], Qs[s, 2] = dt**4 * s2 / 3.0, dt**3 * s2 / 2.0, dt**2 * s2
        else:
            Qs[s, 0], Qs[s, 1], Qs[s, 2] = (
                q_value[s] * dt**3 / 3.0,
                q_value[s] * dt**2 / 2.0,
                q_value[s] * dt,
            )


@numba.njit(cache=True, inline="always")
def add_process_noise(P, Qs):
    """Add the state noise compensation ``Qs`` ``(n_sc, 3)`` of :func:`process_noise_terms` to
    the spacecraft blocks of the covariance ``P`` ``(n, n)`` (SI; spacecraft ``s`` in rows
    ``6 s .. 6 s + 5``), in place."""
    for s in range(Qs.shape[0]):
        qpp, qpv, qvv = Qs[s, 0], Qs[s, 1], Qs[s, 2]
        if qpp == 0.0 and qpv == 0.0 and qvv == 0.0:
            continue
        o = 6 * s
        for i in range(3):
            P[o + i, o + i] += qpp
            P[o + i, o + 3 + i] += qpv
            P[o + 3 + i, o + i] += qpv
            P[o + 3 + i, o + 3 + i] += qvv
