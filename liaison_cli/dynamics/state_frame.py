"""The one mapping between the dynamics' frame and EME2000, the frame of every CCSDS message
liaison reads or writes (OEM, OPM): `liaison export`, `propagate`, `halo` write with it,
`liaison estimate` (TDM records' a priori from OPMs, the estimate's OEM) and OEM truths
(`trajectory: {oem, object}`) read with it. docs/design/ccsds.md, "Export", and
docs/design/estimation-import.md.

- CRTBP (``Frame.EM_ROTATING``: barycentric, rotating, m and m/s): scaled to CRTBP units and
  mapped at each sample's own time through the instantaneous Earth-Moon frame of the
  ephemeris' Moon, then the frame bias: ``dynamics.ephemeris.crtbp_to_eme2000`` and its
  inverse ``eme2000_to_crtbp``. Needs the scenario's calendar epoch.
- Ephemeris model (``Frame.EARTH_CENTRED_INERTIAL``: geocentric, ICRF axes, i.e. GCRF, SI):
  only the IERS frame bias ``B`` (``frames.icrf_to_eme2000`` / ``eme2000_to_icrf``), a
  constant rotation: the Jacobians are ``block-diag(B, B)`` and ``block-diag(B^T, B^T)``,
  exactly.
- Covariances: ``J P J^T``. For the CRTBP ``J`` is the full 6x6 Jacobian of the mapping at each
  epoch by central differences of the mapping itself: it is affine in the state at a fixed
  epoch (r = d C (rho + mu e_x), v = (d'/d) r + omega x r + (d/T) C rho'), so the differences
  are exact up to rounding whatever the step (tests/cli/test_export.py checks
  ``J (x1 - x2) = f(x1) - f(x2)`` for random states).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from liaison_cli import frames
from liaison_cli.dynamics.ephemeris import (
    CRTBP_TO_EME2000_METHOD,
    crtbp_to_eme2000,
    eme2000_to_crtbp,
)
from liaison_cli.errors import InputError
from liaison_cli.frames import Frame
from liaison_cli.time import Epoch

#: Step of the central differences of the (affine) CRTBP mapping, CRTBP units (exact: see
#: the module docstring; a large step keeps the rounding small).
_JACOBIAN_STEP_ND = 1e-3
#: What the ephemeris model's states are, said in the OEM.
FRAME_BIAS_METHOD = (
    "ephemeris-model states (Earth-centred, ICRF axes: GCRF) rotated to EME2000 by the IERS "
    "2003 frame bias (ERFA bp00)"
)
#: What to add to a scenario without a calendar epoch.
_ADD_EPOCH = (
    "add 'epoch_utc: 2024-04-18T21:00:00' (the paper's epoch, or your own) at the top level of "
    "the scenario"
)


class FrameMappingError(InputError):
    """States that cannot be mapped to or from EME2000: no calendar epoch, or a frame without
    a mapping."""


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class StateFrame:
    """How the states of a file, a propagation or a filter map to and from EME2000.

    Attributes
    ----------
    frame : Frame
        Frame of the states: ``EM_ROTATING`` (CRTBP, SI: m, m/s, barycentric) or
        ``EARTH_CENTRED_INERTIAL`` (ephemeris model, ICRF axes).
    epoch : Epoch
        ``t = 0``.
    mass_ratio, length_unit_m, time_unit_s : float | None
        The CRTBP's, for a rotating frame.
    ephemeris : str
        Ephemeris of the Earth-Moon frame (the Moon's state at each epoch; rotating frame).
    """

    frame: Frame
    epoch: Epoch
    mass_ratio: float | None = None
    length_unit_m: float | None = None
    time_unit_s: float | None = None
    ephemeris: str = "de405"

    @classmethod
    def of(
        cls,
        frame: Frame,
        epoch: Epoch | None,
        system: dict,
        *,
        where: str,
        ephemeris: str = "de405",
    ) -> StateFrame:
        """Return the mapping of states in ``frame`` at ``epoch`` (``system``: the resolved
        parameters' ``system`` record, or the same keys: ``mass_ratio``, ``length_unit_m``,
        ``time_unit_s``); ``where`` names the file or scenario in errors.

        Raises
        ------
        FrameMappingError
            Without an epoch (the rotating frame has no orientation in space without a date),
            or for a frame with no EME2000 mapping.
        """
        if epoch is None:
            raise FrameMappingError(
                f"{where}: the scenario has no epoch, so its {frame.value} frame has no "
                "orientation in space and its states cannot be mapped to or from EME2000 (the "
                f"frame of CCSDS OEM and OPM); {_ADD_EPOCH}"
            )
        if frame is Frame.EM_ROTATING:
            return cls(
                frame=frame,
                epoch=epoch,
                mass_ratio=float(system["mass_ratio"]),
                length_unit_m=float(system["length_unit_m"]),
                time_unit_s=float(system["time_unit_s"]),
                ephemeris=ephemeris,
            )
        if frame is Frame.EARTH_CENTRED_INERTIAL:
            return cls(frame=frame, epoch=epoch, ephemeris=ephemeris)
        raise FrameMappingError(
            f"{where}: states in the {frame.value} frame have no EME2000 mapping; expected "
            "em_rotating (CRTBP) or earth_centred_inertial (ephemeris model)"
        )

    @classmethod
    def of_dynamics(cls, dynamics, epoch: Epoch | None, *, where: str) -> StateFrame:
        """The mapping of the states of ``dynamics`` (a ``Dynamics``: its ``frame``, and for the
        CRTBP its ``mass_ratio`` and ``units``) at ``epoch``; errors as :meth:`of`."""
        system = {}
        if dynamics.frame is Frame.EM_ROTATING:
            system = {
                "mass_ratio": dynamics.mass_ratio,
                "length_unit_m": dynamics.units.length_m,
                "time_unit_s": dynamics.units.time_s,
            }
        return cls.of(dynamics.frame, epoch, system, where=where)

    @property
    def method(self) -> str:
        """The words of the mapping, for the OEM's COMMENT lines."""
        if self.frame is Frame.EARTH_CENTRED_INERTIAL:
            return FRAME_BIAS_METHOD
        return CRTBP_TO_EME2000_METHOD.format(
            ephemeris=self.ephemeris.upper(), time_unit_s=self.time_unit_s
        )

    def _scale(self) -> np.ndarray:
        L, T = self.length_unit_m, self.time_unit_s
        return np.array([L, L, L, L / T, L / T, L / T])

    def _crtbp_keywords(self) -> dict:
        return {
            "epoch_tdb_jd": self.epoch.tdb_jd,
            "mass_ratio": self.mass_ratio,
            "time_unit_s": self.time_unit_s,
            "ephemeris": self.ephemeris,
        }

    def to_eme2000(self, states_si: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """Return ``(n, 6)`` geocentric EME2000 states (m, m/s) of ``(n, 6)`` states in this
        frame (SI) at ``t_s`` ``(n,)`` s past the epoch (TDB)."""
        states_si = np.asarray(states_si, dtype=float)
        if self.frame is Frame.EARTH_CENTRED_INERTIAL:
            return frames.icrf_to_eme2000(states_si)
        return crtbp_to_eme2000(
            states_si / self._scale(), np.asarray(t_s, dtype=float), **self._crtbp_keywords()
        )

    def from_eme2000(self, states_m: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`to_eme2000`: ``(n, 6)`` states in this frame (SI) of
        ``(n, 6)`` geocentric EME2000 states (m, m/s) at ``t_s`` ``(n,)``."""
        states_m = np.asarray(states_m, dtype=float)
        if self.frame is Frame.EARTH_CENTRED_INERTIAL:
            return frames.eme2000_to_icrf(states_m)
        nd = eme2000_to_crtbp(states_m, np.asarray(t_s, dtype=float), **self._crtbp_keywords())
        return nd * self._scale()

    def jacobian(
        self, states_si: np.ndarray, t_s: np.ndarray, *, inverse: bool = False
    ) -> np.ndarray:
        """Return ``(n, 6, 6)`` d(EME2000 state, SI) / d(state in this frame, SI) at each of
        the ``(n, 6)`` states and ``(n,)`` epochs; ``inverse``: d(state in this frame) /
        d(EME2000 state) at ``(n, 6)`` EME2000 states. The frame bias' exact matrix, or
        central differences of the CRTBP mapping (exact for this affine map, module
        docstring)."""
        states_si = np.atleast_2d(np.asarray(states_si, dtype=float))
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        n = states_si.shape[0]
        if self.frame is Frame.EARTH_CENTRED_INERTIAL:
            B = frames.ICRF_TO_EME2000.T if inverse else frames.ICRF_TO_EME2000
            return np.broadcast_to(np.kron(np.eye(2), B), (n, 6, 6)).copy()
        f = self.from_eme2000 if inverse else self.to_eme2000
        step = _JACOBIAN_STEP_ND * self._scale()  # in the rotating frame (m, m/s)
        if inverse:  # the same size in EME2000: rotations keep lengths, the frame's turn
            step = np.array([step[0]] * 3 + [step[3]] * 3)  # is small beside L / T
        offsets = np.eye(6) * step  # (6, 6): row i perturbs component i
        plus = states_si[:, None, :] + offsets  # (n, 6, 6)
        minus = states_si[:, None, :] - offsets
        both = np.concatenate([plus, minus], axis=1).reshape(-1, 6)  # (n * 12, 6)
        mapped = f(both, np.repeat(t_s, 12)).reshape(n, 12, 6)
        columns = (mapped[:, :6] - mapped[:, 6:]) / (2.0 * step)[None, :, None]  # (n, i, 6)
        return np.swapaxes(columns, 1, 2)  # (n, 6 out, 6 in)

    def covariance_to_eme2000(
        self, covariances_si: np.ndarray, states_si: np.ndarray, t_s: np.ndarray
    ) -> np.ndarray:
        """Return ``(n, 6, 6)`` EME2000 covariances (m^2, m^2/s, m^2/s^2) of ``(n, 6, 6)``
        covariances of ``(n, 6)`` states in this frame at ``t_s``: ``J P J^T``."""
        return _congruence(self.jacobian(states_si, t_s), covariances_si)

    def covariance_from_eme2000(
        self, covariances_m: np.ndarray, states_m: np.ndarray, t_s: np.ndarray
    ) -> np.ndarray:
        """The inverse of :meth:`covariance_to_eme2000`: ``(n, 6, 6)`` covariances in this
        frame of ``(n, 6, 6)`` EME2000 covariances of the ``(n, 6)`` EME2000 states."""
        return _congruence(self.jacobian(states_m, t_s, inverse=True), covariances_m)


def _congruence(J: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``J P J^T``, symmetrised, for ``(n, 6, 6)`` stacks."""
    out = J @ np.asarray(P, dtype=float) @ np.swapaxes(J, 1, 2)
    return 0.5 * (out + np.swapaxes(out, 1, 2))


__all__ = ["FRAME_BIAS_METHOD", "FrameMappingError", "StateFrame"]
