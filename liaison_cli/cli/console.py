"""Terminal output: the only module that imports rich. Tables, errors, progress bars."""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from liaison_cli.errors import InputError, LiaisonError, ScenarioError


def _hide_flag_metavars() -> None:
    """Show no value placeholder for flags in --help. typer 0.2x renders ``--json`` as
    ``--json <bool>``, as if the flag took a value (issue 10); earlier typers showed none."""
    from typer import core

    option = getattr(core, "TyperOption", None)
    original = getattr(option, "display_type_rich", None)
    if original is None or getattr(original, "_liaison_flags_bare", False):
        return

    def display_type_rich(self: Any, ctx: Any) -> str | None:
        if getattr(self, "is_flag", False) and self.metavar is None:
            return None
        return original(self, ctx)

    display_type_rich._liaison_flags_bare = True  # type: ignore[attr-defined]
    option.display_type_rich = display_type_rich


_hide_flag_metavars()

console = Console(highlight=False)
error_console = Console(stderr=True, highlight=False)


#: Click's base of usage errors (typer vendors click from 0.2x on, and re-exports only some of
#: its exceptions): BadParameter derives from it in every version.
CLICK_EXCEPTION = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")

#: Exit codes (``liaison --help`` lists them): success; the command ran but not everything
#: succeeded (runs diverged, sweep cases failed, a computation failed); bad input (scenario,
#: options, files), nothing was run; an internal error (a bug: traceback and a report request);
#: interrupted (128 + SIGINT, as a shell reports it).
EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_BUG, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def report_bug() -> None:
    """Print the exception being handled with its traceback, and how to report it: an error
    that is not a LiaisonError is a bug in liaison, never the user's input."""
    import traceback

    from liaison_cli import __version__

    traceback.print_exc()
    print(
        f"internal error in liaison {__version__} (a bug, not a problem with your input): "
        "please report it to the liaison developers with the command, the scenario file and "
        "the traceback above.",
        file=sys.stderr,
    )


@contextlib.contextmanager
def reporting_errors() -> Iterator[None]:
    """Turn LiaisonErrors into red lines and exit codes (2 for bad input, 1 otherwise); any
    other exception is a bug (report_bug, exit 3)."""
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
    except (typer.Exit, typer.Abort, CLICK_EXCEPTION):
        raise  # typer's own control flow (Exit is a RuntimeError)
    except Exception:
        report_bug()
        raise typer.Exit(code=EXIT_BUG) from None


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


def print_error(text: str) -> None:
    """One ``error:`` line on stderr (a result that is not a success, e.g. diverged runs)."""
    error_console.print(f"error: {text}", style="red", markup=False, soft_wrap=True)


def print_warning(text: str) -> None:
    """One ``warning:`` line on stderr (the results are written, but look at them)."""
    error_console.print(f"warning: {text}", style="yellow", markup=False, soft_wrap=True)


#: Off a terminal, a long stage reports its progress at most this often, s.
_LOG_EVERY_S = 10.0


def _log(text: str) -> None:
    """One progress line on stderr, off a terminal (CI logs, pipes)."""
    error_console.print(f"[liaison] {text}", markup=False, highlight=False, soft_wrap=True)


@contextlib.contextmanager
def stage(description: str) -> Iterator[None]:
    """Report a stage of work without a count (compiling, writing, drawing) on stderr: a
    transient spinner on a terminal, else one line when it starts."""
    if error_console.is_terminal:
        with error_console.status(description, spinner="dots"):
            yield
        return
    _log(f"{description} ...")
    yield


class _BarProgress:
    """``callback(done, total)`` and ``stage(description)`` on a rich progress bar."""

    def __init__(self, progress: Any, task: Any, description: str):
        self._progress, self._task, self._description = progress, task, description

    def __call__(self, done: int, total: int) -> None:
        self._progress.update(self._task, completed=done, total=total)

    def stage(self, name: str) -> None:
        self._progress.update(self._task, description=f"{self._description}: {name}")


class _LogProgress:
    """The same off a terminal: a line per stage, a line at most every 10 s within one."""

    def __init__(self, description: str, total: int, unit: str):
        self._description, self._unit = description, unit
        self.start = self._last = time.perf_counter()
        self.done, self.total = 0, total

    def __call__(self, done: int, total: int) -> None:
        self.done, self.total = done, total
        now = time.perf_counter()
        if now - self._last >= _LOG_EVERY_S and done < total:
            self._last = now
            _log(f"{self._description}: {done}/{total} {self._unit}, {now - self.start:.0f} s")

    def stage(self, name: str) -> None:
        self._last = time.perf_counter()
        _log(f"{self._description}: {name} ({self._last - self.start:.0f} s)")


@contextlib.contextmanager
def progress_bar(description: str, total: int, *, unit: str = "runs") -> Iterator[Any]:
    """Yield a ``callback(done, total)`` that reports progress on stderr, with a
    ``callback.stage(name)`` for the stages of the work (e.g. run_campaign's ``on_stage``).

    A transient rich progress bar on a terminal; otherwise (CI, pipes) one line when the work
    starts, one per stage, a line at most every 10 s within a stage, and one when it ends,
    with the elapsed time.
    """
    if error_console.is_terminal:
        progress = _progress(unit)
        with progress:
            yield _BarProgress(progress, progress.add_task(description, total=total), description)
        return
    _log(f"{description}: {total} {unit} ...")
    log = _LogProgress(description, total, unit)
    yield log
    elapsed = time.perf_counter() - log.start
    _log(f"{description}: {log.done}/{log.total} {unit} in {elapsed:.1f} s")


@contextlib.contextmanager
def interrupts_kept() -> Iterator[Callable[[], None]]:
    """Yield a ``check()`` that raises KeyboardInterrupt if Ctrl-C (SIGINT) came during the
    block, to be called between steps of long work (after each chunk of runs).

    Python raises KeyboardInterrupt wherever the interpreter happens to be when the signal is
    handled; inside a destructor (an h5py object freed, "Exception ignored in ...") it is
    printed and dropped, and a run would go on to its end and exit 0. The handler here also
    remembers the interrupt, so the next ``check()`` raises it again. Off the main thread
    (signals go to the main thread only) ``check()`` does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: None
        return
    interrupted = threading.Event()

    def handler(signum, frame):
        interrupted.set()
        raise KeyboardInterrupt

    def check() -> None:
        if interrupted.is_set():
            raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield check
    finally:
        signal.signal(signal.SIGINT, previous)


def announce_compilation() -> None:
    """Say so before the first run of an installation compiles the numba kernels (a minute of
    silence otherwise; docs/design/numba.md)."""
    from liaison_cli.cli.kernels import kernels_need_compiling

    if kernels_need_compiling():
        message = "compiling the numba kernels (once per installation, about two minutes)"
        if error_console.is_terminal:
            error_console.print(message, style="dim", markup=False)
        else:
            _log(message)


class SweepProgress:
    """Callbacks of ``campaign.sweep.run_cases`` driving a rich display: one bar over the
    cases (with the workers, the cases running and those failed) and one bar of runs per case
    in progress (from :func:`sweep_progress`); the same for every executor."""

    def __init__(self, progress: Any, total_cases: int, runs: dict[str, int]):
        self._progress = progress
        self._runs = runs
        self._overall = progress.add_task("cases", total=total_cases, unit="cases")
        self._tasks: dict[str, Any] = {}
        self._lanes: int | None = None
        self._failed = 0

    def _describe(self) -> None:
        workers = "" if self._lanes is None else f"{self._lanes} worker(s), "
        self._progress.update(
            self._overall,
            description=f"cases ({workers}{len(self._tasks)} running, {self._failed} failed)",
        )

    def lanes(self, n: int) -> None:
        """The sweep runs on ``n`` workers (again when that changes: Dask)."""
        self._lanes = n
        self._describe()

    def start(self, name: str) -> None:
        """A case was handed to a worker (again after its worker died: its runs restart)."""
        task = self._tasks.pop(name, None)
        if task is not None:
            self._progress.remove_task(task)
        self._tasks[name] = self._progress.add_task(
            f"  {name}", total=self._runs.get(name, 1), unit="runs"
        )
        self._describe()

    def runs(self, name: str, done: int, total: int) -> None:
        """A worker reports ``done`` of ``total`` runs of case ``name``."""
        if name in self._tasks:
            self._progress.update(self._tasks[name], completed=done, total=total)

    def finish(self, name: str, ok: bool = True) -> None:
        """Case ``name`` ended (finished, or failed when not ``ok``)."""
        task = self._tasks.pop(name, None)
        if task is not None:
            self._progress.remove_task(task)
        self._failed += not ok
        self._progress.advance(self._overall)
        self._describe()


class SweepLog:
    """The callbacks of :class:`SweepProgress` off a terminal: one line when a case starts and
    one when it ends, with the count of cases ended and failed, and one when the worker count
    changes (CI logs)."""

    def __init__(self, total_cases: int):
        self._total = total_cases
        self._ended = 0
        self._failed = 0
        self._lanes: int | None = None
        self._started: dict[str, float] = {}

    def lanes(self, n: int) -> None:
        if n != self._lanes:
            self._lanes = n
            _log(f"sweep: {n} worker(s)")

    def start(self, name: str) -> None:
        again = " again" if name in self._started else ""
        self._started[name] = time.perf_counter()
        _log(f"case {name!r} started{again}")

    def runs(self, name: str, done: int, total: int) -> None:
        """Runs are not logged one by one off a terminal."""

    def finish(self, name: str, ok: bool = True) -> None:
        self._ended += 1
        self._failed += not ok
        elapsed = time.perf_counter() - self._started.pop(name, time.perf_counter())
        failed = f", {self._failed} failed" if self._failed else ""
        _log(
            f"case {name!r} {'ended' if ok else 'FAILED'} after {elapsed:.1f} s "
            f"({self._ended}/{self._total} cases{failed})"
        )


@contextlib.contextmanager
def sweep_progress(total_cases: int, runs: dict[str, int]) -> Iterator[SweepProgress | SweepLog]:
    """Yield a :class:`SweepProgress` over ``total_cases`` cases (``runs``: case -> runs) on
    a terminal (stderr, transient), else a :class:`SweepLog` of one line per case event."""
    if not error_console.is_terminal:
        _log(f"sweep: {total_cases} case(s) to run")
        yield SweepLog(total_cases)
        return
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
