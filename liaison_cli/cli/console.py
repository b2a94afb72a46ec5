"""Terminal output: the only module that imports rich. Tables, errors, progress bars."""

from __future__ import annotations

import contextlib
import json
import sys
from collections.abc import Iterator
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from liaison_cli.errors import InputError, LiaisonError, ScenarioError

console = Console(highlight=False)
error_console = Console(stderr=True, highlight=False)


#: Exit codes (``liaison --help`` lists them): success; the command ran but not everything
#: succeeded (runs diverged, sweep cases failed, a computation failed); bad input (scenario,
#: options, files), nothing was run; an internal error (a bug: traceback and a report request);
#: interrupted (128 + SIGINT, as a shell reports it).
EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_BUG, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


@contextlib.contextmanager
def reporting_errors() -> Iterator[None]:
    """Turn LiaisonErrors into red lines and exit codes (2 for bad input, 1 otherwise)."""
    try:
        yield
    except ScenarioError as exc:
        for issue in exc.issues:
            error_console.print(issue.format(), style="red", markup=False, soft_wrap=True)
        if exc.more:
            error_console.print(f"... and {exc.more:,} more", style="red", markup=False)
        n = len(exc.issues) + exc.more
        error_console.print(
            f"{n} problem{'s' if n != 1 else ''} found; nothing was run.", style="red"
        )
        raise typer.Exit(code=2) from None
    except LiaisonError as exc:
        error_console.print(f"error: {exc}", style="red", markup=False, soft_wrap=True)
        raise typer.Exit(code=EXIT_INPUT if isinstance(exc, InputError) else EXIT_FAILED) from None


def print_json(data: Any) -> None:
    """Print one JSON document on stdout (no rich markup, no wrapping)."""
    sys.stdout.write(json.dumps(data, indent=2) + "\n")
    sys.stdout.flush()


def make_table(title: str, columns: list[str]) -> Table:
    """Return an empty rich table with right-aligned numeric columns after the first."""
    table = Table(title=title, title_justify="left")
    for i, col in enumerate(columns):
        table.add_column(col, justify="left" if i == 0 else "right")
    return table


def print_table(table: Table) -> None:
    console.print(table)


def print_note(text: str) -> None:
    console.print(text, markup=False)


@contextlib.contextmanager
def progress_bar(description: str, total: int, *, unit: str = "runs") -> Iterator[Any]:
    """Yield a ``callback(done, total)`` that drives a rich progress bar on stderr.

    The bar is transient and hidden when stderr is not a terminal (CI, pipes, ``--json``).
    """
    progress = _progress(unit)
    with progress:
        task = progress.add_task(description, total=total)

        def callback(done: int, total_: int) -> None:
            progress.update(task, completed=done, total=total_)

        yield callback


class SweepProgress:
    """Callbacks of ``campaign.sweep.run_cases`` driving a rich display: one bar over the
    cases and one bar of runs per case in progress (from :func:`sweep_progress`)."""

    def __init__(self, progress: Any, total_cases: int, runs: dict[str, int]):
        self._progress = progress
        self._runs = runs
        self._overall = progress.add_task("cases", total=total_cases, unit="cases")
        self._tasks: dict[str, Any] = {}

    def start(self, name: str) -> None:
        """A case was handed to a worker."""
        self._tasks[name] = self._progress.add_task(
            f"  {name}", total=self._runs.get(name, 1), unit="runs"
        )

    def runs(self, name: str, done: int, total: int) -> None:
        """A worker reports ``done`` of ``total`` runs of case ``name``."""
        if name in self._tasks:
            self._progress.update(self._tasks[name], completed=done, total=total)

    def finish(self, name: str) -> None:
        """Case ``name`` ended (finished or failed)."""
        task = self._tasks.pop(name, None)
        if task is not None:
            self._progress.remove_task(task)
        self._progress.advance(self._overall)


@contextlib.contextmanager
def sweep_progress(total_cases: int, runs: dict[str, int]) -> Iterator[SweepProgress]:
    """Yield a :class:`SweepProgress` over ``total_cases`` cases (``runs``: case -> runs).

    On stderr, transient, and hidden when stderr is not a terminal (CI, pipes, ``--json``).
    """
    progress = _progress("{task.fields[unit]}")
    with progress:
        yield SweepProgress(progress, total_cases, runs)


def _progress(unit_text: str) -> Any:
    """A transient rich progress bar on stderr, hidden when stderr is not a terminal."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(unit_text),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=error_console,
        transient=True,
        disable=not error_console.is_terminal,
    )
