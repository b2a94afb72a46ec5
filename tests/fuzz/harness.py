"""The fuzz property and the machinery to check it within time and memory bounds.

The property (issue 10, "No traceback for any input"): for every input file,
``liaison validate FILE`` either

* **accepts** it: exit code 0, or
* **rejects** it cleanly: exit code 2, at least one line starting ``error:``, every such line
  naming the file (``error: FILE[:LINE]  KEY.PATH``) and, where the mutation touched a key of
  an otherwise well-formed file, some error naming a key path rather than ``<top level>``;

and in both cases: no uncaught exception, no ``Traceback`` and no ``...Warning:`` in the
output, no warning raised, no number of :data:`MAX_DIGITS` digits or more, at most
:data:`MAX_OUTPUT_CHARS` of output (of an error report; :data:`MAX_ACCEPTED_OUTPUT_CHARS` of
an accepted file's tables) with no line longer than :data:`MAX_LINE_CHARS` and no long input
string echoed whole, within :data:`TIME_LIMIT_S` seconds and :data:`MEM_LIMIT_BYTES` of
memory (peak RSS growth).

Why a worker process (:class:`Worker`, ``worker.py``) rather than checking in the test
process: a case that hangs in a C loop (the YAML scanner, a regex) ignores ``signal.alarm``
handlers until it returns, and one that allocates 1.6 GB would take the test process (pytest,
or the driver) with it.  So each case runs in a long-lived worker that imported the CLI once
(~30 ms a case instead of ~1.5 s a process); the worker limits its own address space
(``RLIMIT_AS`` = what it maps after start-up + 1 GiB: a bigger allocation is a MemoryError
there, never a swap storm here) and measures each case's peak RSS growth; the parent enforces
the time bound by killing the worker (after a SIGUSR1 that makes ``faulthandler`` dump the
stack, so a timeout says *where* it was) and starting a new one for the next case.
"""

from __future__ import annotations

import contextlib
import math
import os
import pickle
import re
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
WORKER = HERE / "worker.py"

TIME_LIMIT_S = 10.0
MEM_LIMIT_BYTES = 1 << 30
MAX_OUTPUT_CHARS = 64 * 1024  # of a rejection: at most 100 problems are listed
MAX_ACCEPTED_OUTPUT_CHARS = 1 << 20  # an accepted file's tables (one per spacecraft and link)
MAX_LINE_CHARS = 4_000
LARGE_FILE_BYTES = 100_000  # a scenario file is a few kB: beyond this a size limit may refuse it
MAX_DIGITS = 101  # a message quotes no longer number than an input may hold (100 characters)
ECHO_CHARS = 2_000  # a run this long of a probe string in the output is an echo
STARTUP_TIMEOUT_S = 180.0
RUN_TIMEOUT_S = 60.0  # `liaison run --runs 2` on a short arc (a few s once the kernels are cached)
RUN_MEM_GROWTH_BYTES = 1 << 30  # over the RSS of a plain short run
SHORT_ARC_S = 4 * 3600.0

# Warnings a fresh `liaison` process would print (the default filters hide these others).
_HIDDEN_WARNINGS = {
    "DeprecationWarning",
    "PendingDeprecationWarning",
    "ImportWarning",
    "ResourceWarning",
}
_WARNING_LINE = re.compile(r"\b[A-Z]\w*Warning: ")
_TRACEBACK = "Traceback (most recent call last)"


# --------------------------------------------------------------------------------------------
# the worker client


@dataclass
class CaseResult:
    status: str  # done | timeout | crash | worker-error
    reply: dict[str, Any] | None = None
    elapsed_s: float = 0.0  # as the parent measured it
    stacks: str = ""  # faulthandler dump (timeout, crash)
    returncode: int | None = None


class Worker:
    """A long-lived worker process running CLI commands in-process on case files."""

    def __init__(
        self,
        time_limit_s: float = TIME_LIMIT_S,
        mem_limit_bytes: int = MEM_LIMIT_BYTES,
        workdir: Path | None = None,
    ):
        self.time_limit_s = time_limit_s
        self.mem_limit_bytes = mem_limit_bytes
        self._own_dir = workdir is None
        self.workdir = Path(workdir or tempfile.mkdtemp(prefix="liaison-fuzz-"))
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.proc: subprocess.Popen | None = None
        self.info: dict[str, Any] = {}
        self.starts = 0

    # -- process management
    def _start(self) -> None:
        err = open(self.workdir / "worker-stderr.txt", "ab")
        env = dict(os.environ, PYTHONFAULTHANDLER="1", COLUMNS="100")
        self.proc = subprocess.Popen(
            [sys.executable, str(WORKER), str(self.workdir), str(self.mem_limit_bytes)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=err,
            env=env,
            cwd=self.workdir,
        )
        err.close()
        self.starts += 1
        info = self._read(time.monotonic() + STARTUP_TIMEOUT_S)
        if not isinstance(info, dict) or not info.get("ready"):
            self._kill()
            log = (self.workdir / "worker-stderr.txt").read_text(errors="replace")[-4000:]
            raise RuntimeError(f"the fuzz worker did not start: {info!r}\n{log}")
        self.info = info

    def _kill(self) -> None:
        if self.proc is None:
            return
        with contextlib.suppress(ProcessLookupError):
            self.proc.kill()
        with contextlib.suppress(Exception):
            self.proc.wait(timeout=10)
        for stream in (self.proc.stdin, self.proc.stdout):
            with contextlib.suppress(Exception):
                stream.close()
        self.proc = None

    def close(self) -> None:
        if self.proc is not None:
            with contextlib.suppress(Exception):
                self._write(None)
                self.proc.wait(timeout=5)
            self._kill()
        if self._own_dir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def start(self) -> None:
        """Start the worker (its imports and warm-up) now, if it is not running, instead of at
        the first case."""
        if self.proc is None:
            self._start()

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- protocol
    def _write(self, obj: Any) -> None:
        data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        self.proc.stdin.write(struct.pack(">Q", len(data)) + data)
        self.proc.stdin.flush()

    def _read_exact(self, n: int, deadline: float) -> bytes | None:
        fd = self.proc.stdout.fileno()
        chunks, got = [], 0
        while got < n:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            ready, _, _ = select.select([fd], [], [], left)
            if not ready:
                raise TimeoutError
            chunk = os.read(fd, min(n - got, 1 << 20))
            if not chunk:
                return None  # EOF: the worker died
            chunks.append(chunk)
            got += len(chunk)
        return b"".join(chunks)

    def _read(self, deadline: float) -> Any:
        head = self._read_exact(8, deadline)
        if head is None:
            return None
        body = self._read_exact(struct.unpack(">Q", head)[0], deadline + 30.0)
        return None if body is None else pickle.loads(body)

    def _stacks(self) -> str:
        with contextlib.suppress(OSError):
            return (self.workdir / "stacks.txt").read_text(errors="replace")[-20_000:]
        return ""

    def evaluate(
        self,
        data: bytes,
        args: Sequence[str] = ("validate", "{file}"),
        name: str = "case.yaml",
        selftest: str | None = None,
    ) -> CaseResult:
        """Run ``liaison ARGS`` (``{file}`` = the case file holding ``data``) in the worker.

        ``selftest`` makes the worker misbehave first (hang, allocate, abort: worker.py), to
        check the bounds themselves."""
        if self.proc is None or self.proc.poll() is not None:
            self._kill()
            self._start()
        request = {"data": data, "args": list(args), "name": name}
        if selftest:
            request["selftest"] = selftest
        t0 = time.monotonic()
        try:
            self._write(request)
            reply = self._read(t0 + self.time_limit_s)
        except TimeoutError:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.proc.pid, signal.SIGUSR1)
            time.sleep(0.5)
            stacks = self._stacks()
            self._kill()
            return CaseResult("timeout", elapsed_s=time.monotonic() - t0, stacks=stacks)
        except (BrokenPipeError, OSError):
            reply = None
        elapsed = time.monotonic() - t0
        if reply is None:
            code = self.proc.wait(timeout=10) if self.proc else None
            stacks = self._stacks()
            self._kill()
            return CaseResult("crash", elapsed_s=elapsed, stacks=stacks, returncode=code)
        if "worker_error" in reply:
            self._kill()
            return CaseResult("worker-error", reply=reply, elapsed_s=elapsed)
        if reply.get("retire"):
            with contextlib.suppress(Exception):
                self.proc.wait(timeout=10)
            self._kill()
        return CaseResult("done", reply=reply, elapsed_s=elapsed)


# --------------------------------------------------------------------------------------------
# locations and signatures


_FRAME = re.compile(r'File "([^"]+)", line (\d+),? in (\S+)')


def _short_file(filename: str) -> str:
    if "/liaison_cli/" in filename:
        return "liaison_cli/" + filename.rsplit("/liaison_cli/", 1)[1]
    m = re.search(r"/lib/python3\.\d+/(?:site-packages/)?(.*)$", filename)
    return m.group(1) if m else Path(filename).name


def location(frames: Sequence[tuple[str, int, str]]) -> str:
    """``innermost liaison_cli frame [-> innermost frame]``, frames innermost last."""
    if not frames:
        return "?"
    ours = [f for f in frames if "/liaison_cli/" in f[0]]
    inner = frames[-1]
    text = f"{_short_file(inner[0])}:{inner[2]}"
    if ours and ours[-1] is not inner:
        text = f"{_short_file(ours[-1][0])}:{ours[-1][2]} -> {text}"
    return text


def stack_frames(dump: str) -> list[tuple[str, int, str]]:
    """Frames (innermost last) of the main thread in a faulthandler dump."""
    blocks = re.split(r"\n(?=(?:Current thread|Thread) 0x)", dump.strip())
    block = next(
        (b for b in blocks if b.startswith("Current thread")), blocks[-1] if blocks else ""
    )
    frames = [(m[0], int(m[1]), m[2]) for m in _FRAME.findall(block)]
    return frames[::-1]  # faulthandler prints the most recent call first


def traceback_frames(text: str) -> list[tuple[str, int, str]]:
    """Frames (innermost last) of the last traceback in a text."""
    start = text.rfind(_TRACEBACK)
    return [(m[0], int(m[1]), m[2]) for m in _FRAME.findall(text[start:])] if start >= 0 else []


def exception_line(text: str) -> str:
    """The ``Type: message`` line of the last traceback printed in ``text``."""
    start = text.rfind(_TRACEBACK)
    if start < 0:
        return ""
    lines = text[start:].splitlines()[1:]
    for _i, line in enumerate(lines):
        if line and not line[0].isspace() and not line.startswith(("During handling", "The above")):
            return line
    return lines[-1] if lines else ""


def normalise(message: str, n: int = 90) -> str:
    """A message with its variable parts (paths, numbers, quoted text) blanked, for grouping."""
    text = re.sub(r"/[^\s:'\"]+", "FILE", message or "")
    text = re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", text)
    text = re.sub(r"\d[\d,._e+-]*", "N", text)
    text = re.sub(r"\s+", " ", text).strip()
    return text[:n]


# --------------------------------------------------------------------------------------------
# the property of `liaison validate`


@dataclass
class Verdict:
    ok: bool
    outcome: str  # accepted | rejected | failure
    classes: list[str] = field(default_factory=list)  # the rules broken
    signature: str = ""  # the distinct failure class
    detail: str = ""  # what to show: traceback tail, offending lines

    def __str__(self) -> str:
        return f"{self.outcome}: {', '.join(self.classes) or 'ok'}\n{self.signature}\n{self.detail}"

    __repr__ = __str__


def _tail(text: str, n: int = 12) -> str:
    return "\n".join((text or "").rstrip().splitlines()[-n:])


def check_validate(
    case: CaseResult,
    *,
    probes: Sequence[str] = (),
    key_path_expected: bool = False,
    time_limit_s: float = TIME_LIMIT_S,
    mem_limit_bytes: int = MEM_LIMIT_BYTES,
    expect_exit: Sequence[int] = (0, 2),
) -> Verdict:
    """The property for one case of ``liaison validate FILE`` (see the module docstring).

    ``probes``: long strings of the input that must not appear whole (ECHO_CHARS of them) in the
    output.  ``key_path_expected``: a rejection must name some key path (the mutation touched a
    key of a file that is otherwise well-formed YAML).
    """
    if case.status == "timeout":
        frames = stack_frames(case.stacks)
        return Verdict(
            False,
            "failure",
            ["timeout"],
            f"timeout (> {time_limit_s:g} s) in {location(frames)}",
            _tail(case.stacks, 16),
        )
    if case.status == "crash":
        frames = stack_frames(case.stacks)
        return Verdict(
            False,
            "failure",
            ["crash"],
            f"worker died (exit {case.returncode}) in {location(frames)}",
            _tail(case.stacks, 16),
        )
    if case.status != "done" or case.reply is None:
        return Verdict(False, "failure", ["worker-error"], "worker error", repr(case.reply))
    r = case.reply
    classes: list[str] = []
    signature = ""
    detail = ""
    if r["exc_type"]:
        exc = r["exc_type"].rsplit(".", 1)[-1]
        memory = exc == "MemoryError"
        classes.append("memory" if memory else "traceback")
        signature = f"{exc} in {location(r['frames'])}: {normalise(r['exc_message'])}"
        detail = _tail(r["traceback"] or r["exc_message"], 14)
    growth = (r["peak_rss_kb"] - r["rss_before_kb"]) * 1024
    if growth > mem_limit_bytes and "memory" not in classes:
        classes.append("memory")
        signature = signature or f"peak RSS growth {growth / 2**20:.0f} MiB"
    if r["elapsed_s"] > time_limit_s:
        classes.append("timeout")
        signature = signature or f"slow: {r['elapsed_s']:.1f} s (> {time_limit_s:g} s)"
    shown = [w for w in r["warnings"] if w[0] not in _HIDDEN_WARNINGS]
    if shown:
        classes.append("warning")
        cat, msg, filename, _lineno = shown[0]
        signature = signature or f"{cat} at {_short_file(filename)}: {normalise(msg)}"
        detail = detail or "\n".join(f"{w[2]}:{w[3]}: {w[0]}: {w[1]}" for w in shown[:5])
    out = r["stdout"] + r["stderr"]
    if _TRACEBACK in out and "traceback" not in classes:
        classes.append("traceback-printed")
        frames = traceback_frames(out)
        exc = exception_line(out)
        signature = signature or (
            f"traceback printed: {exc.split(':')[0]} in {location(frames)}: "
            f"{normalise(exc.partition(':')[2])}"
        )
        detail = detail or _tail(out, 14)
    warning_lines = [line for line in out.splitlines() if _WARNING_LINE.search(line)]
    if warning_lines and "warning" not in classes:
        classes.append("warning-printed")
        signature = signature or f"warning printed: {normalise(warning_lines[0])}"
        detail = detail or "\n".join(warning_lines[:5])
    total = r["stdout_len"] + r["stderr_len"]
    bound = MAX_OUTPUT_CHARS if r["exit_code"] != 0 else MAX_ACCEPTED_OUTPUT_CHARS
    if total > bound:
        classes.append("output-too-large")
        signature = signature or f"output of {total:,} characters (> {bound:,})"
        detail = detail or out[:600] + "\n...\n" + _tail(out, 3)
    long_lines = [line for line in out.splitlines() if len(line) > MAX_LINE_CHARS]
    if long_lines:
        classes.append("long-line")
        signature = signature or f"an output line of {len(long_lines[0]):,} characters"
        detail = detail or long_lines[0][:300] + "..."
    long_number = re.search(rf"\d{{{MAX_DIGITS},}}", out)
    if long_number:
        classes.append("long-number")
        signature = signature or f"a number of {len(long_number.group()):,} digits printed"
        detail = detail or next(x for x in out.splitlines() if long_number.group() in x)[:400]
    for probe in probes:
        if len(probe) >= ECHO_CHARS and _echoes(out, probe):
            classes.append("echo")
            signature = signature or f"a {len(probe):,}-character input string echoed"
            detail = detail or out[:300]
            break
    code = r["exit_code"]
    if code not in expect_exit:
        classes.append(f"exit-{code}")
        signature = signature or f"exit code {code}: {normalise(_tail(r['stderr'], 1))}"
        detail = detail or _tail(out, 8)
    if code == 2:
        file = r["file"]
        errors = [line for line in r["stderr"].splitlines() if line.startswith("error:")]
        placed = re.compile(rf"^error: {re.escape(file)}(?::\d+)?\s+(\S.*)$")
        if not errors:
            classes.append("no-error-line")
            signature = signature or f"exit 2 without an error: line: {normalise(_tail(out, 1))}"
            detail = detail or _tail(out, 8)
        elif any(not placed.match(line) for line in errors):
            bad = next(line for line in errors if not placed.match(line))
            classes.append("error-not-located")
            signature = signature or f"an error line not naming the file: {normalise(bad, 120)}"
            detail = detail or _tail(r["stderr"], 8)
        elif key_path_expected and all(
            placed.match(line).group(1).startswith("<top level>") for line in errors
        ):
            classes.append("no-key-path")
            lines = r["stderr"].splitlines()
            at = lines.index(errors[0]) + 1
            said = lines[at].strip() if at < len(lines) else ""
            signature = signature or f"errors at <top level> only: {normalise(said)}"
            detail = detail or _tail(r["stderr"], 8)
    if classes:
        return Verdict(False, "failure", classes, signature, detail)
    return Verdict(True, "accepted" if code == 0 else "rejected")


def _echoes(out: str, probe: str) -> bool:
    """Whether ECHO_CHARS consecutive characters of ``probe`` appear in ``out``."""
    if len(out) < ECHO_CHARS:
        return False
    step = max(1, (len(probe) - ECHO_CHARS) // 8 or 1)
    return any(
        probe[i : i + ECHO_CHARS] in out for i in range(0, len(probe) - ECHO_CHARS + 1, step)
    )


def key_path_expected(mutant: Any) -> bool:
    """Whether a rejection of ``mutant`` must name a key path: a structural or semantic change
    of a well-formed file of scenario size.  Not for textual damage and YAML-level mutations
    (refused before there are key paths), nor for a file of 100 kB or more (a file-size limit
    is a refusal of the whole file)."""
    return (
        bool(mutant.paths)
        and not mutant.yaml_level
        and not mutant.textual
        and len(mutant.data) < LARGE_FILE_BYTES
    )


def check_mutant(worker: Worker, mutant: Any) -> tuple[CaseResult, Verdict]:
    """Validate one :class:`~fuzz.mutators.Mutant` in the worker and judge it."""
    case = worker.evaluate(mutant.data)
    verdict = check_validate(
        case,
        probes=mutant.probes,
        key_path_expected=key_path_expected(mutant),
        time_limit_s=worker.time_limit_s,
        mem_limit_bytes=worker.mem_limit_bytes,
    )
    return case, verdict


# --------------------------------------------------------------------------------------------
# running accepted scenarios: `liaison run FILE --runs 2 --no-plots -o tmp.h5`


def _value_node(mapping: Any, key: str) -> Any:
    if not isinstance(mapping, yaml.MappingNode):
        return None
    for k, v in mapping.value:
        if isinstance(k, yaml.ScalarNode) and k.value == key:
            return v
    return None


def _number(node: Any) -> float | None:
    if not isinstance(node, yaml.ScalarNode) or node.style is not None:
        return None
    try:
        value = float(node.value)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def short_arc(data: bytes, cut_s: float = SHORT_ARC_S) -> tuple[bytes, str]:
    """The scenario with ``duration_s`` cut to ``cut_s`` (if longer), edited in its text.

    ``output.after_day`` that lay within the original arc is set to 0 (so that it stays
    within the short one); one beyond it stays beyond.  Edits are made at the YAML nodes'
    marks, so comments, aliases and every other oddity of the text are kept.
    """
    text = data.decode("utf-8")
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
    finally:
        loader.dispose()
    dur_node = _value_node(root, "duration_s")
    duration = _number(dur_node)
    if duration is None or duration <= cut_s:
        return data, "not cut"
    edits = [(dur_node.start_mark.index, dur_node.end_mark.index, f"{cut_s:.1f}")]
    output = _value_node(root, "output")
    after = _value_node(output, "after_day")
    after_day = _number(after)
    default_within = duration >= 6 * 86400.0  # the default after_day is 6
    if after_day is not None and after_day * 86400.0 <= duration:
        edits.append((after.start_mark.index, after.end_mark.index, "0"))
    elif after is None and default_within:
        if output is None and not root.flow_style:
            edits.append(
                (
                    len(text),
                    len(text),
                    ("" if text.endswith("\n") else "\n") + "output: {after_day: 0}\n",
                )
            )
        elif isinstance(output, yaml.MappingNode) and output.value:
            first = output.value[0][0]
            sep = ", " if output.flow_style else "\n" + " " * first.start_mark.column
            edits.append((first.start_mark.index, first.start_mark.index, "after_day: 0" + sep))
    for start, end, new in sorted(edits, reverse=True):
        text = text[:start] + new + text[end:]
    return text.encode("utf-8"), f"duration_s {duration:g} -> {cut_s:g} s"


@dataclass
class RunResult:
    returncode: int | None
    stdout: str
    stderr: str
    elapsed_s: float
    peak_rss_kb: int
    timed_out: bool = False
    memory_killed: bool = False


def run_cli(
    args: Sequence[str],
    *,
    cwd: Path,
    timeout_s: float = RUN_TIMEOUT_S,
    rss_limit_kb: int | None = None,
    address_space_bytes: int = 8 << 30,
    program: Sequence[str] = ("-m", "liaison_cli"),
) -> RunResult:
    """Run ``python -m liaison_cli ARGS`` (the real entry point) with a time and RSS bound.

    The RSS is sampled every 50 ms and the process group killed above ``rss_limit_kb``;
    ``RLIMIT_AS`` (8 GiB) is a backstop for the machine; the peak is the kernel's
    (``wait4``'s ``ru_maxrss``).
    """

    def limit() -> None:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (address_space_bytes, address_space_bytes))

    out_path, err_path = cwd / "run-stdout.txt", cwd / "run-stderr.txt"
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        proc = subprocess.Popen(
            [sys.executable, *program, *args],
            cwd=cwd,
            stdout=out,
            stderr=err,
            stdin=subprocess.DEVNULL,
            preexec_fn=limit,
            start_new_session=True,
            env=dict(os.environ, COLUMNS="100"),
        )
    t0 = time.monotonic()
    timed_out = memory_killed = False
    peak = 0
    status = None
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            peak = max(peak, usage.ru_maxrss)
            break
        elapsed = time.monotonic() - t0
        rss = _rss_kb(proc.pid)
        peak = max(peak, rss)
        if rss_limit_kb is not None and rss > rss_limit_kb and not memory_killed:
            memory_killed = True
            _kill_group(proc.pid)
        elif elapsed > timeout_s and not timed_out:
            timed_out = True
            _kill_group(proc.pid)
        time.sleep(0.05)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return RunResult(
        proc.returncode,
        out_path.read_text(errors="replace"),
        err_path.read_text(errors="replace"),
        time.monotonic() - t0,
        peak,
        timed_out,
        memory_killed,
    )


def _rss_kb(pid: int) -> int:
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0
    match = re.search(r"^VmRSS:\s+(\d+) kB", text, re.MULTILINE)
    return int(match.group(1)) if match else 0


def _kill_group(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)


def check_run(result: RunResult, *, timeout_s: float = RUN_TIMEOUT_S) -> Verdict:
    """``liaison run`` of a scenario ``validate`` accepted: exit 0 (or 1: runs diverged), with
    no traceback, no warning, no ``nan`` in the summary, in time and memory."""
    out = result.stdout + result.stderr
    classes: list[str] = []
    signature = detail = ""
    if result.timed_out:
        classes.append("timeout")
        signature = f"run: timeout (> {timeout_s:g} s)"
        detail = _tail(out, 8)
    if result.memory_killed:
        classes.append("memory")
        signature = f"run: RSS beyond the bound ({result.peak_rss_kb / 1024:.0f} MiB)"
        detail = _tail(out, 8)
    if _TRACEBACK in out:
        classes.append("traceback")
        frames = traceback_frames(out)
        exc = exception_line(out)
        signature = signature or (
            f"run: {exc.split(':')[0]} in {location(frames)}: {normalise(exc.partition(':')[2])}"
        )
        detail = detail or _tail(result.stderr, 14)
    warning_lines = [line for line in out.splitlines() if _WARNING_LINE.search(line)]
    if warning_lines:
        classes.append("warning-printed")
        signature = signature or f"run: warning printed: {normalise(warning_lines[0])}"
        detail = detail or "\n".join(warning_lines[:6])
    if re.search(r"(?<![\w.])nan(?![\w])", out, re.IGNORECASE):
        classes.append("nan-printed")
        line = next(x for x in out.splitlines() if re.search(r"(?<![\w.])nan(?!\w)", x, re.I))
        signature = signature or f"run: nan printed: {normalise(line)}"
        detail = detail or line
    code = result.returncode
    if not (result.timed_out or result.memory_killed):
        if code == 2:
            classes.append("run-rejects-validated")
            signature = (
                signature
                or f"run exits 2 on a validated file: {normalise(_tail(result.stderr, 2))}"
            )
            detail = detail or _tail(out, 6)
        elif code not in (0, 1):
            classes.append(f"exit-{code}")
            signature = signature or f"run: exit code {code}"
            detail = detail or _tail(out, 10)
    if classes:
        return Verdict(False, "failure", classes, signature, detail)
    return Verdict(True, "ran" if code == 0 else "ran-diverged")


# --------------------------------------------------------------------------------------------
# minimisation


def ddmin_lines(
    data: bytes, still_fails: Callable[[bytes], bool], budget: int = 200, seconds: float = 30.0
) -> tuple[bytes, int]:
    """A smaller input that still fails: delta debugging over lines, then over characters of
    a short result, within ``budget`` tests and about ``seconds``.  Returns (the input, tests
    used)."""
    tests = 0
    stop = time.monotonic() + seconds

    def shrink(units: list[bytes], joiner: bytes) -> list[bytes]:
        nonlocal tests
        n = 2
        while len(units) >= 2 and tests < budget and time.monotonic() < stop:
            chunk = math.ceil(len(units) / n)
            reduced = False
            for start in range(0, len(units), chunk):
                candidate = units[:start] + units[start + chunk :]
                if not candidate:
                    continue
                tests += 1
                if still_fails(joiner.join(candidate)):
                    units, n, reduced = candidate, max(n - 1, 2), True
                    break
                if tests >= budget or time.monotonic() >= stop:
                    break
            if not reduced:
                if n >= len(units):
                    break
                n = min(len(units), n * 2)
        return units

    lines = shrink(data.splitlines(keepends=True), b"")
    out = b"".join(lines)
    if len(out) <= 600 and tests < budget and time.monotonic() < stop:
        out = b"".join(shrink([bytes([c]) for c in out], b""))
    return out, tests
