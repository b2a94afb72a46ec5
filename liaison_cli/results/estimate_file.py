"""The file `liaison estimate` writes: one filter run on imported tracking data.

Root ``format = "liaison_estimate"`` (:data:`ESTIMATE_FORMAT_NAME`), version 1; groups
``scenario/`` (text, resolved parameters, as a campaign file's) and ``estimate/``
(:data:`ESTIMATE_LAYOUT`: every dataset with ``units``, ``axes``, ``frame``, ``description``
and, for states and epochs, ``epoch`` attributes; every axis an HDF5 dimension scale,
results/dimensions.py). Written atomically (results/atomic.py): a failure leaves no file.
docs/design/estimation-import.md describes it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from liaison_cli.campaign.estimate import EstimateResult
from liaison_cli.results.io import ItemList, atomic_write, json_text, utc_timestamp
from liaison_cli.results.layout import (
    IN_STATE_FRAME,
    LAYOUT,
    NO_FRAME,
    DatasetSpec,
    StateReference,
)
from liaison_cli.results.reading import Reader, file_format, guarded, open_file

ESTIMATE_FORMAT_NAME = "liaison_estimate"
ESTIMATE_FORMAT_VERSION = 1
PER_ESTIMATE_STATE = "see estimate/state_units"
PER_ESTIMATE_OBSERVABLE = "see estimate/observable_units"
#: The per-spacecraft summary's keys (``liaison estimate --json``) and their table headings.
FINAL_COLUMNS = (
    ("position_sigma_final_m", "position 1-sigma (m)"),
    ("velocity_sigma_final_m_s", "velocity 1-sigma (m/s)"),
    ("position_error_final_m", "position error (m)"),
    ("velocity_error_final_m_s", "velocity error (m/s)"),
)


def final_cells(row: dict[str, float | None]) -> list[str]:
    """A spacecraft's summary ``row`` as table cells: 4 significant digits, ``n/a`` where
    there is no value (errors without a truth)."""
    return ["n/a" if row[k] is None else f"{row[k]:.4g}" for k, _ in FINAL_COLUMNS]


_S, _O = PER_ESTIMATE_STATE, PER_ESTIMATE_OBSERVABLE


def _spec(axes, units, description, dtype="float64", frame=NO_FRAME, epoch=False) -> DatasetSpec:
    return DatasetSpec(axes, units, frame, description, dtype, epoch or frame != NO_FRAME)


#: Dataset path -> what it holds (``errors`` and ``truth`` only when the scenario holds the
#: truth).
ESTIMATE_LAYOUT: dict[str, DatasetSpec] = {
    "scenario/text": LAYOUT["scenario/text"],
    "scenario/resolved": LAYOUT["scenario/resolved"],
    "estimate/t_s": _spec("time", "s", "filter epochs, s past the epoch (TDB)", epoch=True),
    "estimate/measurement_t_s": _spec(
        "measurement_time", "s", "measurement epochs (t_s without the a-priori one)",
        epoch=True,
    ),
    "estimate/spacecraft": _spec("spacecraft", "1", "spacecraft names", "str"),
    "estimate/state_names": _spec("state", "1", "state names", "str"),
    "estimate/state_units": _spec("state", "1", "unit of each state", "str"),
    "estimate/observable_names": _spec("observable", "1", "observable names", "str"),
    "estimate/observable_units": _spec("observable", "1", "unit of each observable", "str"),
    "estimate/states": _spec(
        "time,state", _S, "estimate after each epoch's updates", frame=IN_STATE_FRAME
    ),
    "estimate/sigmas": _spec(
        "time,state", _S, "1-sigma of the estimate, sqrt(diag P)", frame=IN_STATE_FRAME
    ),
    "estimate/errors": _spec(
        "time,state", _S, "estimate minus the scenario's truth", frame=IN_STATE_FRAME
    ),
    "estimate/truth": _spec(
        "spacecraft,time,component", "see estimate/state_units (m, m/s)",
        "the scenario's truth states", frame=IN_STATE_FRAME,
    ),
    "estimate/measurements": _spec(
        "measurement_time,observable", _O, "tracking data as filtered (NaN: none)"
    ),
    "estimate/measurement_sigma": _spec(
        "measurement_time,observable", _O, "their 1-sigma noise (NaN: none)"
    ),
    "estimate/prefit_residuals": _spec(
        "measurement_time,observable", _O, "measurement minus prediction (innovation)"
    ),
    "estimate/postfit_residuals": _spec(
        "measurement_time,observable", _O, "measurement minus its model at the updated estimate"
    ),
    "estimate/nis": _spec(
        "measurement_time,observable", "1", "normalised innovation squared (NaN: not used)"
    ),
    "estimate/edited": _spec(
        "measurement_time,observable", "1", "rejected by residual editing", "bool"
    ),
    "estimate/summary": _spec(
        "scalar", "1", "JSON: final 1-sigma and errors per spacecraft, residual counts", "str"
    ),
}  # fmt: skip


def write_estimate(
    path: str | os.PathLike,
    result: EstimateResult,
    *,
    scenario_name: str,
    scenario_text: str,
    resolved_parameters: dict,
    software_version: str,
    state_reference: StateReference,
    inputs: dict[str, Any],
) -> Path:
    """Write ``result`` to ``path`` atomically; ``inputs`` (the TDM and OPM files, the edit
    threshold) go into the ``estimate`` group's attributes. Returns ``path``."""
    path = Path(path)
    labels = {_S: result.state_units, _O: result.observable_units}
    items = ItemList(ESTIMATE_LAYOUT, labels=labels, reference=state_reference)
    items.add("scenario/text", scenario_text)
    items.add("scenario/resolved", json_text(resolved_parameters))
    for key, value in (
        ("t_s", result.t_s),
        ("measurement_t_s", result.measurement_t_s),
        ("spacecraft", result.spacecraft),
        ("state_names", result.state_names),
        ("state_units", result.state_units),
        ("observable_names", result.observable_names),
        ("observable_units", result.observable_units),
        ("states", result.estimates),
        ("sigmas", result.sigmas),
        ("errors", result.errors),
        ("truth", result.truth_states),
        ("measurements", result.measurements),
        ("measurement_sigma", result.measurement_sigma),
        ("prefit_residuals", result.prefit),
        ("postfit_residuals", result.postfit),
        ("nis", result.nis),
        ("edited", result.edited),
    ):
        if value is not None:
            items.add(f"estimate/{key}", value)
    items.add("estimate/summary", json_text(summary_of(result)))
    created = utc_timestamp()
    root = {
        "format": ESTIMATE_FORMAT_NAME,
        "format_version": ESTIMATE_FORMAT_VERSION,
        "software_version": software_version,
        "created": created,
        "scenario_name": scenario_name,
    }
    group = {
        "status": int(result.status),
        "fail_epoch": int(result.fail_epoch),
        "residual_edit_sigma": float(result.edit_sigma),
        **{k: str(v) for k, v in inputs.items()},
    }
    atomic_write(path, root, items, {"estimate": group})
    return path


def summary_of(result: EstimateResult) -> dict[str, Any]:
    """The structure ``liaison estimate --json`` prints (issue 13 item 4)."""
    return {"spacecraft": result.spacecraft_summary(), "residuals": result.residual_summary()}


@dataclass(frozen=True, slots=True, kw_only=True)
class StoredEstimate:
    """An estimate file read back: the arrays by their ``estimate/`` names, the summary."""

    arrays: dict[str, Any]
    summary: dict[str, Any]
    status: int


def is_estimate_file(path: str | os.PathLike) -> bool:
    return file_format(path) == ESTIMATE_FORMAT_NAME


def read_estimate(path: str | os.PathLike) -> StoredEstimate:
    """Read an estimate file; a missing or damaged dataset is a ResultsFileError naming it."""
    import json

    path = Path(path)
    with guarded(path), open_file(path, what="estimate file", writer="'liaison estimate'") as f:
        read = Reader(f, path, required_by=f"estimate format version {ESTIMATE_FORMAT_VERSION}")
        arrays = {}
        for key, spec in ESTIMATE_LAYOUT.items():
            if not key.startswith("estimate/") or key == "estimate/summary":
                continue
            name = key.partition("/")[2]
            if not read.has(key):
                if name in ("errors", "truth"):
                    continue
                raise read.missing(key)
            arrays[name] = read.strings(key) if spec.dtype == "str" else np.asarray(read.array(key))
        summary = json.loads(read.text("estimate/summary"))
        status = int(read.attribute("estimate", "status"))
    return StoredEstimate(arrays=arrays, summary=summary, status=status)


__all__ = [
    "ESTIMATE_FORMAT_NAME",
    "ESTIMATE_LAYOUT",
    "StoredEstimate",
    "is_estimate_file",
    "read_estimate",
    "summary_of",
    "write_estimate",
]
