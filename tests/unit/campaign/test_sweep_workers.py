"""Sweep workers die with their parent (campaign/executors.py, _die_with_parent): a kill -9 of the
process running the sweep leaves no worker behind, forked or spawned, and the watchdog alone
suffices where there is no parent-death signal."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytestmark = pytest.mark.skipif(os.name != "posix", reason="parent pids and signals of POSIX")

#: A sweep of three cases whose prepare sleeps: 2 worker processes and the local lane, busy.
SWEEP = textwrap.dedent(
    """
    import sys, time
    from liaison_cli.campaign import executors, sweep

    def slow(payload):
        time.sleep(600)

    if __name__ == "__main__":
        if sys.argv[1] == "spawn":
            executors._fork_context = lambda: None  # as after a worker died: spawned workers
        tasks = [sweep.CaseTask(name=f"c{i}", payload=i, n_runs=1) for i in range(3)]
        list(sweep.run_cases(tasks, slow, executors.LocalPool(workers=3)))
    """
)

#: A process whose forked child runs only the watchdog thread (no parent-death signal).
WATCHDOG = textwrap.dedent(
    """
    import multiprocessing, os, threading, time
    from liaison_cli.campaign.executors import _watch_parent

    def child(parent):
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
        time.sleep(600)

    if __name__ == "__main__":
        process = multiprocessing.get_context("fork").Process(target=child, args=(os.getpid(),))
        process.start()
        print(process.pid, flush=True)
        time.sleep(600)
    """
)


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as stat:
                    fields = stat.read().rpartition(")")[2].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry))
    return found


def _running(pid: int) -> bool:
    """True unless ``pid`` is gone or a zombie (an orphan's corpse waits for init to reap it)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rpartition(")")[2].split()[0] not in ("Z", "X")
    except OSError:
        return False


def _gone_within(pids: list[int], seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if not any(map(_running, pids)):
            return True
        time.sleep(0.02)
    return False


def _kill_all(pids: list[int]) -> None:
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
@pytest.mark.parametrize("start", ["fork", "spawn"])
def test_a_killed_sweep_leaves_no_worker(tmp_path, start):
    script = tmp_path / "sweep_script.py"
    script.write_text(SWEEP)
    parent = subprocess.Popen([sys.executable, str(script), start])
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:  # two workers (spawn: and the resource tracker)
            workers = [pid for pid in _children(parent.pid) if _running(pid)]
            if len(workers) >= (2 if start == "fork" else 3):
                break
            time.sleep(0.05)
        assert len(workers) >= 2, f"the pool did not start: children {workers}"
        time.sleep(0.5 if start == "fork" else 3.0)  # spawned workers: past their imports
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        assert _gone_within(workers, 5.0), [pid for pid in workers if _running(pid)]
    finally:
        parent.kill()
        parent.wait()
        _kill_all(workers)


def test_the_watchdog_alone_ends_an_orphan(tmp_path):
    script = tmp_path / "watchdog_script.py"
    script.write_text(WATCHDOG)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    try:
        time.sleep(0.2)
        assert _running(child)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        assert _gone_within([child], 2.0)  # polled every 0.5 s
    finally:
        parent.kill()
        parent.wait()
        _kill_all([child])


def test_a_worker_whose_parent_is_already_gone_exits_at_once():
    code = "from liaison_cli.campaign.executors import _die_with_parent\n_die_with_parent(1)\n"
    result = subprocess.run(
        [sys.executable, "-c", code + "print('survived')"], capture_output=True, text=True
    )
    assert result.returncode == 1 and "survived" not in result.stdout
