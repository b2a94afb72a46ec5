"""The command-line interface: one module per command, all thin wrappers over the library.

Exit codes (console.EXIT_*): 0 success; 1 the command ran but not everything succeeded (runs
diverged, sweep cases failed, a computation failed); 2 bad input (scenario, options, files;
nothing was run); 3 an internal error (a bug: a traceback and a request to report it); 130
interrupted.
"""

from __future__ import annotations

import os
import sys
from typing import Annotated

import typer

from liaison_cli import __version__

_EPILOG = (
    "Exit codes: 0 success, every run fine; 1 the command ran but not everything succeeded "
    "(some runs diverged, some sweep cases failed, or a computation failed: the message says "
    "which); 2 bad input (scenario, options or files), nothing was run; 3 an internal error "
    "(a bug in liaison: please report it with the traceback); 130 interrupted."
)

app = typer.Typer(
    name="liaison",
    help="Mission analysis for autonomous crosslink radionavigation (LiAISON) in cislunar space.",
    epilog=_EPILOG,
    rich_markup_mode="rich",
    pretty_exceptions_show_locals=False,
    no_args_is_help=True,
    add_completion=False,
)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"liaison {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            callback=_version_callback,
            is_eager=True,
            help="Print the version and exit.",
        ),
    ] = False,
) -> None:
    """Mission analysis for autonomous crosslink radionavigation (LiAISON) in cislunar space."""


# Each command module registers itself on `app` when imported.
from liaison_cli.cli import (  # noqa: E402, F401
    estimate,
    export,
    halo,
    linkbudget,
    observability,
    propagate,
    report,
    run,
    sweep,
    validate,
)


def main() -> None:
    """Entry point of the ``liaison`` console script.

    Once a command has returned (or exited with a code) and the output is flushed, the process
    ends with ``os._exit``: every file is closed by then (results are written under a temporary
    name and renamed), and the interpreter's teardown (unloading numba, llvmlite and h5py)
    would add 0.3-0.5 s to every command for nothing. An uncaught exception still takes the
    normal way out, with its traceback.
    """
    from liaison_cli.cli import console

    try:
        code: object = app(standalone_mode=False)  # returns the exit code of a typer.Exit
    except SystemExit as exc:
        code = exc.code
    except console.CLICK_EXCEPTION as exc:  # usage errors: click's message, exit 2
        exc.show()
        code = exc.exit_code
    except (typer.Abort, KeyboardInterrupt):
        print("interrupted", file=sys.stderr)
        code = console.EXIT_INTERRUPTED
    except Exception:  # a bug: the traceback, and how to report it
        console.report_bug()
        code = console.EXIT_BUG
    if code is None:
        code = 0
    if isinstance(code, str):  # sys.exit("message"), as the interpreter would print it
        print(code, file=sys.stderr)
        code = 1
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except OSError:  # a closed pipe (liaison ... | head): nothing more to say
        pass
    os._exit(code if isinstance(code, int) else 0)
