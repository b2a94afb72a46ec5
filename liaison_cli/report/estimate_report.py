"""The report of an estimate file (``liaison estimate``): the residuals and the estimate's
1-sigma (and errors, with a truth) drawn from the file alone, and a Markdown page with the
summary (``liaison report FILE`` dispatches here on the file's format)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from liaison_cli.report import figures
from liaison_cli.results.estimate_file import (
    FINAL_COLUMNS,
    StoredEstimate,
    final_cells,
    read_estimate,
)

_DAY_S = 86400.0


def plot_residuals(stored: StoredEstimate) -> Figure:
    """Pre- and post-fit residuals in measurement sigmas against time, one panel per
    observable; the measurements residual editing rejected marked (their pre-fit value)."""
    a = stored.arrays
    t = a["measurement_t_s"] / _DAY_S
    names = a["observable_names"]
    fig = Figure(figsize=figures.FIGSIZE_IN, layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for j, (ax, name) in enumerate(zip(axes, names, strict=True)):
        sigma = a["measurement_sigma"][:, j]
        used = np.isfinite(a["nis"][:, j])
        edited = a["edited"][:, j].astype(bool)
        ax.plot(t[used], a["prefit_residuals"][used, j] / sigma[used], ".", ms=2, label="pre-fit")
        ax.plot(t[used], a["postfit_residuals"][used, j] / sigma[used], ".", ms=2, label="post-fit")
        if edited.any():
            ax.plot(
                t[edited], a["prefit_residuals"][edited, j] / sigma[edited], "x", color="red",
                label=f"rejected ({int(edited.sum())})",
            )  # fmt: skip
        ax.set_ylabel(f"{name}\nresidual / sigma")
        ax.set_yscale("symlog", linthresh=5.0)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time since epoch (days)")
    fig.suptitle("Residuals of the estimate (symmetric log beyond 5 sigma)")
    return fig


def plot_estimate_sigmas(stored: StoredEstimate) -> Figure:
    """3-D position 1-sigma (and error, with a truth) of each spacecraft against time."""
    a = stored.arrays
    t = a["t_s"] / _DAY_S
    fig = Figure(figsize=figures.FIGSIZE_IN, layout="constrained")
    ax = fig.subplots()
    for s, name in enumerate(a["spacecraft"]):
        pos = slice(6 * s, 6 * s + 3)
        ax.plot(t, np.linalg.norm(a["sigmas"][:, pos], axis=1), label=f"{name} 3-D 1-sigma")
        if "errors" in a:
            ax.plot(t, np.linalg.norm(a["errors"][:, pos], axis=1), "--", label=f"{name} error")
    ax.set_yscale("log")
    ax.set_xlabel("time since epoch (days)")
    ax.set_ylabel("position (m)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def write_estimate_report(path: Path, directory: Path, *, dpi: int) -> tuple[Path, list[Path]]:
    """Write the figures and ``report.md`` of an estimate file; return both."""
    stored = read_estimate(path)
    written = figures.save_figures(
        {"residuals": plot_residuals(stored), "estimate_sigma": plot_estimate_sigmas(stored)},
        directory,
        dpi=dpi,
    )
    r = stored.summary["residuals"]
    lines = [
        f"# Report: estimate from `{path.name}`",
        "",
        f"{r['used']:,} measurements used, {r['rejected']:,} rejected by residual editing; "
        f"post-fit RMS {r['rms']:.3f} measurement sigmas.",
        "",
        "| spacecraft | " + " | ".join(heading for _, heading in FINAL_COLUMNS) + " |",
        "|---|" + "---|" * len(FINAL_COLUMNS),
    ]
    for name, row in stored.summary["spacecraft"].items():
        lines.append(f"| {name} | " + " | ".join(final_cells(row)) + " |")
    lines += [""]
    for fig_path, title in zip(written, ("Residuals", "Estimate 1-sigma"), strict=True):
        lines += [f"## {title}", "", f"![{title}]({fig_path.name})", ""]
    markdown = directory / "report.md"
    markdown.write_text("\n".join(lines), encoding="utf-8")
    return markdown, written
