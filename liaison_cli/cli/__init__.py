"""The command-line interface: one module per command, all thin wrappers over the library.

Exit codes: 0 success, 1 a LiaisonError while running, 2 bad input (ScenarioError, usage).
"""

from __future__ import annotations

import os
import sys
from typing import Annotated

import typer

from liaison_cli import __version__

app = typer.Typer(
    name="liaison",
    help="Mission analysis for autonomous crosslink radionavigation (LiAISON) in cislunar space.",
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
    halo,
    linkbudget,
    observability,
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
    try:
        app()  # standalone mode: always ends in SystemExit
        code: object = 0
    except SystemExit as exc:
        code = exc.code
    if isinstance(code, str):  # sys.exit("message"), as the interpreter would print it
        print(code, file=sys.stderr)
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code if isinstance(code, int) else 0)
