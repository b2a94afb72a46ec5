"""Trajectories (`liaison propagate`, `liaison halo --output`) to one HDF5 file, atomically, and
back.

Layout (every dataset with ``units``, ``frame`` and, for times and states, ``epoch``,
``epoch_utc`` and ``epoch_tdb_jd`` attributes; SI throughout):

- ``time/t_s`` ``(T,)`` s past the epoch (TDB);
- ``trajectory/spacecraft`` ``(n,)`` names;
- ``trajectory/states`` ``(n, T, 6)`` m and m/s in the dynamics' frame (``frame``);
- ``trajectory/states_eme2000`` ``(n, T, 6)`` m and m/s, geocentric EME2000, when the states
  could be mapped (a calendar epoch);
- root attributes ``kind = "liaison trajectories"``, ``software_version``, ``created``,
  ``description``.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import h5py
import numpy as np

from liaison_cli.errors import ResultsFileError
from liaison_cli.results.atomic import HDF5_LOCKING, atomic_output
from liaison_cli.results.io import utc_timestamp
from liaison_cli.results.layout import StateReference

KIND = "liaison trajectories"
EME2000 = "eme2000"
_UNITS = "m,m,m,m/s,m/s,m/s"


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class StoredTrajectories:
    """A trajectory file read back.

    Attributes
    ----------
    t_s : np.ndarray
        ``(T,)`` s past the epoch (TDB).
    spacecraft : tuple of str
        ``(n,)`` names.
    states_si : np.ndarray
        ``(n, T, 6)`` m, m/s in ``frame``.
    frame : str
        The states' frame (a ``frames.Frame`` value).
    epoch_utc : str | None
        ``t = 0``, UTC ISO 8601; None without a calendar epoch.
    epoch_tdb_jd : tuple[float, float] | None
        ``t = 0`` as a two-part TDB Julian date.
    states_eme2000_si : np.ndarray | None
        ``(n, T, 6)`` geocentric EME2000, m and m/s, when written.
    description : str
    """

    t_s: np.ndarray
    spacecraft: tuple[str, ...]
    states_si: np.ndarray
    frame: str
    epoch_utc: str | None
    epoch_tdb_jd: tuple[float, float] | None
    states_eme2000_si: np.ndarray | None
    description: str


def _reference_attrs(reference: StateReference, frame: str) -> dict:
    attrs = {"frame": frame, "epoch": reference.epoch}
    if reference.epoch_utc is not None:
        attrs["epoch_utc"] = reference.epoch_utc
        attrs["epoch_tdb_jd"] = np.asarray(reference.epoch_tdb_jd, dtype=np.float64)
    return attrs


def write_trajectories(
    path: str | os.PathLike,
    *,
    t_s: np.ndarray,
    spacecraft: tuple[str, ...],
    states_si: np.ndarray,
    reference: StateReference,
    software_version: str,
    description: str,
    states_eme2000_si: np.ndarray | None = None,
) -> None:
    """Write trajectories to ``path`` (whole or not at all: results/atomic.py).

    Parameters
    ----------
    t_s : np.ndarray
        ``(T,)`` s past the epoch (TDB).
    spacecraft : tuple of str
        ``(n,)`` names.
    states_si : np.ndarray
        ``(n, T, 6)`` m and m/s in ``reference.frame``.
    reference : StateReference
        Frame and epoch of the states.
    states_eme2000_si : np.ndarray, optional
        ``(n, T, 6)`` the same states in geocentric EME2000, m and m/s.
    """
    t_s = np.asarray(t_s, dtype=np.float64)
    states_si = np.asarray(states_si, dtype=np.float64)
    if states_si.shape != (len(spacecraft), t_s.shape[0], 6):
        raise ValueError(
            f"states_si must be ({len(spacecraft)}, {t_s.shape[0]}, 6), got {states_si.shape}"
        )
    with atomic_output(path) as temporary, h5py.File(temporary, "w", locking=HDF5_LOCKING) as f:
        f.attrs.update(
            kind=KIND,
            software_version=software_version,
            created=utc_timestamp(),
            description=description,
        )
        time = f.create_dataset("time/t_s", data=t_s)
        time.attrs.update(units="s", **_reference_attrs(reference, "none"))
        f.create_dataset(
            "trajectory/spacecraft", data=np.array(spacecraft, dtype=h5py.string_dtype())
        )
        f["trajectory/spacecraft"].attrs.update(units="1", frame="none")
        states = f.create_dataset("trajectory/states", data=states_si)
        states.attrs.update(
            units=_UNITS,
            axes="spacecraft,time,component",
            **_reference_attrs(reference, reference.frame.value),
        )
        if states_eme2000_si is not None:
            eme = f.create_dataset(
                "trajectory/states_eme2000", data=np.asarray(states_eme2000_si, dtype=np.float64)
            )
            eme.attrs.update(
                units=_UNITS,
                axes="spacecraft,time,component",
                center="earth",
                **_reference_attrs(reference, EME2000),
            )


def read_trajectories(path: str | os.PathLike) -> StoredTrajectories:
    """Read a file of :func:`write_trajectories`.

    Raises
    ------
    ResultsFileError
        When it is missing, not HDF5 or not a liaison trajectory file.
    """
    path = Path(path)
    try:
        f = h5py.File(path, "r", locking=HDF5_LOCKING)
    except (OSError, FileNotFoundError) as exc:
        raise ResultsFileError(f"{path}: cannot open as HDF5 ({exc})") from None
    with f:
        if f.attrs.get("kind") != KIND:
            raise ResultsFileError(f"{path}: not a liaison trajectory file (root attribute kind)")
        states = f["trajectory/states"]
        jd = states.attrs.get("epoch_tdb_jd")
        utc = states.attrs.get("epoch_utc")
        return StoredTrajectories(
            t_s=f["time/t_s"][()],
            spacecraft=tuple(
                s.decode() if isinstance(s, bytes) else str(s)
                for s in f["trajectory/spacecraft"][()]
            ),
            states_si=states[()],
            frame=str(states.attrs["frame"]),
            epoch_utc=None if utc is None else str(utc),
            epoch_tdb_jd=None if jd is None else (float(jd[0]), float(jd[1])),
            states_eme2000_si=(
                f["trajectory/states_eme2000"][()] if "trajectory/states_eme2000" in f else None
            ),
            description=str(f.attrs.get("description", "")),
        )
