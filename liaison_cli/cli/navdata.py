"""States of a campaign or a propagation as CCSDS messages: epochs, message text and the
interpolation check, shared by `liaison export`, `liaison propagate` and `liaison halo`.

The CCSDS room (liaison_cli/ccsds/) is pure text and may not import the dynamics, so the
numeric glue between a results file (or a propagation) and its messages lives here, beside
the commands that use it.  docs/design/ccsds.md, "Export".

- Epochs: every message epoch is made by ERFA from the two-part TDB Julian date of the
  scenario epoch plus the sample's seconds (TDB), so a UTC message has the right UTC label
  of each sample (TDB - UTC is not constant: leap seconds and the 1.7 ms periodic TDB - TT).
- States and covariances: :class:`~liaison_cli.dynamics.state_frame.StateFrame`, the one
  mapping between the dynamics' frame and EME2000 (CRTBP: ``crtbp_to_eme2000`` at each
  sample's epoch; ephemeris model: the IERS frame bias), which `liaison estimate` and OEM
  truths use too; re-exported here for the commands.
"""

from __future__ import annotations

import datetime as _datetime
import warnings
from collections.abc import Sequence
from pathlib import Path

import erfa
import numpy as np

from liaison_cli import __version__
from liaison_cli.ccsds import write_oem
from liaison_cli.ccsds.epochs import Epochs
from liaison_cli.ccsds.export import oem_from_states
from liaison_cli.ccsds.kvn import Header
from liaison_cli.dynamics.state_frame import FrameMappingError, StateFrame
from liaison_cli.errors import InputError
from liaison_cli.results.atomic import atomic_output
from liaison_cli.time import Epoch

#: Fractional digits of every exported epoch: 1 ns (0.5 ns rounding moves LPF by < 1.5 um).
EPOCH_DECIMALS = 9
#: The ORIGINATOR of liaison's messages.
ORIGINATOR = "LIAISON"
#: Time systems an export may be written in.
TIME_SYSTEMS = ("TDB", "UTC")


class ExportError(InputError):
    """A results file or scenario that cannot be exported (a run that is not there, data
    the message cannot carry); no epoch or an unsupported frame is a FrameMappingError."""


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
    "FrameMappingError",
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
