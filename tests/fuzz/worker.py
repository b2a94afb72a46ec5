"""A fuzz worker: runs ``liaison`` commands in-process (typer's CliRunner) on case files sent
by its parent (:class:`fuzz.harness.Worker`), one case at a time, for many cases.

    python tests/fuzz/worker.py WORKDIR MEM_LIMIT_BYTES

Protocol: 8-byte big-endian length + pickle, both ways, on the process's original stdin and
stdout (fd 1 is then pointed at stderr, so a stray print cannot corrupt the protocol).
Request: ``{"data": bytes, "args": [..., "{file}", ...], "name": "case.yaml"}`` or ``None``
(quit).  Reply: a dict (see :func:`_run_case`).

Bounds.  Memory: after importing the CLI and running one warm-up case, the address space is
limited (``RLIMIT_AS``) to what the process already maps plus ``MEM_LIMIT_BYTES``; a case
that needs more gets a ``MemoryError`` (reported, and the worker retires), and the peak RSS
growth of every case is measured by resetting the high-water mark (``/proc/self/clear_refs``)
before it and reading ``VmHWM`` after.  Time: enforced by the parent, which kills the worker;
before that it sends SIGUSR1, on which ``faulthandler`` dumps every thread's stack to
``WORKDIR/stacks.txt`` (this works in C loops too), so a timeout has a location.
"""

from __future__ import annotations

import faulthandler
import gc
import os
import pickle
import re
import resource
import signal
import struct
import sys
import time
import traceback
import warnings
from pathlib import Path

MAX_STREAM = 256 * 1024  # characters of each stream sent back (lengths are always sent)
RETIRE_RSS_GROWTH_KB = 512 * 1024  # a worker that kept this much more than at start retires


def _status(field: str) -> int:
    text = Path("/proc/self/status").read_text()
    match = re.search(rf"^{field}:\s+(\d+) kB", text, re.MULTILINE)
    return int(match.group(1)) if match else 0


def _reset_peak() -> bool:
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def _send(stream, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(struct.pack(">Q", len(data)) + data)
    stream.flush()


def _recv(stream):
    head = stream.read(8)
    if len(head) < 8:
        return None
    (n,) = struct.unpack(">Q", head)
    return pickle.loads(stream.read(n))


def _bounded(text: str) -> str:
    return text if len(text) <= MAX_STREAM else text[: MAX_STREAM - 4096] + text[-4096:]


def _selftest(kind: str) -> None:
    """Misbehaviours to check the harness itself with (tests/fuzz/test_harness.py)."""
    if kind == "hang":  # a Python loop
        while True:
            pass
    if kind == "hang_c":  # a loop inside C (the regex engine): signal handlers never run
        re.match(r"(a+)+$", "a" * 64 + "b")
    if kind == "alloc":  # one 2 GiB allocation
        bytearray(2 << 30)
    if kind == "grow":  # touched memory, 64 MiB at a time
        chunks = []
        while True:
            chunks.append(bytearray(64 << 20))
    if kind == "abort":
        os.abort()
    if kind == "raise":
        raise RuntimeError("selftest")


def _run_case(runner, app, workdir: Path, request: dict, can_reset_peak: bool) -> dict:
    path = workdir / request.get("name", "case.yaml")
    path.write_bytes(request["data"])
    args = [str(path) if a == "{file}" else a for a in request["args"]]
    if can_reset_peak:
        _reset_peak()
    rss_before = _status("VmRSS")
    t0, cpu0 = time.perf_counter(), time.process_time()
    outer: BaseException | None = None
    result = None
    # A fresh warnings state per case (what a new process shows), recorded instead of printed.
    with warnings.catch_warnings(record=True) as caught:
        try:
            if "selftest" in request:
                _selftest(request["selftest"])
            result = runner.invoke(app, args, catch_exceptions=True)
        except BaseException as exc:
            outer = exc
    elapsed, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    peak = _status("VmHWM") if can_reset_peak else 0
    exc = outer if outer is not None else (result.exception if result is not None else None)
    exc_info = (type(outer), outer, outer.__traceback__) if outer is not None else None
    if result is not None and outer is None:
        exc_info = result.exc_info
    if isinstance(exc, SystemExit):
        exc, exc_info = None, None
    reply = {
        "exit_code": None if result is None else result.exit_code,
        "stdout": "" if result is None else _bounded(result.stdout),
        "stderr": "" if result is None else _bounded(result.stderr),
        "stdout_len": 0 if result is None else len(result.stdout),
        "stderr_len": 0 if result is None else len(result.stderr),
        "exc_type": None,
        "exc_message": None,
        "traceback": None,
        "frames": [],
        "warnings": [
            (w.category.__name__, str(w.message)[:500], w.filename, w.lineno) for w in caught
        ],
        "elapsed_s": elapsed,
        "cpu_s": cpu,
        "rss_before_kb": rss_before,
        "peak_rss_kb": peak,
        "file": str(path),
    }
    if exc is not None:
        reply["exc_type"] = f"{type(exc).__module__}.{type(exc).__qualname__}"
        try:
            reply["exc_message"] = str(exc)[:2000]
        except Exception as inner:
            reply["exc_message"] = f"<str() failed: {inner!r}>"
        if exc_info is not None and exc_info[2] is not None:
            lines = traceback.format_exception(*exc_info)
            text = "".join(lines)
            if len(text) > 20_000:
                text = text[:4000] + "\n...\n" + text[-12_000:]
            reply["traceback"] = text
            reply["frames"] = [
                (f.filename, f.lineno, f.name) for f in traceback.extract_tb(exc_info[2])
            ][-60:]
    del result
    return reply


def main() -> None:
    workdir, mem_limit = Path(sys.argv[1]), int(sys.argv[2])
    proto_in = os.fdopen(os.dup(0), "rb")
    proto_out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    stacks = open(workdir / "stacks.txt", "w")
    faulthandler.register(signal.SIGUSR1, file=stacks, all_threads=True, chain=False)
    faulthandler.enable(file=stacks, all_threads=True)  # a segfault or abort: its stack too

    from typer.testing import CliRunner

    from liaison_cli.cli import app

    runner = CliRunner()
    can_reset_peak = _reset_peak()
    # Warm up on the files the cases are mutated from, so that every kernel validate may call
    # (the baseline's halo needs the propagator) is compiled or loaded before a case's clock
    # runs: with the suite in parallel (pytest-xdist), this file can run before any other has
    # filled the numba cache, and a first case once spent its 10 s compiling.
    repo = Path(__file__).resolve().parents[2]
    for seed in (
        repo / "tests" / "data" / "scenarios" / "minimal.yaml",
        repo / "scenarios" / "paper" / "baseline.yaml",
        repo / "scenarios" / "paper" / "bias_sweep.yaml",
    ):
        warm_up = {"data": seed.read_bytes(), "args": ["validate", "{file}"]}
        _run_case(runner, app, workdir, warm_up, can_reset_peak)
    gc.collect()
    vm_size_kb = _status("VmSize")
    limit = vm_size_kb * 1024 + mem_limit
    _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    rss_start = _status("VmRSS")
    _send(
        proto_out,
        {
            "ready": True,
            "pid": os.getpid(),
            "rss_kb": rss_start,
            "vm_size_kb": vm_size_kb,
            "rlimit_as": limit,
            "peak_measured": can_reset_peak,
        },
    )
    while True:
        request = _recv(proto_in)
        if request is None:
            return
        try:
            reply = _run_case(runner, app, workdir, request, can_reset_peak)
        except MemoryError:
            reply = {"worker_error": "MemoryError outside the command"}
        gc.collect()
        memory_error = (reply.get("exc_type") or "").endswith("MemoryError")
        reply["retire"] = memory_error or _status("VmRSS") - rss_start > RETIRE_RSS_GROWTH_KB
        try:
            _send(proto_out, reply)
        except MemoryError:
            os._exit(70)
        if reply["retire"]:
            return


if __name__ == "__main__":
    main()
