"""Sweeps of campaigns: cases from axes (cartesian product or zip), a seed per case derived from
the sweep seed and the case name, and a local process pool that runs one campaign per task.

Nothing here knows YAML or HDF5: ``scenario/sweep_reader.py`` reads a sweep file into
:class:`SweepAxis` values and calls :func:`expand_sweep`; a case reaches a worker as a picklable
``payload`` (the case's scenario text) that a ``prepare`` function (also picklable: a module-level
function, e.g. ``scenario.sweep_reader.prepare_case``) turns into a
:class:`~liaison_cli.campaign.monte_carlo.CampaignSetup` there; a ``finish`` function (e.g.
``results.sweep_file.store_case``) stores the result in the worker that made it, and the caller
records each :class:`CaseOutcome` as it arrives (``on_outcome``), so a sweep that is killed
keeps every case that finished.

Seeds (ARCHITECTURE.md, "Randomness"): the seed of case ``name`` is
``SeedSequence([sweep_seed, name_hash(name)])`` reduced to one 63-bit integer, so it depends
on nothing but the sweep seed and the name: a case reruns alone, in any order, on any number of
workers, with the same numbers. ``seeds: common`` gives every case the sweep seed instead
(common random numbers: the cases then differ only by what the axes change).

Lanes and threads: with ``workers = N > 1`` the cases run on N lanes, N - 1 worker processes
(forked on Linux, else spawned) and a thread of this process; each lane (also the single one
of ``workers = 1``) uses ``worker_threads`` numba threads (default 1: the worker processes set
``NUMBA_NUM_THREADS`` before their first parallel kernel) and one BLAS thread, so that N lanes
use N cores without oversubscription. Results do not depend on the lanes or threads
(``estimation/batch_filter.py``: runs are independent).
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import hashlib
import itertools
import multiprocessing
import os
import queue as queue_module
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from liaison_cli.campaign.monte_carlo import CampaignSetup, run_campaign
from liaison_cli.campaign.result import CampaignResult
from liaison_cli.errors import InputError

#: How axes combine into cases.
SWEEP_MODES = ("product", "zip")
#: How case seeds are chosen: ``derived`` from the sweep seed and the name, or ``common``.
SEED_MODES = ("derived", "common")

#: A function run in the worker: payload -> (campaign setup, anything else the caller keeps).
Prepare = Callable[[Any], tuple[CampaignSetup, Any]]
#: A function run in the worker after the campaign: (result, extra) -> what to send back
#: instead of the result (e.g. the path of the file it stored the result in).
Finish = Callable[[CampaignResult, Any], Any]


@dataclass(frozen=True, slots=True, kw_only=True)
class SweepAxis:
    """One axis of a sweep: a scenario key path and the values it takes.

    Parameters
    ----------
    key_path : str
        Where the values go in the scenario, e.g. ``"links[0].measurements"``.
    values : tuple
        The values (plain data: numbers, strings, lists, mappings).
    labels : tuple[str, ...]
        One readable label per value, used in case names.
    """

    key_path: str
    values: tuple[Any, ...]
    labels: tuple[str, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class SweepCase:
    """One case of a sweep.

    Parameters
    ----------
    index : int
        Position in the sweep, from 0 (product order: the last axis varies fastest).
    name : str
        Unique readable name: the explicit ``names`` entry, or the axis labels joined by ``,``.
    seed : int
        Monte Carlo seed of the case, ``0 <= seed < 2**63``.
    overrides : tuple[tuple[str, Any], ...]
        ``(key_path, value)`` for each axis, in axis order.
    value_indices : tuple[int, ...]
        The index of each axis's value, in axis order.
    """

    index: int
    name: str
    seed: int
    overrides: tuple[tuple[str, Any], ...]
    value_indices: tuple[int, ...]


def name_hash(name: str) -> int:
    """Return a stable 64-bit integer of a case name (SHA-256, not Python's salted ``hash``)."""
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:8], "little")


def case_seed(sweep_seed: int, name: str) -> int:
    """Return the Monte Carlo seed of case ``name`` of a sweep seeded with ``sweep_seed``.

    Parameters
    ----------
    sweep_seed : int
        The sweep seed, >= 0.
    name : str
        The case name.

    Returns
    -------
    int
        ``SeedSequence([sweep_seed, name_hash(name)]).generate_state(1, uint64) >> 1``: in
        ``[0, 2**63)``, so it fits the int64 seed attribute of a results file.
    """
    state = np.random.SeedSequence([int(sweep_seed), name_hash(name)]).generate_state(
        1, dtype=np.uint64
    )
    return int(state[0]) >> 1


def expand_sweep(
    axes: Sequence[SweepAxis],
    *,
    mode: str,
    sweep_seed: int,
    seeds: str = "derived",
    names: Sequence[str] | None = None,
) -> tuple[SweepCase, ...]:
    """Return the cases of a sweep.

    Parameters
    ----------
    axes : sequence of SweepAxis
        At least one axis, each with at least one value.
    mode : {"product", "zip"}
        ``product``: every combination (the last axis varies fastest); ``zip``: the i-th value
        of every axis together (all axes the same length).
    sweep_seed : int
        The sweep seed.
    seeds : {"derived", "common"}
        ``derived``: :func:`case_seed` of each name; ``common``: ``sweep_seed`` for every case.
    names : sequence of str, optional
        One name per case, in case order; by default each case's axis labels joined by ``,``.

    Raises
    ------
    ValueError
        For an unknown mode, no axes, an empty axis, zipped axes of different lengths, a
        ``names`` list of the wrong length, or two cases with the same name.
    """
    if mode not in SWEEP_MODES:
        raise InputError(f"mode must be one of {SWEEP_MODES}, got {mode!r}")
    if seeds not in SEED_MODES:
        raise InputError(f"seeds must be one of {SEED_MODES}, got {seeds!r}")
    if not axes or any(len(axis.values) == 0 for axis in axes):
        raise InputError("a sweep needs at least one axis, each with at least one value")
    for axis in axes:
        if len(axis.labels) != len(axis.values):
            raise InputError(
                f"axis {axis.key_path!r} has {len(axis.labels)} labels for "
                f"{len(axis.values)} values"
            )
    if mode == "zip":
        lengths = {axis.key_path: len(axis.values) for axis in axes}
        if len(set(lengths.values())) > 1:
            raise InputError(
                "zipped axes must have the same number of values, got "
                + ", ".join(f"{key} {n}" for key, n in lengths.items())
            )
        combos = [(i,) * len(axes) for i in range(len(axes[0].values))]
    else:
        combos = list(itertools.product(*(range(len(axis.values)) for axis in axes)))
    if names is not None and len(names) != len(combos):
        raise InputError(f"names has {len(names)} entries, the sweep has {len(combos)} cases")
    cases = []
    seen: dict[str, int] = {}
    for index, combo in enumerate(combos):
        name = (
            names[index]
            if names is not None
            else ",".join(axis.labels[i] for axis, i in zip(axes, combo, strict=True))
        )
        if name in seen:
            raise InputError(f"cases {seen[name]} and {index} are both named {name!r}")
        seen[name] = index
        cases.append(
            SweepCase(
                index=index,
                name=name,
                seed=int(sweep_seed) if seeds == "common" else case_seed(sweep_seed, name),
                overrides=tuple(
                    (axis.key_path, axis.values[i]) for axis, i in zip(axes, combo, strict=True)
                ),
                value_indices=tuple(combo),
            )
        )
    return tuple(cases)


# --------------------------------------------------------------------------- running


@dataclass(frozen=True, slots=True, kw_only=True)
class CaseTask:
    """One case to run: its name, the picklable payload ``prepare`` needs, and its run count.

    ``n_runs`` is only for progress totals before the first report; the runs and the seed come
    from the setup ``prepare`` builds.
    """

    name: str
    payload: Any
    n_runs: int


@dataclass(frozen=True, slots=True, kw_only=True)
class CaseOutcome:
    """What one case produced: its campaign, or the error that stopped it.

    Attributes
    ----------
    name : str
    result : CampaignResult | None
        None when the case failed, or when a ``finish`` function stored it in the worker.
    extra : Any
        The second value ``prepare`` returned (e.g. storage stride, resolved parameters).
    stored : Any
        What ``finish`` returned (None without one).
    error : str | None
        ``"<ExceptionType>: <message>"`` when the case failed.
    traceback : str | None
        The formatted traceback of the failure.
    elapsed_s : float
        Wall time of the case in its worker, s.
    """

    name: str
    result: CampaignResult | None = None
    extra: Any = None
    stored: Any = None
    error: str | None = None
    traceback: str | None = None
    elapsed_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None


def run_case(
    task: CaseTask,
    prepare: Prepare,
    on_progress: Callable[[str, int, int], None] | None = None,
    finish: Finish | None = None,
) -> CaseOutcome:
    """Run one case in this process; an ``Exception`` becomes a failed outcome.

    With ``finish``, ``finish(result, extra)`` runs here after the campaign and the outcome
    carries what it returned instead of the result (a worker then sends back a path, not
    hundreds of MB of arrays). ``KeyboardInterrupt`` and ``SystemExit`` propagate: an
    interrupted case is not a failed one.
    """
    start = time.perf_counter()
    try:
        setup, extra = prepare(task.payload)
        progress = None
        if on_progress is not None:

            def progress(done: int, total: int) -> None:
                on_progress(task.name, done, total)

        result = run_campaign(setup, on_progress=progress)
        stored = None
        if finish is not None:
            stored, result = finish(result, extra), None
    except Exception as exc:  # a failed case is reported and the others go on
        return CaseOutcome(
            name=task.name,
            error=f"{type(exc).__name__}: {exc}",
            traceback="".join(traceback.format_exception(exc)),
            elapsed_s=time.perf_counter() - start,
        )
    return CaseOutcome(
        name=task.name,
        result=result,
        extra=extra,
        stored=stored,
        elapsed_s=time.perf_counter() - start,
    )


def run_cases(
    tasks: Sequence[CaseTask],
    prepare: Prepare,
    *,
    workers: int = 1,
    worker_threads: int = 1,
    finish: Finish | None = None,
    on_progress: Callable[[str, int, int], None] | None = None,
    on_start: Callable[[str], None] | None = None,
    on_outcome: Callable[[CaseOutcome], None] | None = None,
) -> list[CaseOutcome]:
    """Run cases, one campaign per task, in this process or on a local process pool.

    Parameters
    ----------
    tasks : sequence of CaseTask
        The cases, in the order they are started.
    prepare : callable
        ``prepare(payload) -> (setup, extra)``; with ``workers > 1`` it must be picklable (a
        module-level function), and it runs in the lane that computes the case.
    workers : int
        How many cases run at once. 1 runs them here, one after the other. N > 1 uses N
        lanes: N - 1 worker processes (forked on Linux while this process has no numba
        threads yet, so they are ready at once; spawned elsewhere and after a worker died,
        about a second of imports and numba cache loading each) and a thread of this
        process; every lane runs one case at a time.
    worker_threads : int
        Numba threads of each lane: ``NUMBA_NUM_THREADS`` in the worker processes,
        ``numba.set_num_threads`` in this process (at most numba's own thread count); the
        workers' BLAS libraries get one thread. ``liaison sweep`` gives ``workers x
        worker_threads`` = the cores asked for.
    finish : callable, optional
        ``finish(result, extra)``, run in the worker after each campaign (picklable), whose
        return value replaces the result in the outcome: store results where they are made.
    on_progress : callable, optional
        ``on_progress(name, runs_done, n_runs)``, called in this process as workers report.
    on_start : callable, optional
        ``on_start(name)`` when a case is handed to a worker.
    on_outcome : callable, optional
        ``on_outcome(outcome)``, called in this process as soon as each case ends (to store it).

    Returns
    -------
    list of CaseOutcome
        In the order the cases ended.

    Raises
    ------
    KeyboardInterrupt
        Re-raised after the workers are stopped; the outcomes already passed to
        ``on_outcome`` are all that is kept.

    Notes
    -----
    A case that raises is a failed outcome and the others go on. A worker process that dies
    (killed, out of memory) fails the cases it was running; the pool is restarted for the rest.
    """
    if workers < 1:
        raise InputError(f"workers must be >= 1, got {workers}")
    outcomes: list[CaseOutcome] = []

    def end(outcome: CaseOutcome) -> None:
        outcomes.append(outcome)
        if on_outcome is not None:
            on_outcome(outcome)

    if workers == 1 or len(tasks) <= 1:
        import numba

        saved_threads = numba.get_num_threads()
        _limit_numba_threads(worker_threads)
        try:
            for task in tasks:
                if on_start is not None:
                    on_start(task.name)
                end(run_case(task, prepare, on_progress, finish))
        finally:
            numba.set_num_threads(saved_threads)
        return outcomes

    # The first pool forks on Linux, before this process runs any parallel kernel of the
    # sweep: a worker is ready at once instead of after ~1 s of imports and numba cache
    # loading. A pool restarted after a worker died is spawned: by then this process has
    # numba threads, which a fork does not carry safely.
    spawn = multiprocessing.get_context("spawn")
    context = _fork_context() or spawn
    progress_queue = spawn.Queue()  # serves both pools (a fork-made queue cannot be spawned)
    lane_events: queue_module.SimpleQueue = queue_module.SimpleQueue()
    pending = collections.deque(tasks)
    pending_lock = threading.Lock()
    stopping = threading.Event()
    running: dict[cf.Future, CaseTask] = {}
    n_spawned = min(workers, len(tasks)) - 1  # this process is the other lane

    def take() -> CaseTask | None:
        with pending_lock:
            return pending.popleft() if pending else None

    def local_lane() -> None:
        """This process's lane: it computes at once while the spawned workers start up."""
        try:
            _limit_numba_threads(worker_threads)  # this thread's parallel regions only
            while not stopping.is_set() and (task := take()) is not None:
                lane_events.put(("start", task.name))
                outcome = run_case(
                    task, prepare, lambda n, d, t: lane_events.put(("progress", n, d, t)), finish
                )
                lane_events.put(("outcome", outcome))
        except BaseException as exc:  # a bug, not a failed case: re-raised by the parent loop
            lane_events.put(("crash", exc))
        finally:
            lane_events.put(("lane_done",))

    def new_pool(mp_context: Any) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(
            max_workers=n_spawned,
            mp_context=mp_context,
            initializer=_init_worker,
            initargs=(progress_queue, worker_threads, os.getpid()),
        )

    def drain(ended: list[CaseOutcome]) -> bool:
        """Report the workers' and the lane's progress; return True once the lane is done."""
        lane_done = False
        while True:
            try:
                name, done, total = progress_queue.get_nowait()
            except queue_module.Empty:
                break
            if on_progress is not None:
                on_progress(name, done, total)
        while not lane_events.empty():
            event = lane_events.get()
            if event[0] == "start" and on_start is not None:
                on_start(event[1])
            elif event[0] == "progress" and on_progress is not None:
                on_progress(*event[1:])
            elif event[0] == "outcome":
                ended.append(event[1])
            elif event[0] == "crash":
                raise event[1]
            elif event[0] == "lane_done":
                lane_done = True
        return lane_done

    def submit() -> None:
        while len(running) < n_spawned and (task := take()) is not None:
            running[pool.submit(_pool_task, task, prepare, finish)] = task
            if on_start is not None:
                on_start(task.name)

    lane = threading.Thread(target=local_lane, name="liaison-sweep-lane", daemon=True)
    saved_env = {key: os.environ.get(key) for key in _BLAS_THREADS}
    os.environ.update(dict.fromkeys(_BLAS_THREADS, "1"))  # inherited by the spawned workers
    pool = new_pool(context)
    try:
        submit()  # the workers start up while this process's lane computes
        lane.start()
        lane_done = False
        while running or not lane_done:
            ended: list[CaseOutcome] = []
            done: set[cf.Future] = set()
            if running:
                done, _ = cf.wait(running, timeout=0.1, return_when=cf.FIRST_COMPLETED)
            else:
                time.sleep(0.05)
            lane_done = drain(ended) or lane_done
            broken = False
            for future in done:
                task = running.pop(future)
                try:
                    ended.append(future.result())
                except cf.process.BrokenProcessPool:
                    broken = True
                    ended.append(_died(task))
                except Exception as exc:  # e.g. a result that cannot be pickled back
                    ended.append(
                        CaseOutcome(
                            name=task.name,
                            error=f"{type(exc).__name__}: {exc}",
                            traceback="".join(traceback.format_exception(exc)),
                        )
                    )
            if broken:  # every case still running died with the pool
                ended.extend(_died(task) for task in running.values())
                running.clear()
                _stop(pool)
                pool = new_pool(spawn)
            submit()  # keep the workers busy while this process stores what ended
            for outcome in ended:
                end(outcome)
        drain([])
    except BaseException:
        stopping.set()  # the lane takes no new case; a daemon, it ends with the process
        _stop(pool)
        raise
    else:
        # every case has ended: the idle workers exit on their own (no wait: the caller
        # merges the results meanwhile)
        pool.shutdown(wait=False)
    finally:
        for key, value in saved_env.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        progress_queue.cancel_join_thread()
        progress_queue.close()
    return outcomes


def _fork_context() -> Any:
    """The ``fork`` context where it is safe for a sweep's first pool: Linux, and numba's
    threads not launched in this process yet (forking them is undefined); else None."""
    if sys.platform != "linux":
        return None
    import numba.np.ufunc.parallel as numba_parallel

    if getattr(numba_parallel, "_is_initialized", True):  # threads launched (or unknown)
        return None
    return multiprocessing.get_context("fork")


def _died(task: CaseTask) -> CaseOutcome:
    return CaseOutcome(
        name=task.name,
        error="WorkerDied: the worker process running this case died (killed, or out of "
        "memory); rerun the sweep to retry it, with fewer --workers if memory is short",
    )


def _stop(pool: cf.ProcessPoolExecutor) -> None:
    """Stop a pool now: cancel queued tasks and terminate the workers (no waiting)."""
    # ProcessPoolExecutor has no public terminate(); _processes maps pid -> Process.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5.0)


# --------------------------------------------------------------------------- in the worker

_progress_queue: Any = None


def _init_worker(progress_queue: Any, numba_threads: int, parent_pid: int) -> None:
    """Set up a worker process: death with the parent, progress queue, numba thread count,
    Ctrl-C left to the parent.

    The parent stops the workers on Ctrl-C, so they ignore SIGINT (the terminal sends it to the
    whole process group); if it is killed outright, they end too (:func:`_die_with_parent`).
    ``NUMBA_NUM_THREADS`` is set and numba's configuration reloaded here, before the first
    parallel kernel launches numba's threads.
    """
    global _progress_queue
    _die_with_parent(parent_pid)
    _progress_queue = progress_queue
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ["NUMBA_NUM_THREADS"] = str(numba_threads)
    from numba.core import config  # the core may use numba; here only for its thread count

    try:
        config.reload_config()
    except RuntimeError:  # threads already launched: limit this thread's use of them
        pass
    _limit_numba_threads(numba_threads)


#: Exit status of a worker whose parent died (nobody reads it: the parent is gone).
_ORPHANED_EXIT = 1
#: How often a worker checks that its parent is alive, s.
_PARENT_POLL_S = 0.5
#: prctl option: the signal a process gets when its parent dies (linux/prctl.h).
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
    """Make this worker end when the sweep process ``parent_pid`` ends, however it ends.

    A worker blocked on the pool's call queue never sees the parent go: forked siblings hold
    the queue's write end open, so no end-of-file arrives (a ``kill -9`` of ``liaison sweep``
    left its workers idle forever). On Linux the kernel sends SIGKILL when the parent dies
    (``PR_SET_PDEATHSIG``; it fires when the parent's *thread* that created the worker ends,
    and concurrent.futures (3.11) starts workers in the thread calling ``submit``, the one
    running :func:`run_cases`, which outlives the pool). On every platform, a daemon thread
    also polls the parent every 0.5 s (a numba kernel holds the GIL that thread needs until
    it returns, which is why the signal comes first where there is one).
    """
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the watchdog remains
            pass
    if not _parent_alive(parent_pid):  # it died before the signal was armed
        os._exit(_ORPHANED_EXIT)
    threading.Thread(
        target=_watch_parent, args=(parent_pid,), name="liaison-parent-watch", daemon=True
    ).start()


def _parent_alive(parent_pid: int) -> bool:
    """True while the process that started this worker lives."""
    if os.name == "posix":
        # An orphan is re-parented (to init or a subreaper): the parent pid changes, which no
        # pid reuse can fake.
        return os.getppid() == parent_pid
    parent = multiprocessing.parent_process()  # spawn elsewhere: its sentinel is a handle
    return parent is None or parent.is_alive()


def _watch_parent(parent_pid: int) -> None:
    while True:
        time.sleep(_PARENT_POLL_S)
        if not _parent_alive(parent_pid):
            os._exit(_ORPHANED_EXIT)


#: Thread counts of the BLAS libraries numpy may use: 1 in spawned workers (set before they
#: start, since a BLAS library reads them when it loads).
_BLAS_THREADS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _limit_numba_threads(n_threads: int) -> None:
    """Use at most ``n_threads`` numba threads in the calling thread's parallel regions."""
    import numba
    from numba.core import config

    numba.set_num_threads(max(1, min(n_threads, config.NUMBA_NUM_THREADS)))


def _pool_task(task: CaseTask, prepare: Prepare, finish: Finish | None) -> CaseOutcome:
    return run_case(task, prepare, _queue_progress, finish)


def _queue_progress(name: str, done: int, total: int) -> None:
    if _progress_queue is not None:
        _progress_queue.put((name, done, total))


__all__ = [
    "SEED_MODES",
    "SWEEP_MODES",
    "CaseOutcome",
    "CaseTask",
    "SweepAxis",
    "SweepCase",
    "case_seed",
    "expand_sweep",
    "name_hash",
    "run_case",
    "run_cases",
]
