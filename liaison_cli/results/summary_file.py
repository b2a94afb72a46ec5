"""The ``summary/`` group of a results file: the CampaignSummary's numbers as datasets (plus
one JSON copy of the whole), written and read back without any per-run array."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterator
from typing import Any

from liaison_cli.analysis.crlb import FilterEfficiency
from liaison_cli.campaign.result import (
    CampaignSummary,
    CampaignWarning,
    ConsistencySummary,
    MeasurementLoss,
    ObservableAvailability,
    SpacecraftSummary,
)
from liaison_cli.errors import ResultsFileError
from liaison_cli.results.io import ItemList
from liaison_cli.results.layout import (
    CONSISTENCY_SUMMARY_FIELDS,
    FILTER_EFFICIENCY_FIELDS,
    PER_STATE,
    SPACECRAFT_SUMMARY_FIELDS,
    path_for,
)
from liaison_cli.results.reading import Reader, text

_SPACECRAFT_TEMPLATE = "summary/spacecraft/{spacecraft}/"
_MEAN_TEMPLATE = "summary/mean/"
_BIAS_TEMPLATE = "summary/bias_error_rms/{parameter}"
_EFFICIENCY_TEMPLATE = "summary/filter_efficiency/{spacecraft}/"
#: The causes of lost measurements (campaign.result.ObservableAvailability fields).
_LOSS_CAUSES = ("tracking_windows", "occultation", "link_closure")


def add_summary(
    items: ItemList, summary: CampaignSummary, *, state_units: dict[str, str]
) -> dict[str, dict[str, Any]]:
    """Append the summary's datasets to ``items``; return the groups to create, with attrs.

    Parameters
    ----------
    items : ItemList
        The campaign's datasets so far.
    summary : CampaignSummary
    state_units : dict[str, str]
        Estimated state name -> unit (a parameter's RMS error takes its unit).
    """
    items.add("summary/json", json.dumps(dataclasses.asdict(summary)))
    items.add("summary/after_day", summary.after_day)
    items.add("summary/diverged_runs", summary.diverged_runs)
    groups: dict[str, dict[str, Any]] = {
        "summary/spacecraft": {},
        "summary/mean": {},
        "summary/bias_error_rms": {},
    }
    for name, sc_summary in summary.spacecraft.items():
        prefix = path_for(_SPACECRAFT_TEMPLATE, spacecraft=name)
        groups[prefix.rstrip("/")] = {"name": name}
        for field, value in _spacecraft_values(sc_summary):
            items.add(_SPACECRAFT_TEMPLATE + field, value, prefix + field)
    for field, value in _spacecraft_values(summary.mean):
        items.add(_MEAN_TEMPLATE + field, value)
    for field in CONSISTENCY_SUMMARY_FIELDS:
        items.add(f"summary/consistency/{field}", getattr(summary.consistency, field))
    for name, value in summary.bias_error_rms.items():
        # a parameter's own unit, when the campaign estimated it under this name
        units = state_units.get(name, PER_STATE)
        items.add(_BIAS_TEMPLATE, value, path_for(_BIAS_TEMPLATE, parameter=name), name=name)
        items[-1] = dataclasses.replace(items[-1], units=units)
    if summary.crlb_prior:
        items.add("summary/crlb_prior", summary.crlb_prior)
    if summary.filter_efficiency:
        groups["summary/filter_efficiency"] = {}
    for name, efficiency in summary.filter_efficiency.items():
        prefix = path_for(_EFFICIENCY_TEMPLATE, spacecraft=name)
        groups[prefix.rstrip("/")] = {"name": name}
        for field in FILTER_EFFICIENCY_FIELDS:
            items.add(_EFFICIENCY_TEMPLATE + field, getattr(efficiency, field), prefix + field)
    return groups


def _spacecraft_values(summary: SpacecraftSummary) -> Iterator[tuple[str, Any]]:
    for field in SPACECRAFT_SUMMARY_FIELDS:
        value = getattr(summary, field)
        if field == "meets_requirement":
            value = -1 if value is None else int(bool(value))
        yield field, value


def read_summary_group(read: Reader) -> CampaignSummary:
    """Return the CampaignSummary stored below the campaign group ``read`` reads."""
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
