"""`liaison report`: figures and a Markdown report drawn only from a results file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from liaison_cli.cli import app, console
from liaison_cli.results import check_output_directory


@app.command()
def report(
    results_path: Annotated[
        Path,
        typer.Argument(
            help="Results file from 'liaison run' or 'liaison sweep'.",
            show_default=False,
        ),
    ],
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help="Directory of the PNGs and report.md (default: <results stem>_report/).",
        ),
    ] = None,
) -> None:
    """Draw the paper's figures and tables from a results file, without re-running anything.

    Writes PNG figures (11 x 6 in, 120 dpi) and a self-contained Markdown report linking them
    with the summary tables; a figure whose data the file lacks is listed as not drawn.
    """
    with console.reporting_errors():
        from liaison_cli.report.markdown import write_report  # matplotlib: 0.3 s to import

        directory = output or results_path.with_name(results_path.stem + "_report")
        check_output_directory(directory)  # before the figures, not after them
        with console.stage(f"drawing the report of {results_path} into {directory}/"):
            written = write_report(results_path, output)
    console.print_note(f"report: {written.markdown} ({len(written.figures)} figures)")
    for name, reason in written.skipped:
        console.print_note(f"not drawn: {name}: {reason}")
