"""`liaison sweep`: the cases of a sweep file on an executor (this process, a local process
pool, or a Dask cluster with ``--scheduler``), into one results file written by this process
alone."""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from liaison_cli import __version__
from liaison_cli.campaign.executors import Executor, LocalPool, Serial
from liaison_cli.campaign.result import SpacecraftSummary
from liaison_cli.campaign.sweep import CaseOutcome, CaseTask, run_cases
from liaison_cli.cli import app, console
from liaison_cli.cli.run import _json_summary  # the same object as `liaison run --json`
from liaison_cli.errors import InputError
from liaison_cli.results import check_output_file, check_sweep_output
from liaison_cli.results.campaign_file import CampaignOverview, read_overview
from liaison_cli.results.sweep_file import (
    STATUS_FAILED,
    STATUS_OK,
    CaseSource,
    PackedCase,
    StoredSweep,
    SweepCaseRecord,
    case_group,
    finished_cases,
    is_sweep_file,
    pack_case,
    parts_directory,
    read_sweep,
    remove_parts,
    store_case,
    store_packed_case,
    write_sweep,
)
from liaison_cli.scenario.sweep_reader import Sweep, load_sweep, prepare_case

if TYPE_CHECKING:  # distributed is optional: imported only for --scheduler
    from liaison_cli.campaign.dask_executor import DaskExecutor

#: Exit code of an interrupted sweep (128 + SIGINT, as a shell reports it).
_EXIT_INTERRUPTED = 130


@app.command()
def sweep(
    sweep_path: Annotated[
        Path,
        typer.Argument(
            help="Sweep YAML file (scenarios/README.md, 'Sweep files').",
            show_default=False,
        ),
    ],
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers",
            "-w",
            min=1,
            help="Cases at once (default: the CPU count, at most the cases to run): this "
            "process and N-1 worker processes.",
        ),
    ] = None,
    threads: Annotated[
        int | None,
        typer.Option(
            "--threads",
            min=1,
            help="Numba threads per case (default: 1; with fewer cases than workers, "
            "workers // cases): by default a sweep uses --workers cores.",
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            help="Run the cases on a Dask cluster instead of local processes: a scheduler's "
            "address (tcp://host:8786, from `dask scheduler` and `dask worker --nthreads 1` "
            "processes, Kubernetes, SLURM, ...), or local[:N] for a Dask LocalCluster of N "
            "worker processes here. One task per case; this process alone writes the results "
            "file (resumed as without the flag). Needs pip install 'liaison-cli\\[dask]'.",
            show_default=False,
        ),
    ] = None,
    retries: Annotated[
        int,
        typer.Option(
            "--retries",
            min=0,
            help="With --scheduler: times a case runs again after its Dask worker died "
            "(killed, out of memory); a case that fails for a scientific reason is recorded "
            "failed and never retried.",
        ),
    ] = 2,
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", help="HDF5 results file (default: <sweep name>.h5)."),
    ] = None,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Recompute cases the results file already has.")
    ] = False,
    case: Annotated[
        list[str] | None,
        typer.Option(
            "--case",
            "-c",
            help="Run only this case (repeatable); the others in the results file are kept.",
        ),
    ] = None,
    runs: Annotated[
        int | None, typer.Option("--runs", min=1, help="Override the runs of every case.")
    ] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", min=0, help="Override the sweep seed.")
    ] = None,
    list_cases: Annotated[
        bool, typer.Option("--list", help="List the cases (name, seed, runs, overrides); no run.")
    ] = False,
    print_scenario: Annotated[
        bool,
        typer.Option(
            "--print-scenario",
            help="Print the scenario YAML of the one --case "
            "given (`liaison run` on it reproduces the case); no run.",
        ),
    ] = False,
    json_output: Annotated[
        bool, typer.Option("--json", help='Print {"cases": {name: <run --json object>}}.')
    ] = False,
) -> None:
    """Run every case of a sweep (a base scenario and axes over its keys) and compare them.

    An existing results file is resumed: cases it (or the part files of an interrupted sweep,
    <output>.parts/) already holds with the same scenario, seed and runs are not recomputed.
    A failed case is reported in the table and the file, the others finish, and the exit code
    is 1.

    On a Dask cluster: start `dask scheduler` on one machine and `dask worker
    tcp://HOST:8786 --nthreads 1` on each machine (the same liaison installed everywhere:
    the sweep checks), then `liaison sweep FILE --scheduler tcp://HOST:8786`. A scheduler
    that cannot be reached is an error within 10 s (exit code 2).
    """
    with console.reporting_errors():
        spec = load_sweep(sweep_path, runs=runs, seed=seed)
        selected = spec.select(case or [])
        if print_scenario:
            if len(selected) != 1 or not case:
                raise typer.BadParameter(
                    "give exactly one --case NAME", param_hint="--print-scenario"
                )
            typer.echo(spec.case_texts[selected[0].name], nl=False)
            return
        if list_cases:
            _print_cases(spec, selected, json_output)
            return
        # the output, before any case runs: a bad --output fails now, not after the sweep
        path = check_output_file(output or Path(f"{spec.name}.h5"), replaceable=("sweep",))
        check_sweep_output(path, sweep_name=spec.name)
        dask = _dask_executor(scheduler, workers, threads, retries)
        if dask is None or dask.address is None:  # cases on this machine
            lanes = workers or (dask.n_local if dask is not None else None) or _cpu_count()
            spec.check_memory([c.name for c in selected], lanes)
        console.announce_compilation()
        start = time.perf_counter()
        try:
            records, sources, counts = _run(spec, selected, path, workers, threads, overwrite, dask)
            stored, dropped = _merge(spec, path, records, sources)
            results = {  # summaries only: the tables need no per-run arrays
                name: read_overview(path, group=case_group(name))
                for name in (c.name for c in selected)
                if stored.record(name).ok
            }
        finally:
            if dask is not None:  # its local cluster was shutting down meanwhile
                dask.close()
    failed = [stored.record(c.name) for c in selected if not stored.record(c.name).ok]
    if json_output:
        cases = {}
        for c in selected:
            record = stored.record(c.name)
            cases[c.name] = (
                {"scenario": results[c.name].scenario_name} | _json_summary(results[c.name])
                if record.ok
                else {"status": record.status, "error": record.error, "seed": record.seed}
            )
        console.print_json({"cases": cases})
    else:
        console.print_table(_comparison_table(spec, selected, stored, results))
        console.print_table(_spacecraft_table(spec, selected, results))
        for record in failed:
            console.print_note(f"case {record.name!r} FAILED: {record.error}")
        if dropped:
            console.print_note(
                f"dropped from {path}: case(s) no longer in the sweep file: {', '.join(dropped)}"
            )
        where = f" ({scheduler})" if scheduler else ""
        console.print_note(
            f"{counts['ran']} case(s) run, {counts['resumed']} resumed from earlier work, "
            f"{len(failed)} failed; {time.perf_counter() - start:.1f} s on "
            f"{counts['workers']} worker(s){where} x {counts['threads']} thread(s); "
            f"results: {path}"
        )
    diverged = {
        name: (r.summary.diverged_runs, r.n_runs)
        for name, r in results.items()
        if r.summary.diverged_runs
    }
    for name, (n, total) in diverged.items():
        console.print_error(f"case {name!r}: {n} of {total} runs diverged")
    if failed:
        console.print_error(f"{len(failed)} of {len(selected)} case(s) failed (see above)")
    if failed or diverged:
        raise typer.Exit(code=console.EXIT_FAILED)


def _dask_executor(
    scheduler: str | None, workers: int | None, threads: int | None, retries: int
) -> DaskExecutor | None:
    """The ``DaskExecutor`` of ``--scheduler`` (None without it); a clear error when the
    optional ``distributed`` is not installed or ``--workers`` is given too."""
    if scheduler is None:
        return None
    if workers is not None:
        raise typer.BadParameter(
            "give either --workers (local processes) or --scheduler (a Dask cluster: its "
            "workers are the cluster's; local:N for N local Dask workers)",
            param_hint="--workers",
        )
    try:
        executor_class = _import_dask_executor()
    except ImportError as exc:
        raise typer.BadParameter(
            f"--scheduler needs Dask's distributed ({exc}); install it with "
            "pip install 'liaison-cli[dask]'",
            param_hint="--scheduler",
        ) from None
    try:
        # the cluster shuts down while this process merges the results (closed in sweep())
        return executor_class(
            scheduler, threads=threads or 1, retries=retries, background_close=True
        )
    except InputError as exc:
        raise typer.BadParameter(str(exc), param_hint="--scheduler") from None


def _import_dask_executor() -> type:
    """``DaskExecutor``, whose module imports distributed, without jinja2.

    Importing dask imports jinja2 (``dask.widgets``: the HTML views of notebooks), 0.1-0.2 s
    of the 0.3-0.45 s distributed takes to import, which a command pays before its cluster
    can start and never uses; hidden while dask imports, ``dask.widgets`` keeps its fallback
    (an HTML view would raise ImportError). Only where neither is imported yet, and only in
    this process (a command, not a notebook); jinja2 stays importable after.
    """
    import sys

    hide = "jinja2" not in sys.modules and "dask" not in sys.modules
    if hide:
        sys.modules["jinja2"] = None  # type: ignore[assignment]  # "import jinja2" fails
    try:
        from liaison_cli.campaign.dask_executor import DaskExecutor
    finally:
        if hide and sys.modules.get("jinja2", False) is None:
            del sys.modules["jinja2"]
    return DaskExecutor


def _run(
    spec: Sweep,
    selected,
    path: Path,
    workers: int | None,
    threads: int | None,
    overwrite: bool,
    dask: Executor | None = None,
) -> tuple[dict[str, SweepCaseRecord], dict[str, CaseSource], dict[str, int]]:
    """Run the selected cases not already done; store each as it ends (part files).

    ``workers`` cases at once (default: the CPUs, at most the cases to run): ``Serial`` for
    one, else ``LocalPool``; ``threads`` numba threads each (default: the workers asked for //
    the lanes used, so that a sweep uses as many cores as workers were asked for). With
    ``dask``, the cluster's workers (``threads`` numba threads each, default 1).

    Every lane packs its case into the bytes of its part file (``results.sweep_file.pack_case``)
    and only those come back (docs/design/distributed.md): this process writes them as they are.
    """
    fingerprints = {c.name: spec.fingerprint(c.name) for c in selected}
    sources = {} if overwrite else finished_cases(path, fingerprints)
    todo = [c for c in selected if c.name not in sources]
    asked = workers or _cpu_count()
    n_workers = min(asked, max(len(todo), 1))
    if threads is None:  # fewer cases than workers: the cores left over go to threads
        threads = max(1, asked // n_workers)
    records: dict[str, SweepCaseRecord] = {}

    def record(c, status: str, outcome: CaseOutcome | None = None) -> SweepCaseRecord:
        return SweepCaseRecord(
            name=c.name,
            index=c.index,
            status=status,
            fingerprint=fingerprints[c.name],
            seed=c.seed,
            n_runs=spec.case_runs[c.name],
            overrides=dict(c.overrides),
            error=(outcome.error or "") if outcome else "",
            traceback=(outcome.traceback or "") if outcome else "",
        )

    by_name = {c.name: c for c in selected}
    for name in sources:
        records[name] = record(by_name[name], STATUS_OK)
    tasks = [
        CaseTask(
            name=c.name,
            payload=(spec.case_texts[c.name], f"{spec.path} [case {c.name}]"),
            n_runs=spec.case_runs[c.name],
        )
        for c in todo
    ]
    executor: Executor
    if dask is not None:
        executor, threads = dask, dask.threads
    elif n_workers == 1:
        executor = Serial(threads)
    else:
        executor = LocalPool(workers=n_workers, threads=threads)
    with console.sweep_progress(len(todo), {c.name: spec.case_runs[c.name] for c in todo}) as bar:
        try:
            outcomes = run_cases(
                tasks,
                prepare_case,
                executor,
                on_progress=bar.runs,
                on_start=bar.start,
                on_lanes=bar.lanes,
                pack=pack_case,
            )
            for outcome in outcomes:  # this process alone writes: one part file per case
                c = by_name[outcome.name]
                if outcome.ok:
                    part = _store(outcome, path, fingerprints[c.name])
                    sources[c.name] = CaseSource(Path(part))
                    records[c.name] = record(c, STATUS_OK)
                else:
                    records[c.name] = record(c, STATUS_FAILED, outcome)
                bar.finish(c.name, ok=outcome.ok)
                del outcome  # its arrays go now, not when the next case ends
        except KeyboardInterrupt:
            done = sum(1 for c in todo if c.name in sources)
            console.error_console.print(
                f"interrupted: {done} of {len(todo)} case(s) finished and kept in "
                f"{parts_directory(path)}/; run the same command again to resume.",
                style="red",
            )
            raise typer.Exit(code=_EXIT_INTERRUPTED) from None
    counts = {
        "ran": len(todo),
        "resumed": len(selected) - len(todo),
        "workers": executor.lanes if dask is not None else n_workers,
        "threads": threads,
    }
    return records, sources, counts


def _store(outcome: CaseOutcome, path: Path, fingerprint: str) -> str:
    """Write a finished case's part file from what its lane sent: the packed part file, or
    (an executor given no ``pack``) the campaign itself."""
    if isinstance(outcome.result, PackedCase):
        return store_packed_case(outcome.result, output=str(path), fingerprint=fingerprint)
    return store_case(outcome.result, outcome.extra, output=str(path))


def _merge(
    spec: Sweep,
    path: Path,
    records: dict[str, SweepCaseRecord],
    sources: dict[str, CaseSource],
) -> tuple[StoredSweep, list[str]]:
    """Write the results file: the cases just run or resumed, then (in sweep order) the cases
    an existing file holds that were not selected this time, as they are; delete the merged
    part files. Return the file's index and the names of the cases dropped (no longer in the
    sweep file)."""
    existing = read_sweep(path) if is_sweep_file(path) else None
    cases = []
    for c in spec.cases:
        if c.name in records:
            cases.append((records[c.name], sources.get(c.name)))
        elif existing is not None and c.name in {r.name for r in existing.cases}:
            old = existing.record(c.name)  # not selected this time: kept, with its own seed/runs
            cases.append((old, CaseSource(path, case_group(c.name)) if old.ok else None))
    known = {c.name for c in spec.cases}
    dropped = [r.name for r in existing.cases if r.name not in known] if existing else []
    write_sweep(
        path,
        sweep_name=spec.name,
        sweep_text=spec.text,
        base_text=spec.base_text,
        sweep_seed=spec.seed,
        seeds=spec.seeds,
        mode=spec.mode,
        software_version=__version__,
        cases=cases,
    )
    remove_parts(path, [r.fingerprint for r in records.values() if r.ok])
    return read_sweep(path), dropped


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _print_cases(spec: Sweep, selected, json_output: bool) -> None:
    if json_output:
        console.print_json(
            {
                "cases": {
                    c.name: {
                        "index": c.index,
                        "seed": c.seed,
                        "runs": spec.case_runs[c.name],
                        "overrides": dict(c.overrides),
                        "fingerprint": spec.fingerprint(c.name),
                    }
                    for c in selected
                }
            }
        )
        return
    table = console.make_table(
        f"sweep '{spec.name}': {len(spec.cases)} case(s), mode {spec.mode}, seeds {spec.seeds} "
        f"(sweep seed {spec.seed}); base {spec.base_path.name}",
        ["case", "seed", "runs", "overrides"],
    )
    table.columns[3].justify = "left"
    for c in selected:
        overrides = "\n".join(f"{k}: {json.dumps(v)}" for k, v in c.overrides)
        table.add_row(c.name, str(c.seed), str(spec.case_runs[c.name]), overrides)
    console.print_table(table)


def _fmt(value: float, scale: float, unit: str) -> str:
    return "-" if not math.isfinite(value) else f"{value * scale:.4g} {unit}"


def _cell(whole: float, after: float, scale: float, unit: str) -> str:
    return f"{_fmt(whole, scale, unit)}\n({_fmt(after, scale, unit)})"


def _comparison_table(
    spec: Sweep, selected, stored: StoredSweep, results: dict[str, CampaignOverview]
):
    """Table MCtable's layout, one row per case: mean over spacecraft, whole arc (after day)."""
    after = _after_text(results)
    table = console.make_table(
        f"sweep '{spec.name}': RMS over runs, averaged over spacecraft; whole arc ({after})",
        [
            "case",
            "position\nerror",
            "position\n1σ",
            "velocity\nerror",
            "velocity\n1σ",
            "NEES\nmean",
            "runs\nok",
        ],
    )
    for c in selected:
        record = stored.record(c.name)
        if not record.ok:
            table.add_row(c.name, *("-",) * 5, f"FAILED\n(0/{record.n_runs})")
            continue
        result = results[c.name]
        s = result.summary
        m: SpacecraftSummary = s.mean
        nees = f"{s.consistency.nees_mean:.3g}\n({'in' if s.consistency.nees_inside else 'OUT'})"
        table.add_row(
            c.name,
            _cell(m.position_rms_m, m.position_rms_after_m, 1.0, "m"),
            _cell(m.position_sigma_rms_m, m.position_sigma_rms_after_m, 1.0, "m"),
            _cell(m.velocity_rms_m_s, m.velocity_rms_after_m_s, 1e3, "mm/s"),
            _cell(m.velocity_sigma_rms_m_s, m.velocity_sigma_rms_after_m_s, 1e3, "mm/s"),
            nees,
            f"{result.n_runs - s.diverged_runs}/{result.n_runs}",
        )
    return table


def _spacecraft_table(spec: Sweep, selected, results: dict[str, CampaignOverview]):
    """Per spacecraft: RMS position and velocity error, whole arc (after day), and each
    estimated parameter's RMS error after the day (a bias, a clock, a Cr)."""
    names: list[str] = []
    for result in results.values():
        names += [n for n in result.spacecraft if n not in names]
    table = console.make_table(
        f"sweep '{spec.name}': RMS error per spacecraft, whole arc ({_after_text(results)})",
        [
            "case",
            *(f"{n}\n{q}" for n in names for q in ("position", "velocity")),
            "parameter error\n(after day)",
        ],
    )
    for c in selected:
        if c.name not in results:
            continue
        result = results[c.name]
        s = result.summary
        units = dict(zip(result.state_names, result.state_units, strict=True))
        cells = []
        for n in names:
            sc = s.spacecraft.get(n)
            if sc is None:
                cells += ["-", "-"]
                continue
            cells.append(_cell(sc.position_rms_m, sc.position_rms_after_m, 1.0, "m"))
            cells.append(_cell(sc.velocity_rms_m_s, sc.velocity_rms_after_m_s, 1e3, "mm/s"))
        bias = "\n".join(
            f"{k} {_fmt(v, 1.0, units.get(k, '')).removesuffix(' 1')}"
            for k, v in s.bias_error_rms.items()
        )  # "LUMIO-LPF.range.bias 1.2 m", "LUMIO.reflectivity 0.0118" (a Cr's unit is 1)
        table.add_row(c.name, *cells, bias or "-")
    return table


def _after_text(results: dict[str, CampaignOverview]) -> str:
    """``after day 6`` when every case shares its day, else ``after each case's output.after_day``
    (the table used to print a literal ``(after after_day)``)."""
    days = {r.summary.after_day for r in results.values()}
    if len(days) == 1:
        return f"after day {days.pop():g}"
    return "after each case's own output.after_day"
