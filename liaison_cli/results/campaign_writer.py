"""Write a campaign's results file as its runs come: the layout first, then the runs chunk by
chunk into datasets created whole, then the statistics; renamed into place only when complete.

``liaison run`` streams a campaign through :class:`CampaignWriter` (it is the campaign's
``RunSink``), so that no process ever holds every run's series; :func:`write_campaign
<liaison_cli.results.campaign_file.write_campaign>` writes a campaign held in memory through the
same writer, as one chunk. The two files are the same, byte for byte apart from the ``created``
attribute and HDF5's own bookkeeping: chunking and compression depend on a dataset's whole
shape, and the float32 rounding of a value does not depend on its neighbours.

A chunk's runs are converted to their stored form (thinned, rounded to float32: copies) as
:meth:`CampaignWriter.add` is called and written by one background thread while the campaign
filters the next chunk (the filter kernel releases the GIL): the gzip of the per-measurement
series, most of the writer's time, then costs the campaign little wall time on a machine with
a second core (docs/design/streaming.md). One chunk at most is in flight: ``add`` waits for
the previous chunk's write (and raises its error) before it converts the next.
"""

from __future__ import annotations

import contextlib
import math
import os
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from liaison_cli.campaign.result import STATUS_NAMES, CampaignLayout, CampaignResult, RunChunk
from liaison_cli.results import io
from liaison_cli.results.atomic import HDF5_LOCKING, atomic_output
from liaison_cli.results.dimensions import attach_dimension_scales
from liaison_cli.results.io import (
    DEFAULT_SIGNIFICANT_BITS,
    FLOAT32_BITS,
    ItemList,
    json_text,
    require_group,
    seed_attribute,
    stored_epoch_index,
    utc_timestamp,
)
from liaison_cli.results.layout import (
    COMPONENT_NAMES,
    COMPONENT_UNITS,
    DIMENSIONS,
    FORMAT_NAME,
    FORMAT_VERSION,
    LAYOUT,
    PER_COMPONENT,
    PER_MODEL_PARAMETER,
    PER_OBSERVABLE,
    PER_STATE,
    PER_STATE_PRODUCT,
    STATUS_CODES_ATTR,
    STATUS_NAMES_ATTR,
    StateReference,
    axis_lengths,
    shape_problems,
)
from liaison_cli.results.summary_file import add_summary

#: Field of CampaignLayout / RunChunk -> the dataset that stores it (the shape checks' names).
LAYOUT_DATASETS = {
    "t_s": "time/t_s",
    "measurement_t_s": "time/measurement_t_s",
    "spacecraft": "truth/spacecraft",
    "truth_states": "truth/states",
    "state_names": "estimation/state_names",
    "state_units": "estimation/state_units",
    "observable_names": "measurements/observable_names",
    "observable_units": "measurements/observable_units",
    "measurement_sigma": "measurements/sigma",
    "parameter_names": "measurements/parameter_names",
    "parameter_units": "measurements/parameter_units",
    "parameter_strategies": "measurements/parameter_strategies",
}
#: Per-run field -> (dataset, thinned to the stored epochs); in file order.
RUN_DATASETS = {
    "errors": ("estimation/errors", True),
    "sigmas": ("estimation/sigmas", True),
    "nees": ("estimation/nees", True),
    "covariance": ("estimation/covariance", True),
    "measurement_values": ("measurements/values", False),
    "residuals": ("measurements/residuals", False),
    "nis": ("measurements/nis", False),
    "true_bias": ("measurements/true_bias", False),
    "true_parameters": ("measurements/true_parameters", False),
    "status": ("runs/status", False),
    "fail_epoch": ("runs/fail_epoch", False),
}


class CampaignWriter:
    """A results file written as a campaign runs (a ``RunSink``: ``start``, then ``add`` each
    chunk in run order, then :meth:`finish` with the campaign's result).

    Use as a context manager: the file is written to a locked temporary beside ``path``
    (results/atomic.py) and renamed to ``path`` when the block ends after :meth:`finish`; on
    any exception (or a block left without finishing) the temporary is removed, so ``path``
    keeps its previous content.

    Parameters
    ----------
    path, scenario_text, resolved_parameters, software_version, store_every_s,
    significant_bits, scenario_fingerprint, state_reference
        As :func:`~liaison_cli.results.campaign_file.write_campaign`.

    Raises
    ------
    ValueError
        When ``store_every_s`` is not positive, ``significant_bits`` is out of range, the
        layout's or a chunk's arrays disagree in shape, or chunks skip or repeat runs.
    TypeError
        When ``resolved_parameters`` holds a value JSON cannot represent.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        scenario_text: str,
        resolved_parameters: dict,
        software_version: str,
        store_every_s: float | None = 1800.0,
        significant_bits: int | None = DEFAULT_SIGNIFICANT_BITS,
        scenario_fingerprint: str | None = None,
        state_reference: StateReference | None = None,
    ):
        if store_every_s is not None and not (math.isfinite(store_every_s) and store_every_s > 0):
            raise ValueError(
                f"store_every_s must be a positive number of seconds or None (every epoch), "
                f"got {store_every_s!r}"
            )
        if significant_bits is not None and not 1 <= significant_bits <= FLOAT32_BITS:
            raise ValueError(
                f"significant_bits must be 1 to {FLOAT32_BITS} (float32) or None (float64), "
                f"got {significant_bits!r}"
            )
        self.path = Path(path)
        self._scenario_text = scenario_text
        self._resolved = json_text(resolved_parameters)  # a TypeError now, before any file
        self._software_version = software_version
        self.store_every_s = store_every_s
        self._significant_bits = significant_bits
        self._fingerprint = scenario_fingerprint
        self._reference = state_reference or StateReference.from_resolved(resolved_parameters)
        self._stack: contextlib.ExitStack | None = None
        self._file: h5py.File | None = None
        self._layout: CampaignLayout | None = None
        self._items: ItemList | None = None
        self._groups: dict[str, dict[str, Any]] = {}
        self._fixed_shapes: dict[str, tuple[int, ...]] = {}
        self._index = np.zeros(0, dtype=np.int64)
        self._runs_written = 0
        self._finished = False
        self._thread: ThreadPoolExecutor | None = None
        self._pending: Future | None = None

    # ------------------------------------------------------------------ context

    def __enter__(self) -> CampaignWriter:
        stack = contextlib.ExitStack()
        temporary = stack.enter_context(atomic_output(self.path))
        try:
            self._file = stack.enter_context(
                h5py.File(temporary, "w", track_order=True, locking=HDF5_LOCKING)
            )
        except BaseException:
            stack.close()
            raise
        self._stack = stack
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        stack, self._stack = self._stack, None
        if stack is None:
            return False
        try:  # no write may still run when the file closes (or its temporary is removed)
            self._drain()
        except BaseException as error:
            if exc_type is None:  # a chunk's write failed after the last add(): no file
                stack.__exit__(type(error), error, error.__traceback__)
                raise
        finally:
            if self._thread is not None:
                self._thread.shutdown(wait=True)
                self._thread = None
        if exc_type is None and not self._finished:
            error = RuntimeError(
                f"the results writer of {self.path} was closed before finish(): nothing written"
            )
            stack.__exit__(RuntimeError, error, None)  # removes the temporary
            raise error
        return bool(stack.__exit__(exc_type, exc, tb))

    # ------------------------------------------------------------------ RunSink

    def start(self, layout: CampaignLayout) -> None:
        """Write the campaign's layout and create its per-run datasets (every run's size)."""
        if self._file is None:
            raise RuntimeError("CampaignWriter.start() outside its 'with' block")
        if self._layout is not None:
            raise RuntimeError(f"the results writer of {self.path} was started twice")
        self._layout = layout
        self._fixed_shapes = _layout_shapes(layout)
        problems = shape_problems(
            self._fixed_shapes | _run_shapes(layout, layout.n_runs),
            LAYOUT,
            DIMENSIONS,
            names={key: field for field, key in LAYOUT_DATASETS.items()},
        )
        if layout.n_runs < 1:
            problems.append(f"n_runs is {layout.n_runs}, expected at least 1")
        if len(layout.t_s) > 1 and not np.all(np.diff(np.asarray(layout.t_s, float)) > 0):
            problems.append("t_s is not strictly increasing")
        if problems:
            raise ValueError(
                "cannot write the campaign, its arrays disagree (CampaignResult docstring "
                "gives the axes): " + "; ".join(problems)
            )
        self._index = stored_epoch_index(layout.t_s, self.store_every_s)
        items = ItemList(
            LAYOUT,
            labels={
                PER_STATE: tuple(layout.state_units),
                PER_STATE_PRODUCT: tuple(layout.state_units),
                PER_OBSERVABLE: tuple(layout.observable_units),
                PER_COMPONENT: COMPONENT_UNITS,
                PER_MODEL_PARAMETER: tuple(layout.parameter_units),
            },
            reference=self._reference,
            significant_bits=self._significant_bits,
        )
        self._items = items
        self._add_layout(items, layout)
        file = self._file
        file.attrs.update(self._root_attributes(layout))
        for item in items:
            io.write_dataset(file, item)  # through the module: the one seam tests patch

    def add(self, chunk: RunChunk) -> None:
        """Write runs ``chunk.first_run .. chunk.stop - 1`` (the next ones): their stored form
        is made now (the chunk's arrays may be reused once this returns) and written by the
        writer's thread; the previous chunk's write is waited for first, and its error raised
        here."""
        layout = self._layout
        if layout is None or self._items is None:
            raise RuntimeError("CampaignWriter.add() before start()")
        if chunk.first_run != self._runs_written or chunk.stop > layout.n_runs:
            raise ValueError(
                f"chunk of runs {chunk.first_run} to {chunk.stop - 1} after {self._runs_written} "
                f"of {layout.n_runs} runs written; give the chunks in run order"
            )
        shapes = {
            key: np.shape(value)
            for field, (key, _) in RUN_DATASETS.items()
            if _has(layout, field) and (value := getattr(chunk, field)) is not None
        }
        missing = [
            f for f, (key, _) in RUN_DATASETS.items() if _has(layout, f) and key not in shapes
        ]
        names = {key: field for field, (key, _) in RUN_DATASETS.items()}
        names["estimation/covariance"] = "full_covariance"  # write_campaign's name for it
        problems = shape_problems(self._fixed_shapes | shapes, LAYOUT, DIMENSIONS, names=names)
        if missing:
            problems.append(f"the chunk lacks {', '.join(missing)}")
        if problems:
            raise ValueError(f"cannot write runs {chunk.first_run}..: " + "; ".join(problems))
        runs = slice(chunk.first_run, chunk.stop)
        self._drain()  # first: one chunk's stored copies in memory at a time
        stored = []
        for field, (key, thinned) in RUN_DATASETS.items():
            if not _has(layout, field):
                continue
            values = np.asarray(getattr(chunk, field))
            if thinned:
                values = values[:, self._index]
            data = np.asarray(self._items.stored(key, values))
            if np.may_share_memory(data, getattr(chunk, field)):
                data = data.copy()  # the campaign reuses its buffers for the next chunk
            stored.append((key, data))
        if self._thread is None:
            self._thread = ThreadPoolExecutor(1, thread_name_prefix="liaison-results-writer")
        self._pending = self._thread.submit(self._write_runs, runs, stored)
        self._runs_written = chunk.stop

    def finish(self, result: CampaignResult) -> None:
        """Write what the campaign computed after its runs (the bound, the statistics, its
        wall time) and the dimension scales; the file is complete when the block ends."""
        layout, items = self._layout, self._items
        if layout is None or items is None:
            raise RuntimeError("CampaignWriter.finish() before start()")
        if self._runs_written != layout.n_runs or result.n_runs != layout.n_runs:
            raise ValueError(
                f"{self._runs_written} of {layout.n_runs} runs written and a result of "
                f"{result.n_runs} runs: the file would be incomplete"
            )
        self._drain()
        first_new = len(items)
        if result.crlb_sigmas is not None:
            crlb = np.asarray(result.crlb_sigmas)
            problems = shape_problems(
                self._fixed_shapes | {"estimation/crlb_sigmas": crlb.shape}, LAYOUT, DIMENSIONS
            )
            if problems:
                raise ValueError("cannot write the campaign: " + "; ".join(problems))
            items.add("estimation/crlb_sigmas", crlb[self._index])
        items.add("run/elapsed_s", float(result.elapsed_s))
        state_units = dict(zip(layout.state_names, layout.state_units, strict=True))
        self._groups.update(add_summary(items, result.summary, state_units=state_units))
        file = self._file
        for item in items[first_new:]:
            io.write_dataset(file, item)  # through the module: the one seam tests patch
        for group_path, attrs in self._groups.items():  # after the datasets: file order
            group = require_group(file, group_path)
            for key, value in attrs.items():
                group.attrs[key] = value
        groups_written = {item.path.rpartition("/")[0] for item in items}
        for top in sorted({g.split("/")[0] for g in groups_written if g}):
            attach_dimension_scales(file[top])
        self._finished = True

    # ------------------------------------------------------------------ helpers

    def _write_runs(self, runs: slice, stored: list[tuple[str, np.ndarray]]) -> None:
        """Write one chunk's stored arrays (the background thread's task)."""
        for key, data in stored:
            self._file[key][runs] = data

    def _drain(self) -> None:
        """Wait for the chunk in flight, if any, and raise its write's error."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.result()

    def _root_attributes(self, layout: CampaignLayout) -> dict[str, Any]:
        attrs = {
            "format": FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "software_version": self._software_version,
            "created": utc_timestamp(),
            "scenario_name": layout.scenario_name,
            "seed": seed_attribute(layout.seed),
            "n_runs": layout.n_runs,
            "bias_strategy": layout.bias_strategy,
            # 0 means every epoch: an HDF5 attribute cannot hold None.
            "store_every_s": 0.0 if self.store_every_s is None else float(self.store_every_s),
        }
        if self._fingerprint is not None:
            attrs["scenario_fingerprint"] = str(self._fingerprint)
        return attrs

    def _add_layout(self, items: ItemList, layout: CampaignLayout) -> None:
        """Append the layout's datasets and the per-run placeholders, in file order."""
        index, R = self._index, layout.n_runs
        run_shapes = _run_shapes(layout, R, stored_epochs=index.size)

        def per_run(field: str) -> None:
            if _has(layout, field):
                key = RUN_DATASETS[field][0]
                items.add(key, items.placeholder(key, run_shapes[key]), **_run_attrs(key))

        items.add("scenario/text", self._scenario_text)
        items.add("scenario/resolved", self._resolved)
        items.add("time/t_s", np.asarray(layout.t_s)[index])
        items.add("time/stored_index", index)
        items.add("time/measurement_t_s", layout.measurement_t_s)
        items.add("truth/spacecraft", layout.spacecraft)
        items.add("truth/component_names", COMPONENT_NAMES)
        items.add("truth/component_units", COMPONENT_UNITS)
        items.add("truth/states", np.asarray(layout.truth_states)[:, index])
        items.add("estimation/state_names", layout.state_names)
        items.add("estimation/state_units", layout.state_units)
        for field in ("errors", "sigmas", "nees", "covariance"):
            per_run(field)
        items.add("measurements/observable_names", layout.observable_names)
        items.add("measurements/observable_units", layout.observable_units)
        for field in ("measurement_values", "residuals", "nis"):
            per_run(field)
        items.add("measurements/sigma", layout.measurement_sigma)
        per_run("true_bias")
        if layout.parameter_names:
            items.add("measurements/parameter_names", layout.parameter_names)
            items.add("measurements/parameter_units", layout.parameter_units)
            items.add("measurements/parameter_strategies", layout.parameter_strategies)
            per_run("true_parameters")
        per_run("status")
        per_run("fail_epoch")


def _run_attrs(key: str) -> dict[str, Any]:
    """The attributes of a per-run dataset beyond its layout's (the status code table)."""
    if key != "runs/status":
        return {}
    codes = sorted(STATUS_NAMES)
    return {
        STATUS_CODES_ATTR: np.asarray(codes, dtype=np.int8),
        STATUS_NAMES_ATTR: [STATUS_NAMES[code] for code in codes],
    }


def _layout_shapes(layout: CampaignLayout) -> dict[str, tuple[int, ...]]:
    """Dataset -> shape of the layout's arrays, on the campaign's full epoch grid."""
    shapes = {key: np.shape(getattr(layout, field)) for field, key in LAYOUT_DATASETS.items()}
    shapes["truth/component_names"] = (len(COMPONENT_NAMES),)
    if not layout.parameter_names:
        for key in ("parameter_names", "parameter_units", "parameter_strategies"):
            shapes.pop(LAYOUT_DATASETS[key])
    return shapes


def _has(layout: CampaignLayout, field: str) -> bool:
    """Whether the chunks of ``layout`` carry per-run ``field`` (a key of RUN_DATASETS)."""
    if field == "covariance":
        return layout.with_covariance
    if field == "measurement_values":
        return layout.with_measurement_values
    if field == "true_parameters":
        return bool(layout.parameter_names)
    return True


def _run_shapes(
    layout: CampaignLayout, n_runs: int, *, stored_epochs: int | None = None
) -> dict[str, tuple[int, ...]]:
    """Dataset -> shape of the per-run datasets of ``n_runs`` runs (the filter epochs thinned
    to ``stored_epochs`` when given), from their LAYOUT axes and the layout's lengths."""
    lengths = axis_lengths(_layout_shapes(layout), DIMENSIONS) | {"run": int(n_runs)}
    if stored_epochs is not None:
        lengths["time"] = int(stored_epochs)
    return {
        key: tuple(lengths[axis] for axis in LAYOUT[key].axis_names)
        for field, (key, _) in RUN_DATASETS.items()
        if _has(layout, field)
    }
