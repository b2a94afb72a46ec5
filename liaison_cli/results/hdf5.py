"""Write a campaign to one HDF5 results file, atomically, and read it back.

Every dataset path, its axes, units, frame and storage type come from
:data:`liaison_cli.results.layout.LAYOUT`; docs/design/results-file.md describes the format,
the stride of the stored time series and the float32 choice.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import enum
import json
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from liaison_cli.analysis.crlb import FilterEfficiency
from liaison_cli.campaign.observability import ObservabilityStudy
from liaison_cli.campaign.result import (
    STATUS_NAMES,
    CampaignResult,
    CampaignSummary,
    CampaignWarning,
    ConsistencySummary,
    MeasurementLoss,
    ObservableAvailability,
    SpacecraftSummary,
)
from liaison_cli.errors import OutputPathError, ResultsFileError
from liaison_cli.results.atomic import HDF5_LOCKING, atomic_output
from liaison_cli.results.layout import (
    COMPONENT_NAMES,
    COMPONENT_UNITS,
    CONSISTENCY_SUMMARY_FIELDS,
    FILTER_EFFICIENCY_FIELDS,
    FORMAT_NAME,
    FORMAT_VERSION,
    GRAMIAN_FIELDS,
    LAYOUT,
    OBSERVABILITY_LAYOUT,
    OBSERVABILITY_OPTIONAL,
    OPTIONAL,
    PER_COMPONENT,
    PER_MODEL_PARAMETER,
    PER_NORMALISATION,
    PER_OBSERVABILITY_STATE,
    PER_OBSERVABLE,
    PER_STATE,
    PER_STATE_PRODUCT,
    SPACECRAFT_SUMMARY_FIELDS,
    STATUS_CODES_ATTR,
    STATUS_NAMES_ATTR,
    path_for,
    render_units,
)
from liaison_cli.results.reading import (
    Reader,
    file_format,
    guarded,
    open_file,
    text,
)

#: gzip level of the compressed datasets: 4 is within a few % of 9 on our arrays, and faster.
GZIP_LEVEL = 4
#: Arrays with fewer elements are stored contiguous and uncompressed.
_MIN_COMPRESSED_SIZE = 4096
#: Significant bits kept of the float32 per-run series by default (write_campaign).
DEFAULT_SIGNIFICANT_BITS = 16
_FLOAT32_BITS = 24
#: Upper bound of one chunk, bytes (HDF5 advice: 10 KiB to 1 MiB).
_MAX_CHUNK_BYTES = 1 << 20

_SPACECRAFT_TEMPLATE = "summary/spacecraft/{spacecraft}/"
_MEAN_TEMPLATE = "summary/mean/"
_BIAS_TEMPLATE = "summary/bias_error_rms/{parameter}"
_EFFICIENCY_TEMPLATE = "summary/filter_efficiency/{spacecraft}/"
#: Every dataset spec a file may hold: the campaign's and the observability group's.
_SPECS = {**LAYOUT, **OBSERVABILITY_LAYOUT}


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class StoredCampaign:
    """A results file read back: the campaign and its provenance.

    Attributes
    ----------
    result : CampaignResult
        The campaign as written, except that ``t_s``, ``truth_states``, ``errors``,
        ``sigmas`` and ``nees`` hold only the stored epochs (``stored_index``), and that
        the per-run series come back as float64 holding the stored (rounded float32)
        values, see ``significant_bits``.
    scenario_text : str
        The scenario YAML exactly as given to the writer.
    resolved_parameters : dict
        The resolved parameters, as decoded from their JSON text (tuples become lists).
    software_version : str
        liaison version that wrote the file.
    created_utc : str
        ISO 8601 UTC time of writing, e.g. ``"2027-03-01T12:00:00Z"``.
    format_version : int
        ``format_version`` root attribute.
    store_every_s : float | None
        Stride of the stored time series, s; None when every epoch is stored.
    stored_index : np.ndarray
        ``(T_stored,)`` int index of each stored epoch in the campaign's full epoch grid.
    significant_bits : int | None
        Significant bits kept of the float32 per-run series; None when stored as float64.
    full_covariance : np.ndarray | None
        ``(n_runs, T_stored, n, n)`` filter covariance, units ``state_units[i]`` times
        ``state_units[j]``, when it was written; else None.
    scenario_fingerprint : str | None
        The ``scenario_fingerprint`` root attribute; None in files written without one.
    """

    result: CampaignResult
    scenario_text: str
    resolved_parameters: dict
    software_version: str
    created_utc: str
    format_version: int
    store_every_s: float | None
    stored_index: np.ndarray
    significant_bits: int | None
    full_covariance: np.ndarray | None = None
    scenario_fingerprint: str | None = None


@dataclasses.dataclass(frozen=True, slots=True)
class _Item:
    """One dataset to write: concrete path, LAYOUT key, data, rendered units, extra attrs."""

    path: str
    key: str
    data: Any
    units: str
    attrs: dict[str, Any]


def stored_epoch_index(t_s: np.ndarray, store_every_s: float | None) -> np.ndarray:
    """Return the indices of the epochs a results file keeps at a given stride.

    Parameters
    ----------
    t_s : np.ndarray
        ``(T,)`` strictly increasing epochs, s.
    store_every_s : float | None
        Stride, s; None keeps every epoch.

    Returns
    -------
    np.ndarray
        ``(T_stored,)`` int64 indices: the first epoch at or after ``t_s[0] + j *
        store_every_s`` for each ``j``, and always the last epoch.

    Notes
    -----
    Bins rather than a fixed index step, so an irregular grid is thinned by time; the
    ``1e-9`` slack keeps an epoch that falls on a bin edge up to rounding in its bin.
    """
    t_s = np.asarray(t_s, dtype=np.float64)
    if store_every_s is None or t_s.size == 0:
        return np.arange(t_s.size, dtype=np.int64)
    bins = np.floor((t_s - t_s[0]) / store_every_s + 1e-9)
    keep = np.empty(t_s.size, dtype=bool)
    keep[0] = True
    keep[1:] = bins[1:] != bins[:-1]
    keep[-1] = True
    return np.flatnonzero(keep).astype(np.int64)


def round_significant_bits(values: np.ndarray, significant_bits: int) -> np.ndarray:
    """Return ``values`` as float32 rounded to ``significant_bits`` significant bits.

    Parameters
    ----------
    values : np.ndarray
        Any shape; NaN and infinities pass through unchanged.
    significant_bits : int
        1 to 24, counting the implicit leading bit (24 leaves float32 as it is).

    Returns
    -------
    np.ndarray
        float32, same shape; each finite value within ``2**-significant_bits`` of the float32
        value, relatively. The dropped mantissa bits are zero, which is what lets gzip shrink
        the file; a reader needs nothing special.

    Notes
    -----
    Round to nearest, ties to even, on the float32 bit pattern: the "bit rounding" of
    Klöwer et al., "Compressing atmospheric data into its real information content", Nature
    Computational Science 1, 713-724 (2021).
    """
    with np.errstate(over="ignore"):  # beyond float32's range is inf, as in any cast
        single = np.array(values, dtype=np.float32)
    dropped = _FLOAT32_BITS - significant_bits
    if dropped <= 0:
        return single
    bits = single.view(np.uint32)
    half_minus_one = np.uint32((1 << (dropped - 1)) - 1)
    keep_mask = np.uint32((0xFFFFFFFF << dropped) & 0xFFFFFFFF)
    odd = (bits >> np.uint32(dropped)) & np.uint32(1)
    rounded = ((bits + half_minus_one + odd) & keep_mask).view(np.float32)
    # NaN and inf have an all-ones exponent; adding to their mantissa would change them
    return np.where(np.isfinite(single), rounded, single)


def write_campaign(
    path: str | os.PathLike,
    result: CampaignResult,
    *,
    scenario_text: str,
    resolved_parameters: dict,
    software_version: str,
    store_every_s: float | None = 1800.0,
    full_covariance: np.ndarray | None = None,
    significant_bits: int | None = DEFAULT_SIGNIFICANT_BITS,
    scenario_fingerprint: str | None = None,
) -> Path:
    """Write a campaign to an HDF5 results file, atomically, and return its path.

    The file is written to a locked temporary ``<name>.tmp-<pid>-<token>`` in the same
    directory and renamed to ``path`` only when complete; on any failure the temporary file is
    removed and the exception re-raised, so ``path`` holds either its previous content or the
    whole new file. Temporaries that killed writers left beside ``path`` are removed first
    (``results.atomic``).

    Parameters
    ----------
    path : str | os.PathLike
        Output file; an existing file is replaced.
    result : CampaignResult
        What :func:`liaison_cli.campaign.monte_carlo.run_campaign` returned.
    scenario_text : str
        The scenario YAML exactly as given (stored verbatim in ``scenario/text``).
    resolved_parameters : dict
        Every parameter the campaign used, JSON-serialisable (numpy scalars and arrays,
        paths, enums, dates and dataclasses are converted); stored in ``scenario/resolved``.
    software_version : str
        liaison version, e.g. ``liaison_cli.__version__``.
    store_every_s : float | None
        Stride of the per-epoch series (``t_s``, truth, errors, sigmas, NEES), s; the first
        and last epochs are always kept. None stores every epoch. Residuals and NIS are
        always stored at every measurement epoch.
    full_covariance : np.ndarray | None
        Optional ``(n_runs, T, n, n)`` filter covariance on the full epoch grid, stored at
        the same stride in ``estimation/covariance`` (float64, so it stays positive definite).
    significant_bits : int | None
        Significant bits kept of the per-run series (errors, sigmas, NEES, residuals, NIS),
        1 to 24: they are stored as float32 rounded to that many bits (24 is plain float32;
        the default 16 bounds the relative rounding error by 2**-16, 1.5e-5, and keeps the
        paper-sized file under 15 MB, docs/design/results-file.md). None stores them as
        float64, so that with ``store_every_s=None`` the file reads back bit for bit.
    scenario_fingerprint : str, optional
        The scenario's fingerprint (``Scenario.fingerprint``, a SHA-256 hex string), stored as
        the root attribute ``scenario_fingerprint``: :func:`write_observability` compares it
        before adding a group to the file.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        When ``result``'s arrays disagree in shape, ``t_s`` is not increasing,
        ``store_every_s`` is not positive or ``significant_bits`` is out of range; nothing
        is written then.
    TypeError
        When ``resolved_parameters`` holds a value JSON cannot represent.
    """
    path = Path(path)
    _check_result(result)
    if store_every_s is not None and not (math.isfinite(store_every_s) and store_every_s > 0):
        raise ValueError(
            f"store_every_s must be a positive number of seconds or None (every epoch), "
            f"got {store_every_s!r}"
        )
    if significant_bits is not None and not 1 <= significant_bits <= _FLOAT32_BITS:
        raise ValueError(
            f"significant_bits must be 1 to {_FLOAT32_BITS} (float32) or None (float64), "
            f"got {significant_bits!r}"
        )
    index = stored_epoch_index(result.t_s, store_every_s)
    if full_covariance is not None:
        full_covariance = np.asarray(full_covariance, dtype=np.float64)
        n = len(result.state_names)
        expected = (result.n_runs, len(result.t_s), n, n)
        if full_covariance.shape != expected:
            raise ValueError(
                f"full_covariance has shape {full_covariance.shape}, expected "
                f"(n_runs, n_times, n_states, n_states) = {expected}"
            )
    # Everything is prepared before the file is opened: a bad input fails with no file.
    items, groups = _items(
        result,
        index=index,
        scenario_text=scenario_text,
        resolved_json=json.dumps(resolved_parameters, default=_json_default),
        full_covariance=full_covariance,
        significant_bits=significant_bits,
    )
    root_attrs = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "software_version": software_version,
        "created": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "scenario_name": result.scenario_name,
        "seed": _seed_attribute(result.seed),
        "n_runs": result.n_runs,
        "bias_strategy": result.bias_strategy,
        # 0 means every epoch: an HDF5 attribute cannot hold None.
        "store_every_s": 0.0 if store_every_s is None else float(store_every_s),
    }
    if scenario_fingerprint is not None:
        root_attrs["scenario_fingerprint"] = str(scenario_fingerprint)

    _atomic_write(path, root_attrs, items, groups)
    return path


def _atomic_write(
    path: Path,
    root_attrs: dict[str, Any],
    items: list[_Item],
    groups: dict[str, dict[str, Any]],
    *,
    extend: bool = False,
    replace_group: str | None = None,
) -> None:
    """Write ``items`` to a locked temporary beside ``path`` and rename it when complete.

    With ``extend``, the temporary file starts as a copy of ``path`` (a results file), from
    which ``replace_group`` is removed first; otherwise it starts empty. On any failure the
    temporary file is removed and the exception re-raised: ``path`` keeps its old content.
    """
    with atomic_output(path, copy_from=path if extend else None) as temporary:
        mode = "a" if extend else "w"
        with h5py.File(temporary, mode, track_order=True, locking=HDF5_LOCKING) as file:
            if replace_group is not None and replace_group in file:
                del file[replace_group]
            for key, value in root_attrs.items():
                file.attrs[key] = value
            for item in items:
                _write_dataset(file, item)
            for group_path, attrs in groups.items():  # after the datasets: file order
                group = _require_group(file, group_path)
                for key, value in attrs.items():
                    group.attrs[key] = value


def read_campaign(path: str | os.PathLike, *, group: str | None = None) -> StoredCampaign:
    """Read a results file written by :func:`write_campaign`.

    Parameters
    ----------
    path : str | os.PathLike
        The HDF5 file.
    group : str, optional
        The HDF5 group holding the campaign, e.g. one case of a sweep file
        (``results.sweep_file.case_group``); by default the file's root.

    Returns
    -------
    StoredCampaign
        The campaign (per-epoch series at the stored stride, all arrays float64 except
        ``status`` int8 and ``fail_epoch`` int64) and its provenance.

    Raises
    ------
    ResultsFileError
        When the file is missing, is not HDF5, is not a liaison results file, is of a newer
        format version, lacks a dataset the format requires, or cannot be read (a damaged
        chunk: the message names the dataset).
    """
    path = Path(path)
    with _campaign(path, group) as (read, format_version):
        state_names = read.strings("estimation/state_names")
        state_units = read.strings("estimation/state_units")
        result = CampaignResult(
            scenario_name=text(read.attribute("", "scenario_name")),
            spacecraft=read.strings("truth/spacecraft"),
            state_names=state_names,
            state_units=state_units,
            observable_names=read.strings("measurements/observable_names"),
            observable_units=read.strings("measurements/observable_units"),
            bias_strategy=text(read.attribute("", "bias_strategy")),
            t_s=_floats(read, "time/t_s"),
            measurement_t_s=_floats(read, "time/measurement_t_s"),
            truth_states=_floats(read, "truth/states"),
            errors=_floats(read, "estimation/errors"),
            sigmas=_floats(read, "estimation/sigmas"),
            residuals=_floats(read, "measurements/residuals"),
            nis=_floats(read, "measurements/nis"),
            nees=_floats(read, "estimation/nees"),
            measurement_sigma=_floats(read, "measurements/sigma"),
            true_bias=_floats(read, "measurements/true_bias"),
            **_read_parameters(read),
            status=read.array("runs/status").astype(np.int8),
            fail_epoch=read.array("runs/fail_epoch").astype(np.int64),
            seed=int(read.attribute("", "seed")),
            elapsed_s=float(read.array("run/elapsed_s")),
            summary=_read_summary(read),
            crlb_sigmas=(
                _floats(read, "estimation/crlb_sigmas")
                if read.has("estimation/crlb_sigmas")
                else None
            ),
        )
        store_every_s = float(read.attribute("", "store_every_s"))
        bits = read.attribute("estimation/errors", "significant_bits", None)
        fingerprint = read.attribute("", "scenario_fingerprint", None)
        return StoredCampaign(
            result=result,
            scenario_text=read.text("scenario/text"),
            resolved_parameters=_json(read, "scenario/resolved"),
            software_version=text(read.attribute("", "software_version")),
            created_utc=text(read.attribute("", "created")),
            format_version=format_version,
            store_every_s=None if store_every_s == 0.0 else store_every_s,
            stored_index=read.array("time/stored_index").astype(np.int64),
            significant_bits=None if bits is None else int(bits),
            full_covariance=(
                _floats(read, "estimation/covariance")
                if read.has("estimation/covariance")
                else None
            ),
            scenario_fingerprint=None if fingerprint is None else text(fingerprint),
        )


def read_summary(path: str | os.PathLike, *, group: str | None = None) -> CampaignSummary:
    """Read only the campaign summary of a results file (no per-run arrays are loaded).

    Parameters
    ----------
    path : str | os.PathLike
        The HDF5 file.
    group : str, optional
        The HDF5 group holding the campaign (a sweep case); by default the file's root.

    Returns
    -------
    CampaignSummary
        As written.

    Raises
    ------
    ResultsFileError
        As :func:`read_campaign`.
    """
    path = Path(path)
    with _campaign(path, group) as (read, _):
        return _read_summary(read)


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class CampaignOverview:
    """What a results file says of a campaign without its per-run arrays: the names and the
    summary (what sweep tables and ``--json`` print); :func:`read_overview`."""

    scenario_name: str
    spacecraft: tuple[str, ...]
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    bias_strategy: str
    seed: int
    n_runs: int
    elapsed_s: float
    summary: CampaignSummary


def read_overview(path: str | os.PathLike, *, group: str | None = None) -> CampaignOverview:
    """Read a campaign's names, run count, seed and summary (no per-run arrays are loaded;
    a few ms where :func:`read_campaign` takes tens).

    Parameters
    ----------
    path : str | os.PathLike
        The HDF5 file.
    group : str, optional
        The HDF5 group holding the campaign (a sweep case); by default the file's root.

    Raises
    ------
    ResultsFileError
        As :func:`read_campaign`.
    """
    path = Path(path)
    with _campaign(path, group) as (read, _):
        return CampaignOverview(
            scenario_name=text(read.attribute("", "scenario_name")),
            spacecraft=read.strings("truth/spacecraft"),
            state_names=read.strings("estimation/state_names"),
            state_units=read.strings("estimation/state_units"),
            bias_strategy=text(read.attribute("", "bias_strategy")),
            seed=int(read.attribute("", "seed")),
            n_runs=int(read.dataset("runs/status").shape[0]),
            elapsed_s=float(read.array("run/elapsed_s")),
            summary=_read_summary(read),
        )


def _read_parameters(read: Reader) -> dict[str, Any]:
    """The measurement-model parameters of a results file (none in files without them)."""
    if not read.has("measurements/parameter_names"):
        return {}
    return {
        "parameter_names": read.strings("measurements/parameter_names"),
        "parameter_units": read.strings("measurements/parameter_units"),
        "parameter_strategies": read.strings("measurements/parameter_strategies"),
        "true_parameters": _floats(read, "measurements/true_parameters"),
    }


# --------------------------------------------------------------------------- writing


def _check_result(result: CampaignResult) -> None:
    """Raise ValueError listing every array of ``result`` whose shape disagrees."""
    R, T, K = result.n_runs, len(result.t_s), len(result.measurement_t_s)
    n, m, S = len(result.state_names), len(result.observable_names), len(result.spacecraft)
    expected = {
        "t_s": ((T,), "(n_times,)"),
        "measurement_t_s": ((K,), "(n_measurement_times,)"),
        "truth_states": ((S, T, 6), "(n_spacecraft, n_times, 6)"),
        "errors": ((R, T, n), "(n_runs, n_times, n_states)"),
        "sigmas": ((R, T, n), "(n_runs, n_times, n_states)"),
        "nees": ((R, T), "(n_runs, n_times)"),
        "residuals": ((R, K, m), "(n_runs, n_measurement_times, n_observables)"),
        "nis": ((R, K, m), "(n_runs, n_measurement_times, n_observables)"),
        "measurement_sigma": ((K, m), "(n_measurement_times, n_observables)"),
        "true_bias": ((R, m), "(n_runs, n_observables)"),
        "status": ((R,), "(n_runs,)"),
        "fail_epoch": ((R,), "(n_runs,)"),
    }
    if result.parameter_names:
        P = len(result.parameter_names)
        expected["true_parameters"] = ((R, P), "(n_runs, n_parameters)")
    problems = []
    for name, (shape, axes) in expected.items():
        got = np.shape(getattr(result, name))
        if got != shape:
            problems.append(f"{name} has shape {got}, expected {axes} = {shape}")
    for names, units in (
        ("state_names", "state_units"),
        ("observable_names", "observable_units"),
        ("parameter_names", "parameter_units"),
        ("parameter_names", "parameter_strategies"),
    ):
        if len(getattr(result, units)) != len(getattr(result, names)):
            problems.append(
                f"{units} has {len(getattr(result, units))} entries, {names} has "
                f"{len(getattr(result, names))}"
            )
    if result.crlb_sigmas is not None and np.shape(result.crlb_sigmas) != (T, n):
        problems.append(
            f"crlb_sigmas has shape {np.shape(result.crlb_sigmas)}, expected (n_times, n_states) "
            f"= {(T, n)}"
        )
    if T > 1 and not np.all(np.diff(np.asarray(result.t_s, dtype=np.float64)) > 0):
        problems.append("t_s is not strictly increasing")
    if problems:
        raise ValueError(
            "cannot write the campaign, its arrays disagree (CampaignResult docstring gives the "
            "axes): " + "; ".join(problems)
        )


def _items(
    result: CampaignResult,
    *,
    index: np.ndarray,
    scenario_text: str,
    resolved_json: str,
    full_covariance: np.ndarray | None,
    significant_bits: int | None,
) -> tuple[list[_Item], dict[str, dict[str, Any]]]:
    """Return the datasets to write, in order, and the groups to create with their attrs."""
    labels = {
        PER_STATE: tuple(result.state_units),
        PER_STATE_PRODUCT: tuple(result.state_units),
        PER_OBSERVABLE: tuple(result.observable_units),
        PER_COMPONENT: COMPONENT_UNITS,
        PER_MODEL_PARAMETER: tuple(result.parameter_units),
    }
    items: list[_Item] = []

    def add(key: str, data: Any, path: str | None = None, **attrs: Any) -> None:
        spec = LAYOUT[key]
        if spec.dtype == "float32":
            if significant_bits is None:
                data = np.asarray(data, dtype=np.float64)
            else:
                data = round_significant_bits(data, significant_bits)
                attrs = {"significant_bits": significant_bits, **attrs}
        elif spec.dtype != "str":
            data = np.asarray(data, dtype=spec.dtype)
        items.append(_Item(path or key, key, data, render_units(spec.units, labels), attrs))

    add("scenario/text", scenario_text)
    add("scenario/resolved", resolved_json)
    add("time/t_s", np.asarray(result.t_s)[index])
    add("time/stored_index", index)
    add("time/measurement_t_s", result.measurement_t_s)
    add("truth/spacecraft", result.spacecraft)
    add("truth/component_names", COMPONENT_NAMES)
    add("truth/component_units", COMPONENT_UNITS)
    add("truth/states", np.asarray(result.truth_states)[:, index])
    add("estimation/state_names", result.state_names)
    add("estimation/state_units", result.state_units)
    add("estimation/errors", np.asarray(result.errors)[:, index])
    add("estimation/sigmas", np.asarray(result.sigmas)[:, index])
    add("estimation/nees", np.asarray(result.nees)[:, index])
    if full_covariance is not None:
        add("estimation/covariance", full_covariance[:, index])
    if result.crlb_sigmas is not None:
        add("estimation/crlb_sigmas", np.asarray(result.crlb_sigmas)[index])
    add("measurements/observable_names", result.observable_names)
    add("measurements/observable_units", result.observable_units)
    add("measurements/residuals", result.residuals)
    add("measurements/nis", result.nis)
    add("measurements/sigma", result.measurement_sigma)
    add("measurements/true_bias", result.true_bias)
    if result.parameter_names:
        add("measurements/parameter_names", result.parameter_names)
        add("measurements/parameter_units", result.parameter_units)
        add("measurements/parameter_strategies", result.parameter_strategies)
        add("measurements/true_parameters", result.true_parameters)
    codes = sorted(STATUS_NAMES)
    add(
        "runs/status",
        result.status,
        **{
            STATUS_CODES_ATTR: np.asarray(codes, dtype=np.int8),
            STATUS_NAMES_ATTR: [STATUS_NAMES[code] for code in codes],
        },
    )
    add("runs/fail_epoch", result.fail_epoch)
    add("run/elapsed_s", float(result.elapsed_s))

    summary = result.summary
    add("summary/json", json.dumps(dataclasses.asdict(summary)))
    add("summary/after_day", summary.after_day)
    add("summary/diverged_runs", summary.diverged_runs)
    groups: dict[str, dict[str, Any]] = {
        "summary/spacecraft": {},
        "summary/mean": {},
        "summary/bias_error_rms": {},
    }
    for name, sc_summary in summary.spacecraft.items():
        prefix = path_for(_SPACECRAFT_TEMPLATE, spacecraft=name)
        groups[prefix.rstrip("/")] = {"name": name}
        for field, value in _spacecraft_values(sc_summary):
            add(_SPACECRAFT_TEMPLATE + field, value, prefix + field)
    for field, value in _spacecraft_values(summary.mean):
        add(_MEAN_TEMPLATE + field, value)
    for field in CONSISTENCY_SUMMARY_FIELDS:
        add(f"summary/consistency/{field}", getattr(summary.consistency, field))
    state_unit = dict(zip(result.state_names, result.state_units, strict=True))
    for name, value in summary.bias_error_rms.items():
        item_path = path_for(_BIAS_TEMPLATE, parameter=name)
        add(_BIAS_TEMPLATE, value, item_path, name=name)
        # a parameter's own unit, when the campaign estimated it under this name
        units = state_unit.get(name, PER_STATE)
        items[-1] = dataclasses.replace(items[-1], units=units)
    if summary.crlb_prior:
        add("summary/crlb_prior", summary.crlb_prior)
    if summary.filter_efficiency:
        groups["summary/filter_efficiency"] = {}
    for name, efficiency in summary.filter_efficiency.items():
        prefix = path_for(_EFFICIENCY_TEMPLATE, spacecraft=name)
        groups[prefix.rstrip("/")] = {"name": name}
        for field in FILTER_EFFICIENCY_FIELDS:
            add(_EFFICIENCY_TEMPLATE + field, getattr(efficiency, field), prefix + field)
    return items, groups


def _spacecraft_values(summary: SpacecraftSummary) -> Iterator[tuple[str, Any]]:
    for field in SPACECRAFT_SUMMARY_FIELDS:
        value = getattr(summary, field)
        if field == "meets_requirement":
            value = -1 if value is None else int(bool(value))
        yield field, value


def _write_dataset(file: h5py.File, item: _Item) -> None:
    """Create one dataset with its layout attributes (``units``, ``axes``, ``frame``, ...)."""
    spec = _SPECS[item.key]
    parent, _, name = item.path.rpartition("/")
    group = _require_group(file, parent)
    if spec.dtype == "str":
        data = item.data
        if not isinstance(data, str):
            data = np.asarray(list(data), dtype=object)
        dataset = group.create_dataset(name, data=data, dtype=h5py.string_dtype())
    else:
        data = item.data
        dataset = group.create_dataset(name, data=data, **_storage(spec.axes, data))
    dataset.attrs["units"] = item.units
    dataset.attrs["axes"] = spec.axes
    dataset.attrs["frame"] = spec.frame
    dataset.attrs["description"] = spec.description
    for key, value in item.attrs.items():
        dataset.attrs[key] = value


def _storage(axes: str, data: np.ndarray) -> dict[str, Any]:
    """Return chunking and compression keywords: one run (or spacecraft) per chunk."""
    if data.size < _MIN_COMPRESSED_SIZE or 0 in data.shape:
        return {}
    chunks = list(data.shape)
    if axes.split(",")[0] in ("run", "spacecraft") and len(chunks) > 1:
        chunks[0] = 1
    # halve the leading free axis until the chunk fits (time, for per-run arrays)
    axis = 1 if chunks[0] == 1 and len(chunks) > 1 else 0
    while math.prod(chunks) * data.itemsize > _MAX_CHUNK_BYTES and chunks[axis] > 1:
        chunks[axis] = math.ceil(chunks[axis] / 2)
    return {
        "chunks": tuple(chunks),
        "compression": "gzip",
        "compression_opts": GZIP_LEVEL,
        "shuffle": True,
    }


def _require_group(file: h5py.File, group_path: str) -> h5py.Group:
    """Return the group at ``group_path``, creating it and its parents in creation order."""
    group = file
    for part in filter(None, group_path.split("/")):
        group = group[part] if part in group else group.create_group(part, track_order=True)
    return group


def _seed_attribute(seed: int) -> int | str:
    """Return ``seed`` as an int64 attribute, or its decimal text when it does not fit."""
    seed = int(seed)
    return seed if -(2**63) <= seed < 2**63 else str(seed)


def _json_default(value: Any) -> Any:
    """Convert what ``json`` cannot encode itself; raise TypeError naming anything else."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, (datetime.date, datetime.datetime)):
        return value.isoformat()
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    raise TypeError(
        f"resolved_parameters holds a value of type {type(value).__name__} ({value!r}) that "
        "JSON cannot store; convert it to numbers, strings, lists or dicts before write_campaign"
    )


# --------------------------------------------------------------------------- observability

#: Units of Gramian quantities per normalisation: (singular values, their reciprocal).
_GRAMIAN_UNITS = {
    "nondimensional": ("1", "1"),
    "a_priori": ("1", "1"),
    "si": (
        "mixed SI: (measurement unit / state unit)^2",
        "mixed SI: (state unit / measurement unit)^2",
    ),
    "noise_weighted": ("mixed SI: 1 / (state unit)^2", "mixed SI: (state unit)^2"),
}


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class StoredObservability:
    """The ``observability/`` group of a results file read back.

    Attributes
    ----------
    normalisation, crlb_prior : str
        The Gramian's normalisation and the start of the bound.
    state_names : tuple[str, ...]
    condition_number, unobservability_index : float
        Of the whole-arc Gramian (all observables).
    singular_values : np.ndarray
        ``(n,)`` largest first.
    ranking : tuple[str, ...]
        Most to least observable.
    datasets : dict[str, np.ndarray]
        Every dataset of the group by its path below ``observability/`` (OBSERVABILITY_LAYOUT
        gives axes and units), e.g. ``datasets["local/condition_number"]``.
    software_version, created_utc : str
        Who wrote the group, and when.
    scenario_name : str
        The scenario of the study ("" in groups written before it was recorded).
    scenario_fingerprint : str | None
        Its fingerprint, when the writer was given one.
    """

    normalisation: str
    crlb_prior: str
    state_names: tuple[str, ...]
    condition_number: float
    unobservability_index: float
    singular_values: np.ndarray
    ranking: tuple[str, ...]
    datasets: dict[str, Any]
    software_version: str
    created_utc: str
    scenario_name: str = ""
    scenario_fingerprint: str | None = None


def write_observability(
    path: str | os.PathLike,
    study: ObservabilityStudy,
    *,
    scenario_text: str,
    resolved_parameters: dict,
    software_version: str,
    scenario_fingerprint: str | None = None,
    force: bool = False,
) -> Path:
    """Write an observability study as the ``observability/`` group of a results file.

    If ``path`` is a liaison results file (e.g. from ``liaison run``) of the same scenario, its
    other groups are kept and only ``observability/`` is replaced; if it does not exist, a new
    file is made, holding the scenario (``scenario/text``, ``scenario/resolved``) and the group.
    A results file of another scenario, or an existing file that is not a results file, is
    refused unless ``force`` (:func:`check_observability_output`, which a caller can run before
    the study). Atomic like :func:`write_campaign`: written to a temporary copy and renamed
    when complete.

    Parameters
    ----------
    path : str | os.PathLike
        Output file.
    study : ObservabilityStudy
        What :func:`liaison_cli.campaign.observability.study_observability` returned.
    scenario_text, resolved_parameters, software_version
        Provenance, as for :func:`write_campaign` (used for a new file; ``scenario_text`` is
        also compared with an existing file's when either lacks a fingerprint).
    scenario_fingerprint : str, optional
        The scenario's fingerprint (``Scenario.fingerprint``), stored on the group (and on the
        root of a new file) and compared with an existing file's ``scenario_fingerprint``.
    force : bool
        Write anyway: into a results file of another scenario (its campaign is kept beside
        this scenario's group), or over a file that is not a results file (replaced).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ResultsFileError
        When ``path`` holds results of another scenario (or cannot be read), without ``force``.
    OutputPathError
        When ``path`` exists and is not a liaison results file, without ``force``.
    """
    path = Path(path)
    extend = check_observability_output(
        path,
        scenario_name=study.scenario_name,
        scenario_text=scenario_text,
        scenario_fingerprint=scenario_fingerprint,
        force=force,
    )
    items, groups = _observability_items(study)
    created = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    groups["observability"] = {
        "software_version": software_version,
        "created": created,
        "scenario_name": study.scenario_name,
    }
    if scenario_fingerprint is not None:
        groups["observability"]["scenario_fingerprint"] = str(scenario_fingerprint)
    root_attrs: dict[str, Any] = {}
    if not extend:
        root_attrs = {
            "format": FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "software_version": software_version,
            "created": created,
            "scenario_name": study.scenario_name,
        }
        if scenario_fingerprint is not None:
            root_attrs["scenario_fingerprint"] = str(scenario_fingerprint)
        resolved_json = json.dumps(resolved_parameters, default=_json_default)
        items = [
            _Item("scenario/text", "scenario/text", scenario_text, "1", {}),
            _Item("scenario/resolved", "scenario/resolved", resolved_json, "1", {}),
            *items,
        ]
    _atomic_write(path, root_attrs, items, groups, extend=extend, replace_group="observability")
    return path


def check_observability_output(
    path: str | os.PathLike,
    *,
    scenario_name: str,
    scenario_text: str,
    scenario_fingerprint: str | None = None,
    force: bool = False,
) -> bool:
    """Check that an observability study of a scenario may be written to ``path``, before it
    is computed; return True if ``path`` is a results file to extend, False for a new file.

    The scenarios are the same when both fingerprints are known and equal; when either is
    missing (a file written before fingerprints, or no fingerprint given), when the stored
    ``scenario/text`` equals ``scenario_text``.

    Parameters
    ----------
    path : str | os.PathLike
        The output file (need not exist).
    scenario_name, scenario_text : str
        The scenario of the study: its name (for the messages) and YAML text as given.
    scenario_fingerprint : str, optional
        Its fingerprint (``Scenario.fingerprint``).
    force : bool
        Accept a results file of another scenario (extended), or any other existing file
        (replaced by a new one).

    Raises
    ------
    ResultsFileError
        When ``path`` is a results file of another scenario, or cannot be read, and not
        ``force``.
    OutputPathError
        When ``path`` exists and is not a liaison results file, and not ``force``.
    """
    path = Path(path)
    if not path.exists():
        return False
    if not path.is_file():
        raise OutputPathError(
            f"{path} exists and is not a file; give a results file name (--output), e.g. "
            f"{path / 'results.h5'}"
        )
    found = file_format(path)
    if found != FORMAT_NAME:
        if force:
            return False
        what = "not an HDF5 file" if found is None else f"not a liaison results file ({found!r})"
        if found == "":
            what = "an HDF5 file, but not a liaison results file"
        raise OutputPathError(
            f"{path} exists and is {what}; writing the observability group would replace it: "
            "choose another --output, or pass --force to replace it"
        )
    if force:
        return True
    with open_file(path) as file, guarded(path):
        read = Reader(file, path, required_by=_REQUIRED_BY, optional=OPTIONAL)
        stored_name = text(read.attribute("", "scenario_name", "?"))
        stored_fingerprint = read.attribute("", "scenario_fingerprint", None)
        if stored_fingerprint is not None and scenario_fingerprint is not None:
            same = text(stored_fingerprint) == scenario_fingerprint
            how = (
                f"fingerprint {text(stored_fingerprint)[:12]}..., the scenario given has "
                f"{scenario_fingerprint[:12]}..."
            )
        else:
            same = read.text("scenario/text") == scenario_text
            how = "its scenario text differs from the scenario given"
    if not same:
        raise ResultsFileError(
            f"{path} holds results of scenario {stored_name!r}, not of scenario "
            f"{scenario_name!r} ({how}); its campaign and this observability study would "
            "describe different scenarios: choose another --output, or pass --force to write "
            "the group there anyway"
        )
    return True


def _observability_items(study: ObservabilityStudy) -> tuple[list[_Item], dict[str, dict]]:
    """Return the datasets of the ``observability/`` group, in order, and its subgroups."""
    singular_units, reciprocal_units = _GRAMIAN_UNITS[study.normalisation.value]
    labels = {PER_OBSERVABILITY_STATE: tuple(study.state_units)}
    items: list[_Item] = []

    def add(key: str, data: Any, path: str | None = None) -> None:
        spec = OBSERVABILITY_LAYOUT[key]
        if spec.dtype != "str":
            data = np.asarray(data, dtype=spec.dtype)
        units = spec.units
        if units == PER_NORMALISATION:
            units = singular_units
        elif units == PER_NORMALISATION + " (reciprocal)":
            units = reciprocal_units
        items.append(_Item(path or key, key, data, render_units(units, labels), {}))

    def add_metrics(metrics, template: str, **names: str) -> None:
        for field in GRAMIAN_FIELDS:
            key = template + field
            add(key, getattr(metrics, field), path_for(key, **names))

    add("observability/normalisation", study.normalisation.value)
    add("observability/crlb_prior", study.crlb_prior.value)
    add("observability/spacecraft", study.spacecraft)
    add("observability/state_names", study.state_names)
    add("observability/state_units", study.state_units)
    add("observability/observable_names", study.observable_names)
    add_metrics(study.metrics, "observability/gramian/")
    V, s = study.metrics.right_singular_vectors, study.metrics.singular_values
    add("observability/gramian/matrix", (V * s) @ V.T)
    groups: dict[str, dict] = {}
    for name, metrics in study.metrics_by_observable.items():
        add_metrics(metrics, "observability/by_observable/{observable}/", observable=name)
        groups[path_for("observability/by_observable/{observable}", observable=name)] = {
            "name": name
        }
    local = study.local
    add("observability/local/window_s", local.window_s)
    add("observability/local/step_s", local.step_s)
    add("observability/local/t_start_s", local.t_start_s)
    add("observability/local/n_measurements", local.n_measurements)
    add("observability/local/singular_values", local.singular_values)
    add("observability/local/condition_number", local.condition_number)
    add("observability/local/unobservability_index", local.unobservability_index)
    crlb = study.crlb
    position, velocity = crlb.spacecraft_bounds(len(study.spacecraft))
    add("observability/crlb/t_s", crlb.t_s)
    add("observability/crlb/sigmas", crlb.sigmas)
    add("observability/crlb/position_bound_m", position)
    add("observability/crlb/velocity_bound_m_s", velocity)
    eff = study.effectiveness
    add("observability/effectiveness/t_s", eff.t_s)
    add("observability/effectiveness/instantaneous", eff.instantaneous)
    add("observability/effectiveness/cumulative", eff.cumulative)
    for kind, cumulative in (("instantaneous", False), ("cumulative", True)):
        pos, vel = eff.spacecraft(len(study.spacecraft), cumulative=cumulative)
        add(f"observability/effectiveness/position_{kind}", pos)
        add(f"observability/effectiveness/velocity_{kind}", vel)
    plan = study.tracking
    if plan is not None:
        w = plan.windows
        add("observability/tracking/budget_s", plan.budget_s)
        add("observability/tracking/step_s", plan.step_s)
        add("observability/tracking/day", [x.day for x in w])
        add("observability/tracking/start_s", [x.start_s for x in w])
        add("observability/tracking/stop_s", [x.stop_s for x in w])
        add("observability/tracking/n_measurements", [x.n_measurements for x in w])
        add("observability/tracking/effectiveness", [x.effectiveness for x in w])
        n_sc = len(study.spacecraft)
        add(
            "observability/tracking/position_bound_m",
            np.reshape([x.position_bound_m for x in w], (len(w), n_sc)),
        )
        add(
            "observability/tracking/velocity_bound_m_s",
            np.reshape([x.velocity_bound_m_s for x in w], (len(w), n_sc)),
        )
    return items, groups


def read_observability(path: str | os.PathLike) -> StoredObservability:
    """Read the ``observability/`` group of a results file.

    Raises
    ------
    ResultsFileError
        When the file is missing, not a liaison results file, newer, has no
        ``observability/`` group (:func:`has_observability` tells; run ``liaison
        observability`` on it first), or cannot be read (the message names the dataset).
    """
    path = Path(path)
    with _campaign(path, None) as (root, _):
        if not root.has("observability"):
            raise ResultsFileError(
                f"{path} has no observability/ group; write one with "
                f"'liaison observability --output {path}'"
            )
        read = Reader(
            root.node("observability"),
            path,
            required_by="the observability/ group",
            optional=frozenset(
                key.removeprefix("observability/") for key in OBSERVABILITY_OPTIONAL
            ),
        )
        names: list[str] = []
        read.group.visititems(
            lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None
        )
        datasets: dict[str, Any] = {name: read.value(name) for name in names}

        def need(key: str) -> Any:
            if key not in datasets:
                raise read.missing(key)
            return datasets[key]

        def strings(key: str) -> tuple[str, ...]:
            return tuple(str(v) for v in need(key))

        fingerprint = read.attribute("", "scenario_fingerprint", None)
        return StoredObservability(
            normalisation=str(need("normalisation")),
            crlb_prior=str(need("crlb_prior")),
            state_names=strings("state_names"),
            condition_number=float(need("gramian/condition_number")),
            unobservability_index=float(need("gramian/unobservability_index")),
            singular_values=np.asarray(need("gramian/singular_values"), dtype=np.float64),
            ranking=strings("gramian/ranking"),
            datasets=datasets,
            software_version=text(read.attribute("", "software_version")),
            created_utc=text(read.attribute("", "created")),
            scenario_name=text(read.attribute("", "scenario_name", "")),
            scenario_fingerprint=None if fingerprint is None else text(fingerprint),
        )


def has_observability(path: str | os.PathLike) -> bool:
    """Return True if ``path`` is a liaison results file with an ``observability/`` group.

    Raises
    ------
    ResultsFileError
        When the file is missing, not a liaison results file, or cannot be read: only a
        readable results file without the group gives False.
    """
    path = Path(path)
    with _campaign(path, None) as (read, _):
        return read.has("observability") and isinstance(read.node("observability"), h5py.Group)


# --------------------------------------------------------------------------- reading

#: What a missing dataset of a campaign is required by, for the messages.
_REQUIRED_BY = f"results format version {FORMAT_VERSION}"


@contextlib.contextmanager
def _campaign(path: Path, group: str | None) -> Iterator[tuple[Reader, int]]:
    """Open a results file, check its format and yield a Reader of the campaign's group (the
    root when ``group`` is None) and the format version; every failure is ResultsFileError."""
    with open_file(path) as root, guarded(path):
        read = Reader(root, path, required_by=_REQUIRED_BY, optional=OPTIONAL)
        if group is not None:
            node = read.node(group) if read.has(group) else None
            if not isinstance(node, h5py.Group):
                raise ResultsFileError(
                    f"{path} has no group {group!r}; list a sweep file's cases with "
                    "'liaison sweep FILE --list' or h5ls"
                )
            read = Reader(node, path, required_by=_REQUIRED_BY, optional=OPTIONAL)
        yield read, _check_format(read)


def _check_format(read: Reader) -> int:
    """Return the file's format version; raise ResultsFileError for a foreign or newer file."""
    name = text(read.attribute("", "format", ""))
    if name != FORMAT_NAME:
        raise ResultsFileError(
            f"{read.path} is not a liaison results file (root attribute format={name!r}, "
            f"expected {FORMAT_NAME!r}); give a file written by 'liaison run'"
        )
    version = int(read.attribute("", "format_version"))
    if version > FORMAT_VERSION:
        raise ResultsFileError(
            f"{read.path} has results format version {version}, this liaison reads up to "
            f"{FORMAT_VERSION}; upgrade liaison to read it"
        )
    return version


def _floats(read: Reader, key: str) -> np.ndarray:
    return np.asarray(read.array(key), dtype=np.float64)


def _json(read: Reader, key: str) -> Any:
    try:
        return json.loads(read.text(key))
    except json.JSONDecodeError as error:
        raise read.damaged(key, error) from error


def _read_summary(read: Reader) -> CampaignSummary:
    scalar = read.array

    def spacecraft_summary(prefix: str) -> SpacecraftSummary:
        values = {}
        for field in SPACECRAFT_SUMMARY_FIELDS:
            value = scalar(prefix + field)
            if field == "meets_requirement":
                values[field] = None if value < 0 else bool(value)
            else:
                values[field] = float(value)
        return SpacecraftSummary(**values)

    consistency = {}
    for field, (axes, _, dtype, _) in CONSISTENCY_SUMMARY_FIELDS.items():
        if field == "nees_undefined_fraction" and not read.has(f"summary/consistency/{field}"):
            continue  # a file written before it existed: the default, 0
        value = scalar(f"summary/consistency/{field}")
        if axes == "bound":
            consistency[field] = (float(value[0]), float(value[1]))
        else:
            consistency[field] = {"int64": int, "bool": bool}.get(dtype, float)(value)
    spacecraft = {}
    for key in read.members("summary/spacecraft"):
        prefix = f"summary/spacecraft/{key}"
        spacecraft[text(read.attribute(prefix, "name"))] = spacecraft_summary(prefix + "/")
    bias_error_rms = {}
    for key in read.members("summary/bias_error_rms"):
        item = f"summary/bias_error_rms/{key}"
        bias_error_rms[text(read.attribute(item, "name"))] = float(scalar(item))
    efficiency = {}
    if read.has("summary/filter_efficiency"):  # absent from files written before the CRLB
        for key in read.members("summary/filter_efficiency"):
            prefix = f"summary/filter_efficiency/{key}"
            efficiency[text(read.attribute(prefix, "name"))] = FilterEfficiency(
                **{field: float(scalar(f"{prefix}/{field}")) for field in FILTER_EFFICIENCY_FIELDS}
            )
    crlb_prior = read.text("summary/crlb_prior") if read.has("summary/crlb_prior") else ""
    availability, warnings = _read_availability_and_warnings(read)
    return CampaignSummary(
        after_day=float(scalar("summary/after_day")),
        spacecraft=spacecraft,
        mean=spacecraft_summary(_MEAN_TEMPLATE),
        consistency=ConsistencySummary(**consistency),
        bias_error_rms=bias_error_rms,
        diverged_runs=int(scalar("summary/diverged_runs")),
        filter_efficiency=efficiency,
        crlb_prior=crlb_prior,
        availability=availability,
        warnings=warnings,
    )


def _read_availability_and_warnings(
    read: Reader,
) -> tuple[dict[str, ObservableAvailability], tuple[CampaignWarning, ...]]:
    """The summary's measurement availability and warnings, from ``summary/json`` (files
    written before they existed hold neither: empty)."""
    if not read.has("summary/json"):
        return {}, ()
    try:
        data = json.loads(read.text("summary/json"))
    except ValueError as error:
        raise ResultsFileError(
            f"{read.path}: dataset 'summary/json' is not valid JSON ({error}); the file is "
            "damaged, rerun the campaign that wrote it"
        ) from None

    def loss(item: dict) -> MeasurementLoss:
        return MeasurementLoss(
            epochs=int(item["epochs"]),
            lost_s=float(item["lost_s"]),
            intervals=int(item["intervals"]),
            spans_s=tuple((float(a), float(b)) for a, b in item["spans_s"]),
        )

    try:
        availability = {
            name: ObservableAvailability(
                observable=item["observable"],
                cadence_s=float(item["cadence_s"]),
                scheduled_epochs=int(item["scheduled_epochs"]),
                measured_epochs=int(item["measured_epochs"]),
                **{cause: loss(item[cause]) for cause in _LOSS_CAUSES},
            )
            for name, item in (data.get("availability") or {}).items()
        }
        warnings = tuple(CampaignWarning(**item) for item in data.get("warnings") or ())
    except (KeyError, TypeError, ValueError) as error:
        raise ResultsFileError(
            f"{read.path}: dataset 'summary/json' lacks or garbles the measurement availability "
            f"or warnings ({type(error).__name__}: {error}); rerun the campaign that wrote it"
        ) from None
    return availability, warnings


#: The causes of lost measurements (campaign.result.ObservableAvailability fields).
_LOSS_CAUSES = ("tracking_windows", "occultation", "link_closure")
