"""kill -9 trials of `liaison run` and `liaison sweep` (issue 10, "Nothing lost").

Each trial starts the command as a subprocess (in a session of its own), SIGKILLs it, and
checks that

(a) the output path holds nothing or a complete results file, read fully with the readers of
    ``liaison_cli.results`` (a sweep's finished part files too);
(b) no process of the killed tree (workers, the multiprocessing resource tracker) is alive
    5 s after the kill: the tree is sampled from /proc until the kill, and every process of
    the killed session is looked for afterwards;
(c) after the same command is run again to completion, no temporary (``*.tmp-*``) and no
    part file is left.

`run` is killed at a random time of the whole command or, in every other trial, inside the
HDF5 write: the temporary's creation is seen at once (inotify, else polling every ms) and the
kill lands at a random point of the write window measured on a calibration run. `sweep` is
killed the same two ways (its windows: the part files and the merged file; its random times
start once its workers exist, on the calibration run). Every third trial starts over an
earlier output (`run`: a complete file; `sweep`: a file of one of its three cases). The
processes left after the commands that end normally (calibration, earlier runs, reruns) are
counted too.

    python tests/fault/kill_trials.py --trials 20            # both commands, 20 trials each
    python tests/fault/kill_trials.py --trials 5 --only run

Linux only (/proc). ``tests/fault/test_kill.py`` runs a few trials of each in the suite.
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import os
import random
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BASELINE = REPO / "scenarios" / "paper" / "baseline.yaml"
#: How long the killed tree has to disappear (the issue's acceptance).
GRACE_S = 5.0
TEMPORARY_MARK = ".tmp-"


# --------------------------------------------------------------------------- /proc


@dataclasses.dataclass(frozen=True, slots=True)
class Proc:
    """One process as /proc shows it: pid, start time (clock ticks since boot: with the pid,
    an identity no pid reuse can fake), parent, session, state, command name."""

    pid: int
    start: int
    ppid: int
    session: int
    state: str
    name: str


def processes() -> dict[int, Proc]:
    """Every process on the machine, by pid."""
    found = {}
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            with open(f"/proc/{entry.name}/stat", "rb") as stat:
                data = stat.read().decode(errors="replace")
        except OSError:  # ended meanwhile
            continue
        name = data[data.index("(") + 1 : data.rindex(")")]
        fields = data[data.rindex(")") + 2 :].split()
        # fields[0] is stat field 3 (state): ppid 4, session 6, starttime 22
        found[int(entry.name)] = Proc(
            pid=int(entry.name),
            start=int(fields[19]),
            ppid=int(fields[1]),
            session=int(fields[3]),
            state=fields[0],
            name=name,
        )
    return found


def descendants(root: int, table: dict[int, Proc]) -> dict[int, Proc]:
    """``root`` and every process below it in ``table``."""
    children: dict[int, list[int]] = {}
    for proc in table.values():
        children.setdefault(proc.ppid, []).append(proc.pid)
    tree, todo = {}, [root]
    while todo:
        pid = todo.pop()
        if pid in table and pid not in tree:
            tree[pid] = table[pid]
            todo.extend(children.get(pid, ()))
    return tree


def living(procs: Sequence[Proc], session: int | None = None) -> list[Proc]:
    """The processes of ``procs`` still running (same pid and start time, not a zombie), and
    any other living process of ``session``."""
    table = processes()
    alive = [
        table[p.pid]
        for p in procs
        if p.pid in table and table[p.pid].start == p.start and table[p.pid].state not in "ZX"
    ]
    if session is not None:
        seen = {p.pid for p in alive}
        alive += [
            p
            for p in table.values()
            if p.session == session and p.state not in "ZX" and p.pid not in seen
        ]
    return alive


class TreeSampler:
    """Collect, until stopped, every process that was ever below ``root`` (sampled every
    ``interval_s``): the tree as it was just before the kill."""

    def __init__(self, root: int, interval_s: float = 0.03):
        self.root, self.interval_s = root, interval_s
        self.seen: dict[tuple[int, int], Proc] = {}
        self.first_child_at: float | None = None  # monotonic time a descendant was first seen
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def sample(self) -> None:
        tree = descendants(self.root, processes())
        if len(tree) > 1 and self.first_child_at is None:
            self.first_child_at = time.monotonic()
        for proc in tree.values():
            self.seen[(proc.pid, proc.start)] = proc

    def _run(self) -> None:
        while not self._stop.is_set():
            self.sample()
            self._stop.wait(self.interval_s)

    def stop(self) -> list[Proc]:
        self._stop.set()
        self._thread.join()
        self.sample()
        return list(self.seen.values())


# --------------------------------------------------------------------------- file events


class Watcher:
    """Report at once when a temporary (``*.tmp-*``) appears in or under a directory.

    inotify through ctypes (Linux); where it is unavailable, scanning every millisecond.
    Subdirectories created later (a sweep's ``<output>.parts``) are watched as they appear.
    """

    IN_CREATE, IN_MOVED_FROM, IN_DELETE, IN_ISDIR = 0x100, 0x40, 0x200, 0x40000000

    def __init__(self, directory: Path):
        self.directory = directory
        self._fd = -1
        self._watches: dict[int, Path] = {}
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            self._libc = libc
            fd = libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
            if fd >= 0:
                self._fd = fd
                self._add(directory)
        except (OSError, AttributeError):
            self._fd = -1

    def _add(self, directory: Path) -> None:
        mask = self.IN_CREATE | self.IN_MOVED_FROM | self.IN_DELETE
        wd = self._libc.inotify_add_watch(self._fd, os.fsencode(directory), mask)
        if wd >= 0:
            self._watches[wd] = directory

    def temporaries(self) -> list[Path]:
        """The temporaries present now (a scan, whatever the mechanism)."""
        return [p for p in self.directory.rglob(f"*{TEMPORARY_MARK}*") if p.is_file()]

    def wait_for_temporary(self, timeout_s: float, stop: Callable[[], bool]) -> Path | None:
        """Block until a temporary is created (returned), ``stop()`` is true or the timeout."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not stop():
            if self._fd < 0:
                found = self.temporaries()
                if found:
                    return found[0]
                time.sleep(0.001)
                continue
            ready, _, _ = select.select([self._fd], [], [], 0.05)
            if ready:
                created = self._events()
                if created:
                    return created
            else:
                found = self.temporaries()  # created before a new directory's watch
                if found:
                    return found[0]
        return None

    def _events(self) -> Path | None:
        try:
            data = os.read(self._fd, 65536)
        except BlockingIOError:
            return None
        offset, created = 0, None
        while offset + 16 <= len(data):
            wd, mask, _, length = struct.unpack_from("iIII", data, offset)
            name = data[offset + 16 : offset + 16 + length].rstrip(b"\0").decode()
            offset += 16 + length
            path = self._watches.get(wd, self.directory) / name
            if mask & self.IN_CREATE and mask & self.IN_ISDIR:
                self._add(path)
            elif mask & self.IN_CREATE and TEMPORARY_MARK in name and created is None:
                created = path
        return created

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


# --------------------------------------------------------------------------- commands


def write_run_scenario(directory: Path, *, hours: float = 48.0, runs: int = 24) -> Path:
    """The paper baseline cut to ``hours`` and ``runs`` (a copy in ``directory``)."""
    text = BASELINE.read_text()
    cuts = {
        "duration_s: 1209600.0": f"duration_s: {hours * 3600.0}",
        "runs: 100 ": f"runs: {runs} ",
        "after_day: 6 ": f"after_day: {hours / 48.0} ",
    }
    for old, new in cuts.items():
        if old not in text:
            raise RuntimeError(f"{BASELINE} no longer holds {old!r}: update write_run_scenario")
        text = text.replace(old, new)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "scenario.yaml"
    path.write_text(text)
    return path


def write_sweep_file(directory: Path, *, hours: float = 12.0, runs: int = 4) -> Path:
    """Three cases of the baseline cut to ``hours`` (as tests/cli/test_sweep.py builds)."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "sweep.yaml"
    path.write_text(
        f"name: kill-trials\nbase: {BASELINE}\nseed: 11\nruns: {runs}\nmode: zip\n"
        f"set: {{duration_s: {hours * 3600.0}, output.after_day: {hours / 48.0}, "
        "output.store_every_s: 600.0}\n"
        "axes:\n"
        "  links[0].measurements: [[range], [range], [range_rate]]\n"
        "  links[0].cadence_s: [60, 120, 60]\n"
        "names: [range-60s, range-120s, range-rate]\n"
    )
    return path


@dataclasses.dataclass(frozen=True, slots=True)
class Command:
    """One command under trial: its argv (after ``python -m liaison_cli``), its output, and
    how to read that output fully."""

    kind: str  # "run" or "sweep"
    args: tuple[str, ...]
    output: Path
    workdir: Path
    #: Extra arguments of the run that makes the earlier output of a "prior" trial.
    prior_args: tuple[str, ...] = ()

    def argv(self, extra: Sequence[str] = ()) -> list[str]:
        return [sys.executable, "-m", "liaison_cli", *self.args, *extra]


def run_command(workdir: Path, **cut) -> Command:
    output = workdir / "out" / "results.h5"
    scenario = write_run_scenario(workdir, **cut)
    return Command("run", ("run", str(scenario), "-o", str(output), "--no-plots"), output, workdir)


def sweep_command(workdir: Path, *, workers: int = 3, **cut) -> Command:
    output = workdir / "out" / "sweep.h5"
    sweep = write_sweep_file(workdir, **cut)
    args = ("sweep", str(sweep), "-o", str(output), "--workers", str(workers))
    # an earlier sweep that ran one case: the killed one resumes it and computes the others
    return Command("sweep", args, output, workdir, prior_args=("--case", "range-60s"))


def environment() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def start(command: Command, extra: Sequence[str] = ()) -> subprocess.Popen:
    """Start the command in a session of its own (every descendant is findable afterwards by
    its session id); its stderr goes to ``<workdir>/stderr.txt``, not a pipe, which a
    descendant that outlives it would hold open."""
    command.output.parent.mkdir(parents=True, exist_ok=True)
    with open(command.workdir / "stderr.txt", "wb") as stderr:
        return subprocess.Popen(
            command.argv(extra),
            cwd=command.workdir,
            env=environment(),
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            start_new_session=True,
        )


def stderr_of(command: Command) -> str:
    return (command.workdir / "stderr.txt").read_text(errors="replace")


def wait_gone(procs: Sequence[Proc], session: int, since: float) -> tuple[list[Proc], float]:
    """Wait up to GRACE_S after ``since`` for ``procs`` and the rest of ``session`` to end;
    return those still alive and when the last one went (s after ``since``)."""
    while time.monotonic() < since + GRACE_S and living(procs, session=session):
        time.sleep(0.05)
    still = living(procs, session=session)
    return still, time.monotonic() - since


def finish_off(procs: Sequence[Proc]) -> None:
    """SIGKILL what a trial left alive, so that it does not weigh on the next one."""
    for p in procs:
        try:
            os.kill(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@dataclasses.dataclass(frozen=True, slots=True)
class Completed:
    """A command run to its end: exit code, stderr, wall time, when its first descendant
    appeared (s after the start; None if it had none), and the processes of its session
    still alive GRACE_S after it ended (killed then)."""

    code: int
    stderr: str
    total_s: float
    first_child_s: float | None
    left: list[Proc]


def complete(command: Command, extra: Sequence[str] = (), timeout_s: float = 600.0) -> Completed:
    """Run the command to its end (see Completed)."""
    begin = time.monotonic()
    proc = start(command, extra)
    sampler = TreeSampler(proc.pid, interval_s=0.02)
    code = proc.wait(timeout=timeout_s)
    ended = time.monotonic()
    tree = [p for p in sampler.stop() if p.pid != proc.pid]
    still, _ = wait_gone(tree, proc.pid, ended)
    finish_off(still)
    first = None if sampler.first_child_at is None else sampler.first_child_at - begin
    return Completed(code, stderr_of(command), ended - begin, first, still)


# --------------------------------------------------------------------------- checks


def read_fully(command: Command) -> str:
    """Read the output with liaison's readers, every array; return what it holds:
    ``"none"``, ``"complete"``, or ``"CORRUPT: <error>"``. A sweep's finished part files are
    read too."""
    from liaison_cli.results import read_campaign, read_overview, read_summary
    from liaison_cli.results.sweep_file import case_group, parts_directory, read_sweep

    problems = []
    parts = parts_directory(command.output)
    if command.kind == "sweep" and parts.is_dir():
        for part in sorted(parts.glob("*.h5")):
            try:
                read_campaign(part)
            except Exception as error:  # any failure is a finding, reported
                problems.append(f"part {part.name}: {type(error).__name__}: {error}")
    if not command.output.exists():
        return "none" if not problems else "CORRUPT: " + "; ".join(problems)
    try:
        if command.kind == "run":
            read_campaign(command.output)
            read_summary(command.output)
            read_overview(command.output)
        else:
            sweep = read_sweep(command.output)
            for case in sweep.cases:
                if case.ok:
                    read_campaign(command.output, group=case_group(case.name))
    except Exception as error:
        problems.append(f"{type(error).__name__}: {error}")
    return "complete" if not problems else "CORRUPT: " + "; ".join(problems)


def leftovers(command: Command) -> list[Path]:
    """Temporaries and part files under the output's directory."""
    from liaison_cli.results.sweep_file import parts_directory

    found = [p for p in command.output.parent.rglob(f"*{TEMPORARY_MARK}*")]
    parts = parts_directory(command.output)
    if parts.exists():
        found += [p for p in parts.rglob("*") if p not in found] or [parts]
    return sorted(found)


# --------------------------------------------------------------------------- trials


@dataclasses.dataclass(slots=True)
class Calibration:
    """What a complete run of the command takes: wall time, and the lifetime of each of its
    temporaries (the write windows)."""

    total_s: float
    windows_s: list[float]
    first_child_s: float | None = None  # when its first worker appeared
    left_after_exit: int = 0  # processes of its session alive GRACE_S after it exited


def calibrate(command: Command) -> Calibration:
    """Run the command to completion, timing it and its temporaries' lives."""
    lives: dict[str, float] = {}
    windows: list[float] = []
    stop = threading.Event()

    def watch() -> None:
        while not stop.is_set():
            now = time.monotonic()
            present = {p.name for p in command.output.parent.rglob(f"*{TEMPORARY_MARK}*")}
            for name in present - lives.keys():
                lives[name] = now
            for name in [n for n in lives if n not in present and lives[n] >= 0]:
                windows.append(now - lives[name])
                lives[name] = -1.0
            time.sleep(0.001)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    done = complete(command)
    stop.set()
    watcher.join()
    if done.code != 0:
        raise RuntimeError(
            f"calibration run of {command.kind} failed ({done.code}): {done.stderr[-2000:]}"
        )
    reset(command)
    return Calibration(
        total_s=done.total_s,
        windows_s=windows or [0.01],
        first_child_s=done.first_child_s,
        left_after_exit=len(done.left),
    )


def reset(command: Command) -> None:
    """Remove the command's outputs (a fresh start for the next trial)."""
    import shutil

    shutil.rmtree(command.output.parent, ignore_errors=True)


@dataclasses.dataclass(slots=True)
class Trial:
    kind: str
    mode: str  # "write" (inside a write window) or "random"
    had_output: bool  # an output existed before the killed command started (prior_args)
    kill_at_s: float = 0.0  # after the start
    during_write: bool = False  # a temporary existed at the kill
    exited_first: bool = False  # the command ended before the kill
    tree: int = 0  # processes of the tree seen before the kill
    left: int = 0  # alive GRACE_S after the kill
    left_names: str = ""
    gone_after_s: float = 0.0  # when the last one of the tree disappeared
    left_after_exits: int = 0  # alive GRACE_S after a run that ended normally (prior, rerun)
    output: str = ""  # after the kill: none / complete / CORRUPT ...
    temporaries_after_kill: int = 0
    rerun_code: int = 0
    rerun_output: str = ""
    stray_after_rerun: int = 0
    stray_names: str = ""
    error: str = ""

    @property
    def ok(self) -> bool:
        return (
            not self.output.startswith("CORRUPT")
            and self.left == 0
            and self.left_after_exits == 0
            and self.rerun_code == 0
            and self.rerun_output == "complete"
            and self.stray_after_rerun == 0
            and not self.error
        )


def kill_trial(
    command: Command,
    calibration: Calibration,
    *,
    mode: str,
    had_output: bool,
    rng: random.Random,
) -> Trial:
    """One trial: start, SIGKILL (in a write window, or at a random time), check (a), (b),
    rerun, check (c)."""
    trial = Trial(kind=command.kind, mode=mode, had_output=had_output)
    reset(command)
    if had_output:
        prior = complete(command, command.prior_args)
        trial.left_after_exits += len(prior.left)
        if prior.code != 0:
            trial.error = f"preparing run failed ({prior.code}): {prior.stderr[-300:]}"
            return trial
    command.output.parent.mkdir(parents=True, exist_ok=True)
    watcher = Watcher(command.output.parent)
    begin = time.monotonic()
    proc = start(command)
    sampler = TreeSampler(proc.pid)
    try:
        if mode == "write":
            created = watcher.wait_for_temporary(
                timeout_s=calibration.total_s * 5 + 30, stop=lambda: proc.poll() is not None
            )
            if created is not None:
                window = rng.choice(calibration.windows_s)
                time.sleep(rng.uniform(0.0, window))
        else:  # while it works: for a sweep, once its workers exist
            earliest = calibration.first_child_s or 0.05
            deadline = begin + rng.uniform(earliest, calibration.total_s)
            while time.monotonic() < deadline and proc.poll() is None:
                time.sleep(0.005)
        trial.during_write = bool(watcher.temporaries())
        tree = sampler.stop()
        trial.kill_at_s = time.monotonic() - begin
        trial.exited_first = proc.poll() is not None
        if not trial.exited_first:
            os.kill(proc.pid, signal.SIGKILL)
        killed_at = time.monotonic()
        proc.wait()
    finally:
        watcher.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    trial.tree = len(tree)
    still, trial.gone_after_s = wait_gone(
        [p for p in tree if p.pid != proc.pid], proc.pid, killed_at
    )
    trial.left = len(still)
    trial.left_names = ",".join(f"{p.pid}:{p.name}" for p in still)
    finish_off(still)
    trial.output = read_fully(command)
    trial.temporaries_after_kill = len(
        [p for p in command.output.parent.rglob(f"*{TEMPORARY_MARK}*")]
    )
    rerun = complete(command)
    trial.left_after_exits += len(rerun.left)
    trial.rerun_code = rerun.code
    if rerun.code != 0:
        trial.error = f"rerun exit {rerun.code}: {rerun.stderr.strip().splitlines()[-1:]}"
    trial.rerun_output = read_fully(command)
    stray = leftovers(command)
    trial.stray_after_rerun = len(stray)
    trial.stray_names = ",".join(p.name for p in stray)
    return trial


def trials_of(
    command: Command, n: int, *, seed: int, on_trial: Callable[[int, Trial], None] | None = None
) -> tuple[Calibration, list[Trial]]:
    """Calibrate, then ``n`` trials: even ones inside a write window, odd ones at a random
    time; every third one over a complete output from an earlier run."""
    rng = random.Random(seed)
    calibration = calibrate(command)
    results = []
    for i in range(n):
        trial = kill_trial(
            command,
            calibration,
            mode="write" if i % 2 == 0 else "random",
            had_output=i % 3 == 2,
            rng=rng,
        )
        results.append(trial)
        if on_trial is not None:
            on_trial(i, trial)
    return calibration, results


# --------------------------------------------------------------------------- report

_COLUMNS = (
    ("#", 3),
    ("kind", 5),
    ("mode", 6),
    ("prior", 5),
    ("kill s", 7),
    ("in write", 8),
    ("tree", 4),
    ("left@5s", 7),
    ("gone s", 6),
    ("left@end", 8),
    ("output after kill", 18),
    ("tmp", 3),
    ("rerun", 5),
    ("stray", 5),
    ("ok", 3),
)


def header() -> str:
    return "  ".join(name.ljust(width) for name, width in _COLUMNS)


def row(i: int, t: Trial) -> str:
    cells = (
        str(i + 1),
        t.kind,
        t.mode,
        "yes" if t.had_output else "no",
        f"{t.kill_at_s:.3f}",
        "yes" if t.during_write else ("ended" if t.exited_first else "no"),
        str(t.tree),
        str(t.left),
        f"{t.gone_after_s:.2f}",
        str(t.left_after_exits),
        t.output[:18],
        str(t.temporaries_after_kill),
        str(t.rerun_code),
        str(t.stray_after_rerun),
        "ok" if t.ok else "BAD",
    )
    line = "  ".join(c.ljust(w) for c, (_, w) in zip(cells, _COLUMNS, strict=True))
    details = [x for x in (t.left_names, t.stray_names, t.error) if x]
    if t.output.startswith("CORRUPT"):
        details.insert(0, t.output)
    return line + ("\n    " + "; ".join(details) if details else "")


def totals(kind: str, calibration: Calibration, trials: Sequence[Trial]) -> str:
    corrupt = sum(t.output.startswith("CORRUPT") or t.rerun_output != "complete" for t in trials)
    return (
        f"{kind}: {len(trials)} trials ({sum(t.mode == 'write' for t in trials)} aimed at a write, "
        f"{sum(t.during_write for t in trials)} killed with a temporary present, "
        f"{sum(t.exited_first for t in trials)} ended before the kill); "
        f"corrupt outputs {corrupt}; processes left {GRACE_S:g} s after the kill "
        f"{sum(t.left for t in trials)} (of {sum(max(t.tree - 1, 0) for t in trials)} "
        f"descendants seen; slowest gone after {max(t.gone_after_s for t in trials):.2f} s); "
        f"processes left {GRACE_S:g} s after a normal end (calibration, earlier runs, reruns) "
        f"{calibration.left_after_exit + sum(t.left_after_exits for t in trials)}; "
        f"stray temporaries/parts after the rerun {sum(t.stray_after_rerun for t in trials)}; "
        f"reruns failed {sum(t.rerun_code != 0 for t in trials)}; "
        f"temporaries the kills left (removed by the reruns) "
        f"{sum(t.temporaries_after_kill for t in trials)}. Calibration: "
        f"{calibration.total_s:.2f} s per command, write windows "
        f"{min(calibration.windows_s) * 1e3:.0f}-{max(calibration.windows_s) * 1e3:.0f} ms"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=20, help="trials per command")
    parser.add_argument("--only", choices=("run", "sweep"), help="one command only")
    parser.add_argument("--seed", type=int, default=20261217, help="random kill times")
    parser.add_argument("--keep", action="store_true", help="keep the work directory")
    args = parser.parse_args(argv)
    if not Path("/proc/self/stat").exists():
        print("kill trials need Linux (/proc)", file=sys.stderr)
        return 2
    workdir = Path(tempfile.mkdtemp(prefix="liaison-kill-trials-"))
    summaries, all_ok = [], True
    try:
        for kind in ("run", "sweep"):
            if args.only and kind != args.only:
                continue
            command = (run_command if kind == "run" else sweep_command)(workdir / kind)
            print(f"\n{kind}: {' '.join(command.args)}", flush=True)
            print(header(), flush=True)
            calibration, trials = trials_of(
                command,
                args.trials,
                seed=args.seed,
                on_trial=lambda i, t: print(row(i, t), flush=True),
            )
            summaries.append(totals(kind, calibration, trials))
            all_ok &= all(t.ok for t in trials)
    finally:
        if not args.keep:
            import shutil

            shutil.rmtree(workdir, ignore_errors=True)
    print()
    for line in summaries:
        print(line)
    return 0 if all_ok else 1


if __name__ == "__main__":
    sys.exit(main())
