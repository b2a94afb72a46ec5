"""Tracking data and a-priori estimates from CCSDS files for `liaison estimate`
(campaign/estimate.py): a TDM's records become :class:`~liaison_cli.campaign.estimate.
TrackingData` of the scenario's observables (times converted to TDB seconds past the scenario
epoch), OPMs the a-priori states and covariance in the dynamics' frame (the CRTBP's rotating
frame or the ephemeris model's GCRF: ``campaign.estimate.state_frame``). Every problem is a
located :class:`~liaison_cli.errors.CcsdsError` (file, line, keyword, expected, got).
"""

from __future__ import annotations

from collections.abc import Sequence

import erfa
import numpy as np

from liaison_cli.campaign.estimate import TrackingData, state_frame
from liaison_cli.campaign.setup import CampaignSetup
from liaison_cli.ccsds.epochs import Epochs
from liaison_cli.ccsds.opm import Opm
from liaison_cli.ccsds.tdm import Tdm
from liaison_cli.errors import CcsdsError, InputError
from liaison_cli.measurements.observables import Observable
from liaison_cli.time import Epoch

#: An OPM epoch further than this from the scenario epoch is refused, s.
EPOCH_TOLERANCE_S = 1e-6


# ---------------------------------------------------------------------------------------------
# Tracking data from a TDM
# ---------------------------------------------------------------------------------------------


def tdb_seconds_since(epochs: Epochs, epoch: Epoch) -> np.ndarray:
    """Return TDB seconds from ``epoch`` to each of ``epochs`` (UTC, TAI, TT or TDB).

    A TDB column is differenced exactly against the scenario epoch's TDB calendar text; the
    others go through ERFA (``dtf2d``, ``utctai``, ``taitt``, ``tttdb``), vectorised, the two
    Julian-date parts differenced apart (~1e-11 s)."""
    if epochs.time_system == "TDB":
        reference = Epochs.parse_one(epoch.tdb_iso(decimals=9), "TDB")
        return epochs.seconds_since(reference)
    year, month, day, hour, minute, second = epochs.calendar_fields()
    d1, d2 = erfa.dtf2d(epochs.time_system, year, month, day, hour, minute, second)
    if epochs.time_system == "UTC":
        d1, d2 = erfa.utctai(d1, d2)
    if epochs.time_system in ("UTC", "TAI"):
        d1, d2 = erfa.taitt(d1, d2)
    d1, d2 = erfa.tttdb(d1, d2, _tdb_minus_tt_s(np.asarray(d1), np.asarray(d2)))
    e1, e2 = epoch.tdb_jd
    return (np.asarray(d1) - e1) * 86400.0 + (np.asarray(d2) - e2) * 86400.0


def _tdb_minus_tt_s(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """TDB - TT at the geocentre, s (ERFA ``dtdb``), at TT Julian dates ``d1 + d2``.

    ``dtdb`` sums ~800 periodic terms per call (15 us): a 40,000-record TDM would spend 0.6 s
    in it. Evaluated on hourly nodes and interpolated linearly instead: its largest second
    derivative (the annual 1.66 ms term, and the monthly ones) is ~1e-16 s/s^2, so the
    interpolation error is below (3600 s)^2 / 8 * 1e-16 ~ 2e-10 s."""
    if d1.size <= 64:
        return erfa.dtdb(d1, d2, 0.0, 0.0, 0.0, 0.0)
    base = float(d1.flat[0])
    days = (d1 - base) + d2
    nodes = np.arange(np.floor(days.min() * 24.0), np.ceil(days.max() * 24.0) + 1.0) / 24.0
    values = erfa.dtdb(base, nodes, 0.0, 0.0, 0.0, 0.0)
    return np.interp(days, nodes, values)


def segment_lines(text: str) -> list[int]:
    """1-based line of each segment's ``META_START`` in a TDM's text (to locate errors found
    after reading: the reader's dataclasses keep no line numbers)."""
    return [i for i, line in enumerate(text.splitlines(), 1) if line.strip() == "META_START"]


def tracking_from_tdm(
    setup: CampaignSetup, tdm: Tdm, *, file: str | None = None, text: str | None = None
) -> TrackingData:
    """Return the TDM's records as tracking data of ``setup``'s observables.

    A segment's participants must be the two ends of a scenario link (either order) and
    its PATH two-way; RANGE maps to the link's range observable, DOPPLER_INSTANTANEOUS to its
    range-rate. The 1-sigma is the segment's (its ``RANGE 1-sigma`` COMMENT), else the
    scenario's when constant. ``file`` and ``text`` locate the errors.

    Raises
    ------
    CcsdsError
        Naming the file, the segment's META_START line and the keyword: participants not in
        the scenario, a one-way PATH, a data type the link does not measure, no sigma,
        records at or before the scenario epoch, one observable measured twice at one epoch.
    InputError
        When the scenario has no epoch (``epoch_utc`` or ``epoch_tdb``).
    """
    if setup.epoch is None:
        raise InputError(
            f"scenario '{setup.name}': estimating from a TDM needs the scenario's epoch: "
            "expected 'epoch_utc' (or 'epoch_tdb') at the top of the scenario, got none"
        )
    lines = segment_lines(text) if text is not None else []
    by_ends: dict[tuple[int, int], dict[Observable, int]] = {}
    for j, o in enumerate(setup.observables):
        ends = tuple(sorted((o.spec.initiator, o.spec.transponder)))
        by_ends.setdefault(ends, {})[o.spec.observable] = j
    index = {name: s for s, name in enumerate(setup.spacecraft)}
    t_parts, obs_parts, value_parts, sigma_parts = [], [], [], []
    for n, segment in enumerate(tdm.segments):
        line = lines[n] if n < len(lines) else None

        def error(keyword, expected, got, hint=None, line=line):
            return CcsdsError(
                file=file, line=line, keyword=keyword, expected=expected, got=got, hint=hint
            )

        for k, name in enumerate(segment.participants, 1):
            if name not in index:
                raise error(
                    f"PARTICIPANT_{k}",
                    f"a spacecraft of scenario '{setup.name}' ({', '.join(setup.spacecraft)})",
                    repr(name),
                )
        if not segment.is_two_way:
            raise error(
                "PATH", "a two-way path 1,2,1 or 2,1,2 (liaison's crosslinks)", segment.path
            )
        ends = tuple(sorted((index[segment.participants[0]], index[segment.participants[1]])))
        if ends not in by_ends:
            raise error(
                "PARTICIPANT_2",
                "the two ends of a link of the scenario",
                f"{segment.participants[0]} and {segment.participants[1]}, linked by no link",
            )
        series = (
            ("RANGE", Observable.RANGE, segment.range_epochs, segment.range_m,
             segment.range_sigma_m, "m"),
            ("DOPPLER_INSTANTANEOUS", Observable.RANGE_RATE, segment.range_rate_epochs,
             segment.range_rate_m_s, segment.range_rate_sigma_m_s, "m/s"),
        )  # fmt: skip
        for keyword, kind, epochs, values, sigma, unit in series:
            if epochs is None:
                continue
            j = by_ends[ends].get(kind)
            if j is None:
                raise error(
                    keyword,
                    f"a data type the link measures ({', '.join(o.value for o in by_ends[ends])})",
                    f"{keyword} records",
                )
            if sigma is None:
                sigma = setup.observables[j].sigma
                if callable(sigma):
                    raise error(
                        "COMMENT",
                        f"a '{keyword} 1-sigma: <number> {'km' if unit == 'm' else 'km/s'}' "
                        "comment (the scenario's sigma of this observable varies with range)",
                        "none",
                    )
            t = tdb_seconds_since(epochs, setup.epoch)
            if t[0] <= 0.0:
                raise error(
                    keyword,
                    f"records after the scenario epoch {setup.epoch} (the a-priori epoch)",
                    f"a record {-t[0]:.6g} s before it" if t[0] < 0 else "a record at it",
                )
            t_parts.append(t)
            obs_parts.append(np.full(t.shape, j, dtype=np.int64))
            value_parts.append(np.asarray(values, dtype=float))
            sigma_parts.append(np.full(t.shape, float(sigma)))
    data = TrackingData(
        t_s=np.concatenate(t_parts),
        observable=np.concatenate(obs_parts),
        value=np.concatenate(value_parts),
        sigma=np.concatenate(sigma_parts),
    )
    _check_unique(data, setup, file)
    return data


def _check_unique(data: TrackingData, setup: CampaignSetup, file: str | None) -> None:
    order = np.lexsort((data.t_s, data.observable))
    t, j = data.t_s[order], data.observable[order]
    same = np.flatnonzero((np.diff(t) == 0.0) & (np.diff(j) == 0))
    if same.size:
        k = same[0]
        raise CcsdsError(
            file=file,
            line=None,
            keyword="<records>",
            expected="one record of an observable per epoch",
            got=f"two records of {setup.observables[j[k]].name} at t = {t[k]:.6f} s "
            "(overlapping segments)",
        )


# ---------------------------------------------------------------------------------------------
# A-priori estimate from OPMs
# ---------------------------------------------------------------------------------------------


def initial_estimate_from_opms(
    setup: CampaignSetup, opms: Sequence[tuple[Opm, str | None]]
) -> tuple[np.ndarray, np.ndarray]:
    """Return the a-priori states ``(6 n_sc,)`` (SI, the dynamics' frame) and their
    covariance: a spacecraft's from the OPM whose OBJECT_NAME is its name (EME2000 about the
    Earth at the scenario epoch, mapped by ``campaign.estimate.state_frame``: to the CRTBP's
    rotating frame with ``eme2000_to_crtbp``, or to the ephemeris model's GCRF by the frame
    bias; the covariance ``J P J^T`` with that map's Jacobian), the others the scenario's
    (its initial state, the ``filter:`` a-priori sigmas). ``opms`` pairs each with its file.

    Raises
    ------
    CcsdsError
        Naming the OPM file and keyword: an unknown or repeated object, another frame or
        centre, an epoch other than the scenario's.
    FrameMappingError
        An InputError: a scenario without a calendar epoch.
    """
    frame = state_frame(setup)
    fs = setup.filter
    n_sc = len(setup.spacecraft)
    x0 = np.asarray(setup.initial_states_si, dtype=float).reshape(-1).copy()
    sd = np.tile([fs.position_sigma_m] * 3 + [fs.velocity_sigma_m_s] * 3, n_sc)
    P0 = np.diag(sd**2)
    seen: dict[str, str | None] = {}
    for opm, file in opms:

        def error(keyword, expected, got, file=file):
            return CcsdsError(file=file, line=None, keyword=keyword, expected=expected, got=got)

        if opm.object_name not in setup.spacecraft:
            raise error(
                "OBJECT_NAME", f"a spacecraft of the scenario ({', '.join(setup.spacecraft)})",
                repr(opm.object_name),
            )  # fmt: skip
        if opm.object_name in seen:
            raise error("OBJECT_NAME", "one OPM per spacecraft", f"{opm.object_name!r} again")
        seen[opm.object_name] = file
        if opm.ref_frame != "EME2000" or opm.center_name != "EARTH":
            raise error(
                "REF_FRAME",
                "EME2000 about the EARTH",
                f"{opm.ref_frame} about the {opm.center_name}",
            )
        if opm.covariance_si is not None and (opm.cov_ref_frame or "EME2000") != "EME2000":
            raise error("COV_REF_FRAME", "EME2000", opm.cov_ref_frame)
        dt = float(tdb_seconds_since(opm.epoch, setup.epoch)[0])
        if abs(dt) > EPOCH_TOLERANCE_S:
            raise error(
                "EPOCH", f"the scenario epoch {setup.epoch} (the a-priori epoch)",
                f"{opm.epoch.text()}, {dt:+.6g} s from it",
            )  # fmt: skip
        s = setup.spacecraft.index(opm.object_name)
        block = slice(6 * s, 6 * s + 6)
        state = np.asarray(opm.state_si, dtype=float)[None]  # (1, 6) at t = 0
        x0[block] = frame.from_eme2000(state, np.zeros(1))[0]
        if opm.covariance_si is not None:
            P0[block, block] = frame.covariance_from_eme2000(
                np.asarray(opm.covariance_si, dtype=float)[None], state, np.zeros(1)
            )[0]
    return x0, 0.5 * (P0 + P0.T)


__all__ = ["initial_estimate_from_opms", "tdb_seconds_since", "tracking_from_tdm"]
