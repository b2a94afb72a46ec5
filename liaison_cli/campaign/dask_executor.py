"""The cases of a sweep on a Dask distributed cluster: :class:`DaskExecutor` (issue 14;
docs/design/distributed.md), the third :class:`~liaison_cli.campaign.executors.Executor` beside
``Serial`` and ``LocalPool``.

One Dask task per case (the case's task: its scenario text, which holds its seed and runs),
submitted to a scheduler (``tcp://host:8786``: ``dask scheduler``, Kubernetes, SLURM through
dask-jobqueue, Coiled ...) or to a ``LocalCluster`` of N worker processes started here
(``local:N``); outcomes are gathered as they complete (each task's done callback) and yielded
in the caller's thread, which alone writes files. Workers report the start and the runs of
their case as Dask events on a topic owned by the run (``Worker.log_event`` ->
``Client.subscribe_topic``); events and ends go to one queue of the run, on which the caller's
thread waits: no module global, no polling interval.

Workers are set up by :class:`LiaisonWorkerPlugin` (numba threads per case; the numba cache is
the per-user one liaison's import chooses on the worker, docs/design/numba.md), and checked
against this client: the liaison version, the fingerprint of its sources and the numerical
libraries must agree, else the sweep stops with :class:`ClusterError` before (or as soon as a
late worker takes) a case. Faults: a worker that dies mid-case (killed, out of memory) has its
case run again on another worker, at most ``retries`` times (then a failed ``WorkerDied``
outcome); a case that fails for a scientific reason comes back as a failed outcome and is never
retried; an unreachable scheduler is a :class:`ClusterError` after ``connect_timeout_s``.

``distributed`` is an optional dependency (``pip install "liaison-cli[dask]"``): this module
imports it, and nothing imports this module unless a sweep asks for a scheduler.
"""

from __future__ import annotations

import contextlib
import logging
import queue as queue_module
import re
import threading
import time
import uuid
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import distributed
from distributed.diagnostics.plugin import WorkerPlugin

from liaison_cli.campaign.executors import (
    CaseOutcome,
    CaseTask,
    LanesCallback,
    ProgressCallback,
    StartCallback,
    Work,
    _check_count,
    _fork_context,
    _limit_numba_threads,
    _watch_parent,
)
from liaison_cli.errors import InputError, LiaisonError

#: The plugin's name on every worker.
PLUGIN_NAME = "liaison-worker"
#: How often the worker count is asked of the scheduler during a run, s.
_LANES_POLL_S = 2.0
#: What a task's done callback puts on the run's event queue in place of a timestamp.
_ENDED = object()
#: ``local`` or ``local:N``.
_LOCAL = re.compile(r"local(?::(?P<n>[0-9]+))?")
#: What a scheduler address looks like (Dask's comm schemes).
_ADDRESS = re.compile(r"(tcp|tls|ucx|ws|wss|inproc)://\S+")


class ClusterError(LiaisonError):
    """The cluster cannot run this sweep: scheduler unreachable, workers of other software."""


class UnreachableScheduler(ClusterError, InputError):
    """The ``--scheduler`` address answers not (CLI exit code 2, like any bad input: nothing
    was run)."""


def parse_scheduler(text: str) -> tuple[str | None, int | None]:
    """Return ``(address, None)`` for a scheduler address, ``(None, n)`` for ``local[:n]``
    (``n`` None: the CPU count).

    Raises
    ------
    InputError
        For anything else (naming what was expected).
    """
    text = text.strip()
    local = _LOCAL.fullmatch(text)
    if local:
        n = local.group("n")
        if n is not None and int(n) < 1:
            raise InputError(f"--scheduler local:N needs N >= 1 worker processes, got {text!r}")
        return None, None if n is None else int(n)
    if _ADDRESS.fullmatch(text):
        return text, None
    raise InputError(
        "--scheduler expects a Dask scheduler address (e.g. tcp://host:8786) or local[:N] "
        f"(a LocalCluster of N worker processes), got {text!r}"
    )


def worker_identity() -> dict[str, str]:
    """Return what must agree between the client and every worker: liaison's version and
    source fingerprint (docs/design/numba.md), the versions of Python's numerical libraries."""
    import platform

    import numba
    import numpy
    import scipy

    from liaison_cli import __version__, source_fingerprint

    return {
        "liaison": __version__,
        "liaison sources": source_fingerprint(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
    }


def _identity_on_worker() -> dict[str, str]:
    """:func:`worker_identity` as the worker computes it (sent by reference: it runs the
    worker's own liaison, whatever this process has)."""
    return worker_identity()


def identity_mismatch(client: dict[str, str], worker: dict[str, str]) -> str | None:
    """Return ``"liaison 0.2.0 (this client 0.1.0), ..."`` for what differs, None if nothing."""
    differ = [
        f"{key} {worker.get(key)} (this client: {value})"
        for key, value in client.items()
        if worker.get(key) != value
    ]
    return ", ".join(differ) if differ else None


class WorkerMismatch(ClusterError):
    """A worker runs other software than the client (raised on the worker, re-raised here)."""


class LiaisonWorkerPlugin(WorkerPlugin):
    """Set a Dask worker up for liaison's cases: numba threads per case, its identity.

    ``setup`` runs in each worker process when the plugin is registered, and in every worker
    that joins later. It imports liaison (which points numba's cache at the worker user's own
    cache directory, docs/design/numba.md), sets numba's thread pool to ``numba_threads``
    while no parallel kernel has launched it yet, and keeps the worker's identity; each case
    then limits its own thread's parallel regions to ``numba_threads`` (numba's count is per
    thread) and checks the identity against the client's.

    ``watch_parent`` (a ``local:N`` cluster's workers, processes of the client): the worker
    also ends when the client does, however it ends. Distributed's own check (a pipe from the
    parent) misses it with forked workers, each of which holds copies of the others' pipe
    ends: a SIGKILLed client could leave both workers running (seen in a full test run,
    tests/cluster/test_dask_sweep.py). A daemon thread polls the parent pid every 0.5 s, as
    the local pool's workers do (campaign/executors.py ``_die_with_parent``).
    """

    name = PLUGIN_NAME
    idempotent = False

    def __init__(self, numba_threads: int, *, watch_parent: bool = False):
        self.numba_threads = int(numba_threads)
        self.watch_parent = bool(watch_parent)
        self.identity: dict[str, str] = {}
        self.numba_cache_dir = ""

    def setup(self, worker: Any) -> None:
        import os

        from numba.core import config

        os.environ["NUMBA_NUM_THREADS"] = str(self.numba_threads)
        with contextlib.suppress(RuntimeError):  # threads launched already: per case below
            config.reload_config()
        self.identity = worker_identity()
        self.numba_cache_dir = os.environ.get("NUMBA_CACHE_DIR", "")
        if self.watch_parent:
            import threading

            threading.Thread(
                target=_watch_parent,
                args=(os.getppid(),),
                name="liaison-parent-watch",
                daemon=True,
            ).start()


@dataclass(frozen=True, slots=True)
class _OnWorker:
    """The function a Dask task runs: check the worker, set its numba threads, report the
    start and runs of the case on ``topic``, run ``work`` (whose outcome is the task's
    result)."""

    work: Work
    topic: str
    identity: dict[str, str]
    numba_threads: int

    def __call__(self, task: CaseTask) -> CaseOutcome:
        worker = distributed.get_worker()
        plugin = worker.plugins.get(PLUGIN_NAME)
        identity = plugin.identity if plugin is not None and plugin.identity else None
        mismatch = identity_mismatch(self.identity, identity or worker_identity())
        if mismatch:
            raise WorkerMismatch(f"worker {worker.address} runs {mismatch}")
        _limit_numba_threads(self.numba_threads)
        topic = self.topic
        worker.log_event(topic, {"event": "start", "name": task.name, "worker": worker.address})

        def report(name: str, done: int, total: int) -> None:
            worker.log_event(
                topic, {"event": "progress", "name": name, "done": done, "total": total}
            )

        return self.work(task, report)


class DaskExecutor:
    """Run the cases on a Dask cluster: a scheduler's address, or a LocalCluster started here.

    Parameters
    ----------
    scheduler : str
        ``tcp://host:port`` (any Dask address), or ``local`` / ``local:N`` for a
        ``LocalCluster`` of N worker processes (default: the CPU count) of one Dask thread.
    threads : int
        Numba threads of each case on its worker (:class:`LiaisonWorkerPlugin`).
    retries : int
        Times a case is run again after its worker died (or its task raised, which is not a
        scientific failure: those are failed outcomes, never retried), >= 0.
    connect_timeout_s : float
        How long to try to reach the scheduler, s.
    background_close : bool
        With ``local[:N]``: finish the cluster's shutdown in a background thread after the
        iteration, until :meth:`close` (see Notes); by default the iteration waits for it.

    Notes
    -----
    A worker that dies is replaced by its nanny (``dask worker`` starts one by default) and the
    scheduler gives its case to a worker; the client counts each case's starts and stops a
    case after ``1 + retries`` of them (with a ``LocalCluster`` the scheduler's own
    ``allowed_failures`` is set to ``retries`` as well). Dask workers should have one thread
    each (``dask worker --nthreads 1``): a case is a whole campaign, numba's threads are what
    parallelises it. Ending the iteration early cancels the cases not finished; a case a
    remote worker is computing then ends there and its result is dropped. With
    ``background_close`` (``liaison sweep``), a local cluster's shutdown, begun as the
    iteration ends (its workers take no case after), finishes in a background thread while the
    caller goes on (merges its results): :meth:`close` waits for it, and so does the
    interpreter's exit (not a daemon thread).
    """

    def __init__(
        self,
        scheduler: str,
        *,
        threads: int = 1,
        retries: int = 2,
        connect_timeout_s: float = 8.0,
        background_close: bool = False,
    ):
        self.address, self.n_local = parse_scheduler(scheduler)
        _check_count("threads", threads)
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise InputError(f"retries must be an integer >= 0, got {retries!r}")
        self.scheduler = scheduler
        self.threads = threads
        self.retries = retries
        self.connect_timeout_s = float(connect_timeout_s)
        self.background_close = bool(background_close)
        self._lanes = self.n_local or 1
        self._closing: threading.Thread | None = None

    def __repr__(self) -> str:
        return f"DaskExecutor({self.scheduler!r}, threads={self.threads}, retries={self.retries})"

    @property
    def lanes(self) -> int:
        """Cases at once: the workers of the local cluster, or those the scheduler had last."""
        return self._lanes

    def run(
        self,
        tasks: Sequence[CaseTask],
        work: Work,
        *,
        on_progress: ProgressCallback | None = None,
        on_start: StartCallback | None = None,
        on_lanes: LanesCallback | None = None,
    ) -> Iterator[CaseOutcome]:
        """Yield each case's outcome as it completes on the cluster, in the order they end.

        Raises
        ------
        UnreachableScheduler
            When the scheduler cannot be reached within ``connect_timeout_s``.
        ClusterError
            When a worker runs other software than this client (nothing is computed on it).
        """
        if not tasks:
            return
        with self._client() as client:
            run = _DaskRun(self, client, tasks, work, on_progress, on_start, on_lanes)
            yield from run.run(set_up=self.address is None)

    def close(self) -> None:
        """Wait until the last run's local cluster is shut down (``background_close``); at
        once if there is none. Called again, nothing to do."""
        closing, self._closing = self._closing, None
        if closing is not None:
            closing.join()

    @contextlib.contextmanager
    def _client(self) -> Iterator[Any]:
        if self.address is None:
            self.close()  # a previous run's cluster
            cluster = _start_local_cluster(self.n_local, self.retries, self.threads)
            try:
                with distributed.Client(cluster) as client:
                    client.wait_for_workers(len(cluster.workers), timeout=120)
                    yield client
            finally:
                # 60-130 ms: the nannies wait for their worker processes to exit
                self._closing = threading.Thread(
                    target=cluster.close, name="liaison-dask-close", daemon=False
                )
                self._closing.start()
                if not self.background_close:
                    self.close()
            return
        try:
            client = distributed.Client(self.address, timeout=self.connect_timeout_s)
        except (OSError, TimeoutError) as exc:
            raise UnreachableScheduler(
                f"cannot reach the Dask scheduler at {self.address} within "
                f"{self.connect_timeout_s:g} s ({type(exc).__name__}: {exc}); is `dask "
                "scheduler` running there, and the address (host and port) right?"
            ) from None
        try:
            yield client
        finally:
            client.close()


def _start_local_cluster(n_local: int | None, retries: int, numba_threads: int) -> Any:
    """Start a ``LocalCluster`` of ``n_local`` (default: the CPUs) worker processes of one
    Dask thread, each set up by :class:`LiaisonWorkerPlugin` as it starts.

    Its fixed cost is what ``local:N`` adds to a sweep on one machine
    (docs/design/distributed.md, "Overhead of Dask on one machine"), hence:

    * the workers are forked (Linux, while this process has started no numba thread, as the
      local pool's are): ready at once, where spawned ones import distributed, numpy, numba and
      liaison again. A worker that dies later is spawned again (Dask's default).
    * Dask's version report (``distributed.versions.get_versions``: package metadata read from
      disk, 20-140 ms) is made here first, so that the forked workers and the scheduler in this
      process find it cached instead of making it three times at once on registration.
    * the plugin is given to the workers as they start (``Worker(plugins=...)``, in each
      process in parallel; replacements get it too) instead of registered after a round trip;
      and the workers, forks or spawns of this very process, are not asked for their identity
      before the cases: each case still checks it (:class:`_OnWorker`).
    * the workers' statistical profiler (a stack sample every 10 ms, for the dashboard's
      profile plots: no dashboard here) is off, and the event loops' health check (a 20 ms
      tick, for a warning the silenced logs would not show) runs every second. Each of them
      takes the worker's GIL from the thread computing the case, which on a busy machine
      waits while the preempted holder gets a core back (with both off, the CI sweep's median
      was 5.6 s instead of 6.7 s, one run of 5 alternated repeats at a load of 3.5-3.9).
    """
    import os

    import dask
    from distributed.versions import get_versions

    n_workers = n_local or len(os.sched_getaffinity(0))
    method = "fork" if _fork_context() is not None else "spawn"
    get_versions()
    settings = {
        "distributed.worker.multiprocessing-method": method,
        "distributed.worker.profile.enabled": False,
        "distributed.admin.tick.interval": "1s",
    }
    with dask.config.set(settings):  # the workers inherit it
        return distributed.LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
            scheduler_kwargs={"allowed_failures": retries},
            plugins={LiaisonWorkerPlugin(numba_threads, watch_parent=True)},
        )


class _DaskRun:
    """One :meth:`DaskExecutor.run`: its client, futures, event topic and counts."""

    def __init__(
        self,
        executor: DaskExecutor,
        client: Any,
        tasks: Sequence[CaseTask],
        work: Work,
        on_progress: ProgressCallback | None,
        on_start: StartCallback | None,
        on_lanes: LanesCallback | None,
    ):
        self._executor = executor
        self._client = client
        self._tasks = tasks
        self._work = work
        self._on_progress = on_progress
        self._on_start = on_start
        self._on_lanes = on_lanes
        self._events: queue_module.SimpleQueue = queue_module.SimpleQueue()
        self._attempts: dict[str, int] = {}
        self._ended: set[str] = set()
        self._lanes_seen = -1

    def run(self, *, set_up: bool = False) -> Iterator[CaseOutcome]:
        """Yield the outcomes; ``set_up``: the workers have the plugin already (a local
        cluster's, given it as they started) and need no identity check before the cases."""
        client, executor = self._client, self._executor
        identity = worker_identity()
        if not set_up:
            self._check_workers(identity)
            client.register_plugin(LiaisonWorkerPlugin(executor.threads), name=PLUGIN_NAME)
        run_id = uuid.uuid4().hex[:12]
        topic = f"liaison-sweep-{run_id}"
        # One queue for the workers' events and the tasks' ends: the loop below sleeps until
        # either comes (no polling interval between a case's end and its outcome).
        client.subscribe_topic(topic, self._events.put)
        runner = _OnWorker(self._work, topic, identity, executor.threads)
        futures = {
            client.submit(
                runner,
                task,
                key=f"liaison-case-{run_id}-{i}",
                pure=False,
                retries=executor.retries,
            ): task
            for i, task in enumerate(self._tasks)
        }
        by_name = {task.name: future for future, task in futures.items()}
        for future in futures:
            future.add_done_callback(lambda f: self._events.put((_ENDED, f)))
        last_poll = -float("inf")
        try:
            while len(self._ended) < len(self._tasks):
                if time.monotonic() - last_poll >= _LANES_POLL_S:
                    last_poll = time.monotonic()
                    self._poll_lanes()
                wait_s = max(0.0, last_poll + _LANES_POLL_S - time.monotonic())
                stopped, ended = self._drain_events(by_name, wait_s=wait_s)
                for outcome in stopped:
                    yield outcome
                for future in ended:
                    task = futures[future]
                    if task.name in self._ended:
                        continue
                    outcome = self._outcome(future, task)
                    future.release()  # the worker's copy goes once we hold ours
                    stopped, later = self._drain_events(by_name)  # its start before its end
                    ended.extend(later)
                    self._ended.add(task.name)
                    if task.name not in self._attempts and self._on_start is not None:
                        self._on_start(task.name)
                    yield outcome
                    for outcome in stopped:
                        yield outcome
        finally:
            client.unsubscribe_topic(topic)
            pending = [f for f, t in futures.items() if t.name not in self._ended]
            if pending:
                client.cancel(pending)

    def _check_workers(self, identity: dict[str, str]) -> None:
        """Raise ClusterError when a connected worker runs other software than this client."""
        found = self._client.run(_identity_on_worker)
        bad = {
            address: mismatch
            for address, theirs in found.items()
            if (mismatch := identity_mismatch(identity, theirs))
        }
        if bad:
            lines = "; ".join(f"{address} runs {mismatch}" for address, mismatch in bad.items())
            raise ClusterError(
                f"{len(bad)} of {len(found)} Dask worker(s) run other software than this "
                f"client: {lines}. Install the same liaison (and numerical libraries) on the "
                "workers and the client, and restart the workers; nothing was computed."
            )

    def _poll_lanes(self) -> None:
        n = len(self._client.nthreads())
        if n != self._lanes_seen:
            self._lanes_seen = n
            self._executor._lanes = max(n, 1)
            if self._on_lanes is not None:
                self._on_lanes(n)

    def _drain_events(
        self, by_name: dict[str, Any], *, wait_s: float = 0.0
    ) -> tuple[list[CaseOutcome], list[Any]]:
        """Report the workers' events (waiting up to ``wait_s`` for the first); return failed
        outcomes of cases out of attempts, and the futures that ended."""
        stopped: list[CaseOutcome] = []
        ended: list[Any] = []
        try:
            item = self._events.get(timeout=wait_s) if wait_s > 0 else self._events.get_nowait()
        except queue_module.Empty:
            return stopped, ended
        while True:
            stamp, message = item
            if stamp is _ENDED:
                ended.append(message)
            else:
                self._event(message, by_name, stopped)
            try:
                item = self._events.get_nowait()
            except queue_module.Empty:
                return stopped, ended

    def _event(self, message: dict, by_name: dict[str, Any], stopped: list[CaseOutcome]) -> None:
        name = message.get("name")
        if name in self._ended or name not in by_name:
            return
        if message["event"] == "start":
            self._attempts[name] = attempts = self._attempts.get(name, 0) + 1
            if attempts > 1 + self._executor.retries:  # the scheduler would go on
                self._client.cancel([by_name[name]])
                self._ended.add(name)
                stopped.append(_died(name, attempts - 1))
                return
            if self._on_start is not None:
                self._on_start(name)
        elif message["event"] == "progress" and self._on_progress is not None:
            self._on_progress(name, message["done"], message["total"])

    def _outcome(self, future: Any, task: CaseTask) -> CaseOutcome:
        """The case's outcome, or a failed one for a task the cluster could not complete."""
        if future.status == "finished":
            return future.result()
        exception = future.exception() if future.status == "error" else None
        if isinstance(exception, WorkerMismatch):
            raise ClusterError(
                f"{exception}; install the same liaison (and numerical libraries) on the "
                "workers and the client. The cases finished so far are kept."
            ) from None
        if isinstance(exception, distributed.KilledWorker):
            return _died(task.name, self._attempts.get(task.name, 1))
        if exception is None:
            return CaseOutcome(
                name=task.name, error=f"Cancelled: the cluster dropped the case ({future.status})"
            )
        import traceback

        return CaseOutcome(
            name=task.name,
            error=f"{type(exception).__name__}: {exception} (after {self._executor.retries} "
            "retries)",
            traceback="".join(traceback.format_exception(exception)),
        )


def _died(name: str, deaths: int) -> CaseOutcome:
    return CaseOutcome(
        name=name,
        error=f"WorkerDied: the Dask workers running this case died {deaths} time(s) "
        "(killed, or out of memory); the sweep gave up on it after its --retries. Rerun the "
        "sweep to try again, on workers with more memory if that was the cause",
    )


__all__ = [
    "ClusterError",
    "DaskExecutor",
    "LiaisonWorkerPlugin",
    "UnreachableScheduler",
    "WorkerMismatch",
    "identity_mismatch",
    "parse_scheduler",
    "worker_identity",
]
