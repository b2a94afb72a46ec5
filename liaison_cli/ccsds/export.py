"""Messages from liaison's arrays: trajectories to an OEM, one run's measurements to a TDM.

The arrays are those of a campaign result (``campaign.result.CampaignResult``, as
``results.campaign_file.read_campaign`` returns it), passed in plainly: this room reads no
results file (ARCHITECTURE.md: ccsds imports only time, frames, constants, errors). Times are
seconds past ``epoch`` in ``epoch``'s time system (a campaign's: TDB seconds past the scenario
epoch), so the caller supplies the epoch as :class:`~liaison_cli.ccsds.epochs.Epochs` and, for
a UTC message, converts through liaison_cli/time.py first. States must already be in the
message's frame (the rotating-to-EME2000 mapping of a CRTBP result is the caller's too).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from liaison_cli.ccsds.epochs import Epochs
from liaison_cli.ccsds.kvn import Header
from liaison_cli.ccsds.oem import Oem, OemCovariance, OemSegment
from liaison_cli.ccsds.tdm import Tdm, TdmSegment

#: Suffix of an observable name (``"<link>.<kind>"``) -> TDM data keyword.
OBSERVABLE_KEYWORDS = {"range": "RANGE", "range_rate": "DOPPLER_INSTANTANEOUS"}
#: What liaison's two-way observables are, said in every TDM segment it exports (the TDM
#: standard leaves the two-way convention to an ICD, 503.0-B-2 3.5.2.7).
TDM_CONVENTIONS = (
    "RANGE: two-way, half the round-trip light time times c (km), at reception by PARTICIPANT_1",
    "DOPPLER_INSTANTANEOUS: instantaneous range rate d(RANGE)/dt (km/s), positive as range grows",
)


def oem_from_states(
    *,
    header: Header,
    epoch: Epochs,
    t_s: np.ndarray,
    names: Sequence[str],
    states_si: np.ndarray,
    center_name: str,
    ref_frame: str,
    covariances_si: np.ndarray | None = None,
    comments: Sequence[str] = (),
    interpolation: tuple[str, int] | None = ("LAGRANGE", 7),
    decimals: int = 6,
    sample_epochs: Epochs | None = None,
) -> Oem:
    """An OEM with one segment per spacecraft.

    Parameters
    ----------
    header : Header
    epoch : Epochs
        One epoch, ``t_s = 0`` (the samples' epochs are ``epoch.offset_by(t_s)``, unless
        ``sample_epochs`` gives them); its time system is the OEM's TIME_SYSTEM.
    t_s : np.ndarray
        ``(T,)`` strictly increasing seconds past ``epoch``.
    names : sequence of str
        ``(n_spacecraft,)`` OBJECT_NAME (and OBJECT_ID) of each segment.
    states_si : np.ndarray
        ``(n_spacecraft, T, 6)`` states in ``ref_frame`` about ``center_name``, m and m/s.
    center_name, ref_frame : str
        Supported values of :mod:`liaison_cli.ccsds.kvn`.
    covariances_si : np.ndarray, optional
        ``(n_spacecraft, T, 6, 6)`` each spacecraft's position-velocity covariance (m**2,
        m**2/s, m**2/s**2), written as its segment's covariance section.
    comments : sequence of str
        Metadata COMMENT lines of every segment (e.g. how the frame was obtained).
    interpolation : (str, int) | None
        INTERPOLATION and INTERPOLATION_DEGREE; None writes neither.
    decimals : int
        Fractional digits of the epochs.
    sample_epochs : Epochs, optional
        ``(T,)`` the samples' epochs themselves, in ``epoch``'s time system (made by the
        caller, e.g. UTC labels through ERFA); ``t_s`` then only orders them.
    """
    t_s = np.asarray(t_s, dtype=np.float64)
    states_si = np.asarray(states_si, dtype=np.float64)
    if states_si.shape != (len(names), t_s.shape[0], 6):
        raise ValueError(
            f"states_si must be (n_spacecraft, T, 6) = ({len(names)}, {t_s.shape[0]}, 6), "
            f"got {states_si.shape}"
        )
    epochs = _sample_epochs(epoch, t_s, decimals, sample_epochs)
    segments = []
    for k, name in enumerate(names):
        covariance = None
        if covariances_si is not None:
            covariance = OemCovariance(epochs=epochs, matrices_si=np.asarray(covariances_si)[k])
        segments.append(
            OemSegment(
                object_name=name,
                object_id=name,
                center_name=center_name,
                ref_frame=ref_frame,
                epochs=epochs,
                states_si=states_si[k],
                interpolation=interpolation[0] if interpolation else None,
                interpolation_degree=interpolation[1] if interpolation else None,
                comments=tuple(comments),
                covariance=covariance,
            )
        )
    return Oem(header=header, segments=tuple(segments))


def tdm_from_measurements(
    *,
    header: Header,
    epoch: Epochs,
    t_s: np.ndarray,
    observable_names: Sequence[str],
    values: np.ndarray,
    sigmas: np.ndarray,
    links: Mapping[str, tuple[str, str]],
    comments: Sequence[str] = TDM_CONVENTIONS,
    decimals: int = 6,
    sample_epochs: Epochs | None = None,
) -> Tdm:
    """A TDM of one run's measurements: a segment per link and per stretch of constant sigma.

    A segment carries one 1-sigma per observable (a metadata COMMENT), and the standard opens
    a new segment whenever metadata change (503.0-B-2 3.3.1.4): where a link budget makes the
    sigma vary along the arc, the link's records are split into segments of equal sigma.

    Parameters
    ----------
    header : Header
    epoch : Epochs
        One epoch, ``t_s = 0`` (as for :func:`oem_from_states`); its time system is the
        TDM's TIME_SYSTEM.
    t_s : np.ndarray
        ``(K,)`` measurement epochs, s past ``epoch`` (``measurement_t_s``).
    observable_names : sequence of str
        ``(m,)`` ``"<link>.range"`` or ``"<link>.range_rate"``.
    values : np.ndarray
        ``(K, m)`` measured values, m or m/s (one run's ``measurement_values``); NaN where not
        measured (no record is written).
    sigmas : np.ndarray
        ``(K, m)`` their 1-sigma, m or m/s (``measurement_sigma``).
    links : mapping
        Link name -> (initiator, transponder), the two participants (PATH = 1,2,1).
    comments : sequence of str
        Metadata COMMENT lines of every segment (by default :data:`TDM_CONVENTIONS`).
    decimals : int
        Fractional digits of the record epochs.
    sample_epochs : Epochs, optional
        ``(K,)`` the records' epochs themselves (as for :func:`oem_from_states`).
    """
    t_s = np.asarray(t_s, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    sigmas = np.asarray(sigmas, dtype=np.float64)
    if values.shape != (t_s.shape[0], len(observable_names)) or sigmas.shape != values.shape:
        raise ValueError(
            f"values and sigmas must be (K, m) = ({t_s.shape[0]}, {len(observable_names)}), "
            f"got {values.shape} and {sigmas.shape}"
        )
    epochs = _sample_epochs(epoch, t_s, decimals, sample_epochs)
    by_link: dict[str, dict[str, int]] = {}
    for column, name in enumerate(observable_names):
        link, _, kind = name.rpartition(".")
        if kind not in OBSERVABLE_KEYWORDS or not link:
            raise ValueError(
                f"observable {name!r}: a TDM carries '<link>.range' and '<link>.range_rate'"
            )
        if link not in links:
            raise ValueError(f"observable {name!r}: link {link!r} has no participants in links")
        by_link.setdefault(link, {})[kind] = column
    segments = []
    for link, columns in by_link.items():
        measured = np.zeros(t_s.shape[0], dtype=bool)
        for column in columns.values():
            measured |= np.isfinite(values[:, column])
        # one segment per run of equal sigmas (over the observables of the link)
        key = np.stack([sigmas[:, c] for c in columns.values()], axis=1)
        rows = np.flatnonzero(measured)
        if rows.size == 0:
            continue
        changes = np.flatnonzero(np.any(key[rows[1:]] != key[rows[:-1]], axis=1)) + 1
        for chunk in np.split(rows, changes):
            segments.append(_segment(epochs, values, sigmas, columns, chunk, links[link], comments))
    if not segments:
        raise ValueError("no measurement to write: every value is NaN")
    return Tdm(header=header, segments=tuple(segments))


def _sample_epochs(epoch: Epochs, t_s: np.ndarray, decimals: int, given: Epochs | None):
    if given is None:
        return epoch.offset_by(t_s, decimals=decimals)
    if len(given) != t_s.shape[0] or given.time_system != epoch.time_system:
        raise ValueError(
            f"sample_epochs must be {t_s.shape[0]} {epoch.time_system} epochs, got "
            f"{len(given)} {given.time_system}"
        )
    return given


def _segment(epochs, values, sigmas, columns, rows, participants, comments) -> TdmSegment:
    series = {}
    for kind in OBSERVABLE_KEYWORDS:
        if kind not in columns:
            series[kind] = (None, None, None)
            continue
        column = columns[kind]
        keep = rows[np.isfinite(values[rows, column])]
        if keep.size == 0:
            series[kind] = (None, None, None)
            continue
        sigma = float(sigmas[keep[0], column])
        series[kind] = (epochs[keep], values[keep, column], sigma if np.isfinite(sigma) else None)
    return TdmSegment(
        participants=tuple(participants),
        time_system=epochs.time_system,
        range_epochs=series["range"][0],
        range_m=series["range"][1],
        range_sigma_m=series["range"][2],
        range_rate_epochs=series["range_rate"][0],
        range_rate_m_s=series["range_rate"][1],
        range_rate_sigma_m_s=series["range_rate"][2],
        comments=tuple(comments),
    )


__all__ = ["OBSERVABLE_KEYWORDS", "TDM_CONVENTIONS", "oem_from_states", "tdm_from_measurements"]
