"""States of a campaign or a propagation as CCSDS messages: epochs, the mapping to EME2000 and
the covariance's rotation, shared by `liaison export`, `liaison propagate` and `liaison halo`.

The CCSDS room (liaison_cli/ccsds/) is pure text and may not import the dynamics, so the
numeric glue between a results file (or a propagation) and its messages lives here, beside
the commands that use it.  docs/design/ccsds.md, "Export".

- Epochs: every message epoch is made by ERFA from the two-part TDB Julian date of the
  scenario epoch plus the sample's seconds (TDB), so a UTC message has the right UTC label
  of each sample (TDB - UTC is not constant: leap seconds and the 1.7 ms periodic TDB - TT).
- States: a CRTBP rotating state (m, m/s in the results file, SI) is scaled to CRTBP units
  and mapped at its own epoch by ``dynamics.ephemeris.crtbp_to_eme2000`` (the one mapping,
  docs/design/frames.md, last section); an Earth-centred inertial state of the ephemeris
  model (ICRF axes: GCRF) only gets the IERS frame bias (``frames.icrf_to_eme2000``).
- Covariances: ``P_eme = J P J^T`` with ``J`` the full 6x6 Jacobian of that mapping at each
  epoch, by central differences of the mapping itself.  The mapping is affine in the state
  at a fixed epoch (r = d C (rho + mu e_x), v = (d'/d) r + omega x r + (d/T) C rho'), so the
  differences are exact up to rounding whatever the step; the test checks
  ``J (x1 - x2) = f(x1) - f(x2)`` for random states (tests/cli/test_export.py).
"""

from __future__ import annotations

import dataclasses
import datetime as _datetime
import warnings
from collections.abc import Sequence
from pathlib import Path

import erfa
import numpy as np

from liaison_cli import __version__, frames
from liaison_cli.ccsds import write_oem
from liaison_cli.ccsds.epochs import Epochs
from liaison_cli.ccsds.export import oem_from_states
from liaison_cli.ccsds.kvn import Header
from liaison_cli.dynamics.ephemeris import CRTBP_TO_EME2000_METHOD, crtbp_to_eme2000
from liaison_cli.errors import InputError
from liaison_cli.frames import Frame
from liaison_cli.results.atomic import atomic_output
from liaison_cli.time import Epoch

#: Fractional digits of every exported epoch: 1 ns (0.5 ns rounding moves LPF by < 1.5 um).
EPOCH_DECIMALS = 9
#: The ORIGINATOR of liaison's messages.
ORIGINATOR = "LIAISON"
#: Time systems an export may be written in.
TIME_SYSTEMS = ("TDB", "UTC")
#: Step of the central differences of the (affine) mapping, CRTBP units (exact: see module).
_JACOBIAN_STEP_ND = 1e-3
#: What the ephemeris model's states are, said in the OEM.
FRAME_BIAS_METHOD = (
    "ephemeris-model states (Earth-centred, ICRF axes: GCRF) rotated to EME2000 by the IERS "
    "2003 frame bias (ERFA bp00)"
)


class ExportError(InputError):
    """A results file or scenario that cannot be exported (no epoch, an unsupported frame)."""


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class StateFrame:
    """How the states of a file or a propagation map to EME2000.

    Attributes
    ----------
    frame : Frame
        Frame of the stored states: ``EM_ROTATING`` (CRTBP, SI: m, m/s, barycentric) or
        ``EARTH_CENTRED_INERTIAL`` (ephemeris model, ICRF axes).
    epoch : Epoch
        ``t = 0``.
    mass_ratio, length_unit_m, time_unit_s : float | None
        The CRTBP's, for a rotating frame.
    ephemeris : str
        Ephemeris of the Earth-Moon frame (the Moon's state at each epoch).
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
        parameters' ``system`` record); ``where`` names the file in errors.

        Raises
        ------
        ExportError
            Without an epoch (the rotating frame has no orientation in space without a date),
            or for a frame with no EME2000 mapping.
        """
        if epoch is None:
            raise ExportError(
                f"{where}: the scenario has no epoch, so its CRTBP rotating frame has no "
                "orientation in space and cannot be written in EME2000; add "
                "'epoch_utc: 2024-04-18T21:00:00' (the paper's epoch, or your own) at the top "
                "level of the scenario and run it again"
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
        raise ExportError(
            f"{where}: states in the {frame.value} frame have no EME2000 mapping; expected "
            "em_rotating (CRTBP) or earth_centred_inertial (ephemeris model)"
        )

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

    def to_eme2000(self, states_si: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """Return ``(n, 6)`` geocentric EME2000 states (m, m/s) of ``(n, 6)`` states in this
        frame (SI) at ``t_s`` ``(n,)`` s past the epoch (TDB)."""
        states_si = np.asarray(states_si, dtype=float)
        if self.frame is Frame.EARTH_CENTRED_INERTIAL:
            return frames.icrf_to_eme2000(states_si)
        return crtbp_to_eme2000(
            states_si / self._scale(),
            np.asarray(t_s, dtype=float),
            epoch_tdb_jd=self.epoch.tdb_jd,
            mass_ratio=self.mass_ratio,
            time_unit_s=self.time_unit_s,
            ephemeris=self.ephemeris,
        )

    def jacobian(self, states_si: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """Return ``(n, 6, 6)`` d(EME2000 state, SI) / d(state in this frame, SI) at each of
        the ``(n, 6)`` states and ``(n,)`` epochs: central differences of :meth:`to_eme2000`
        (exact for this affine map, module docstring)."""
        states_si = np.atleast_2d(np.asarray(states_si, dtype=float))
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        n = states_si.shape[0]
        if self.frame is Frame.EARTH_CENTRED_INERTIAL:
            step = np.array([1e3] * 3 + [1.0] * 3)  # m, m/s: a linear map, any step
        else:
            step = _JACOBIAN_STEP_ND * self._scale()
        offsets = np.eye(6) * step  # (6, 6): row i perturbs component i
        plus = states_si[:, None, :] + offsets  # (n, 6, 6)
        minus = states_si[:, None, :] - offsets
        both = np.concatenate([plus, minus], axis=1).reshape(-1, 6)  # (n * 12, 6)
        mapped = self.to_eme2000(both, np.repeat(t_s, 12)).reshape(n, 12, 6)
        columns = (mapped[:, :6] - mapped[:, 6:]) / (2.0 * step)[None, :, None]  # (n, i, 6)
        return np.swapaxes(columns, 1, 2)  # (n, 6 out, 6 in)

    def covariance_to_eme2000(
        self, covariances_si: np.ndarray, states_si: np.ndarray, t_s: np.ndarray
    ) -> np.ndarray:
        """Return ``(n, 6, 6)`` EME2000 covariances (m^2, m^2/s, m^2/s^2) of ``(n, 6, 6)``
        covariances of ``(n, 6)`` states in this frame at ``t_s``: ``J P J^T``."""
        J = self.jacobian(states_si, t_s)
        P = J @ np.asarray(covariances_si, dtype=float) @ np.swapaxes(J, 1, 2)
        return 0.5 * (P + np.swapaxes(P, 1, 2))


def sample_times(duration_s: float, step_s: float) -> np.ndarray:
    """``(T,)`` 0, step, 2 step, ... and ``duration_s`` itself (the last step shorter)."""
    n = int(np.floor(duration_s / step_s + 1e-9))
    t = step_s * np.arange(n + 1, dtype=float)
    return t if duration_s - t[-1] <= 1e-9 * duration_s else np.append(t, duration_s)


def message_epochs(
    epoch: Epoch, t_s: np.ndarray, time_system: str, *, decimals: int = EPOCH_DECIMALS
) -> Epochs:
    """Return the calendar epochs ``(n,)`` in ``time_system`` (TDB or UTC) of ``t_s`` TDB
    seconds past ``epoch``: ERFA from the two-part Julian date, per sample."""
    if time_system not in TIME_SYSTEMS:
        raise ExportError(
            f"time system: expected one of {', '.join(TIME_SYSTEMS)}, got {time_system!r}"
        )
    t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
    days = np.floor(t_s / 86400.0)
    jd1 = epoch.tdb_jd1 + days
    jd2 = epoch.tdb_jd2 + (t_s - 86400.0 * days) / 86400.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", erfa.ErfaWarning)  # "dubious year" past the leap table
        if time_system == "TDB":
            d1, d2 = jd1, jd2
        else:
            tt1, tt2 = erfa.tdbtt(jd1, jd2, erfa.dtdb(jd1, jd2, 0.0, 0.0, 0.0, 0.0))
            tai1, tai2 = erfa.tttai(tt1, tt2)
            d1, d2 = erfa.taiutc(tai1, tai2)
        year, month, day, hms = erfa.d2dtf(time_system, decimals, d1, d2)
    ihmsf = np.stack([hms["h"], hms["m"], hms["s"], hms["f"]], axis=-1)
    return Epochs.from_calendar(time_system, year, month, day, ihmsf, decimals=decimals)


def header(comments: Sequence[str] = ()) -> Header:
    """A message header: created now (UTC), by liaison (its version in a COMMENT)."""
    return Header(
        creation_date=Epochs.from_datetime(_datetime.datetime.now(_datetime.UTC)),
        originator=ORIGINATOR,
        comments=(f"written by liaison {__version__}", *comments),
    )


__all__ = [
    "EPOCH_DECIMALS",
    "TIME_SYSTEMS",
    "ExportError",
    "StateFrame",
    "header",
    "interpolation_error_m",
    "interpolation_warnings",
    "message_epochs",
    "sample_times",
    "split_comment",
    "trajectory_oem",
    "write_message",
]


def trajectory_oem(
    frame: StateFrame,
    t_s: np.ndarray,
    names: Sequence[str],
    states_eme2000_si: np.ndarray,
    *,
    time_system: str,
    comments: Sequence[str] = (),
) -> str:
    """Return the OEM 2.0 text of ``(n, T, 6)`` geocentric EME2000 states (m, m/s) at ``t_s``
    ``(T,)`` s past ``frame.epoch`` (TDB): a segment per spacecraft, the mapping's words in
    COMMENT lines after ``comments``."""
    epochs = message_epochs(frame.epoch, t_s, time_system)
    oem = oem_from_states(
        header=header(),
        epoch=epochs[0],
        t_s=np.asarray(t_s, dtype=float),
        names=tuple(names),
        states_si=states_eme2000_si,
        center_name="EARTH",
        ref_frame="EME2000",
        comments=(*comments, f"t = 0 at {frame.epoch}", *split_comment(frame.method)),
        sample_epochs=epochs,
    )
    return write_oem(oem)


def interpolation_error_m(t_s: np.ndarray, positions_m: np.ndarray, degree: int = 7) -> float:
    """Return an estimate of the largest position error (m) of Lagrange interpolation of
    ``degree`` between the samples ``(T, 3)`` at ``t_s`` ``(T,)``, as an OEM reader would
    interpolate them: each sample predicted from the ``degree + 1`` nearest others (leave one
    out). The gap around the left-out sample is twice the step, so this overstates the error
    between samples (by ~2**(degree + 1) for smooth motion) but flags a step too coarse for
    the motion (LPF's perilune: 125 km at 30 min, 1 km at 10 min, 3 cm at 2 min; measured
    against a 10 s propagation, docs/design/ccsds.md)."""
    t = np.asarray(t_s, dtype=float)
    x = np.asarray(positions_m, dtype=float)
    n, m = t.shape[0], degree + 1
    if n < m + 1:
        return float("nan")
    others = np.empty((n, m), dtype=np.int64)  # the m samples nearest each one, itself left out
    for j in range(n):  # n small (thousands), m = 8: the index bookkeeping is cheap
        lo = min(max(j - m // 2, 0), n - m - 1)
        window = np.arange(lo, lo + m + 1)
        others[j] = window[window != j]
    tk = t[others]  # (n, m)
    diff = t[:, None] - tk  # (n, m)
    denom = tk[:, :, None] - tk[:, None, :]  # (n, m, m)
    eye = np.eye(m, dtype=bool)
    num = np.where(eye[None], 1.0, diff[:, None, :] * np.ones((1, m, 1)))
    weights = np.prod(num / np.where(eye[None], 1.0, denom), axis=2)  # (n, m) Lagrange basis
    predicted = np.einsum("nm,nmk->nk", weights, x[others])
    return float(np.max(np.linalg.norm(predicted - x, axis=1)))


#: Leave-one-out misses above this flag a step too coarse for OEM interpolation (it overstates
#: the error between samples ~25-100x: 100 m here is ~1-4 m there for LPF).
INTERPOLATION_CHECK_M = 100.0


def interpolation_warnings(
    t_s: np.ndarray, names: Sequence[str], states_si: np.ndarray, what: str
) -> list[str]:
    """Warnings for the spacecraft whose ``(n, T, 6)`` samples are too sparse for a reader's
    Lagrange-7 interpolation (:func:`interpolation_error_m` above INTERPOLATION_CHECK_M);
    ``what`` says how to sample finer."""
    out = []
    for k, name in enumerate(names):
        miss = interpolation_error_m(t_s, states_si[k, :, :3])
        if miss > INTERPOLATION_CHECK_M:
            out.append(
                f"{name}: its OEM samples are too sparse to interpolate (INTERPOLATION = "
                f"LAGRANGE, degree 7) to better than metres between them: each sample predicted "
                f"from its 8 neighbours misses by up to {miss / 1e3:.3g} km; {what}"
            )
    return out


def split_comment(text: str, width: int = 90) -> list[str]:
    """A long sentence as COMMENT lines of at most ``width`` characters."""
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    return [*lines, line] if line else lines


def write_message(path, text: str) -> None:
    """Write a message's text to ``path`` atomically (results/atomic.py): the whole file or,
    on any failure, none (and a previous file left as it was)."""
    with atomic_output(path) as temporary:
        Path(temporary).write_text(text, encoding="utf-8", newline="\n")
