"""Atomic writes (results/atomic.py): a temporary is locked for its writer's whole life, the
next write removes the temporaries of killed writers and never those of live ones."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from liaison_cli.results import atomic, io, read_campaign
from liaison_cli.results.atomic import (
    is_stale,
    remove_stale_in,
    remove_stale_temporaries,
    temporaries_of,
)

pytestmark = pytest.mark.skipif(atomic.fcntl is None, reason="flock liveness is POSIX")

#: A process that creates a locked temporary beside argv[1], prints its path and waits.
HOLDER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from liaison_cli.results.atomic import _LockedTemporary
    temporary = _LockedTemporary(Path(sys.argv[1]))
    with open(temporary.descriptor, "wb", closefd=False) as f:
        f.write(b"half a results file")
    print(temporary.path, flush=True)
    time.sleep(120)
    """
)


def _hold(output: Path) -> tuple[subprocess.Popen, Path]:
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(output)], stdout=subprocess.PIPE, text=True
    )
    return proc, Path(proc.stdout.readline().strip())


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_a_killed_writers_temporary_is_removed_by_the_next_write(tmp_path, synthetic):
    out = tmp_path / "results.h5"
    proc, temporary = _hold(out)
    try:
        assert temporaries_of(out) == [temporary] and not is_stale(temporary)
        assert remove_stale_temporaries(out) == []  # its writer lives
        assert temporary.read_bytes() == b"half a results file"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert is_stale(temporary)
    synthetic._write(out, synthetic._synthetic_result())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.h5"]
    assert read_campaign(out).result.n_runs == 5


def test_a_temporary_of_this_process_is_kept_until_its_descriptor_closes(tmp_path):
    out = tmp_path / "results.h5"
    temporary = atomic._LockedTemporary(out)
    assert remove_stale_in(tmp_path) == [] and temporary.path.exists()
    temporary.close()
    assert remove_stale_temporaries(out) == [temporary.path]
    assert not temporary.path.exists()


def test_the_temporary_stays_locked_while_written_and_until_renamed(
    tmp_path, synthetic, monkeypatch
):
    out = tmp_path / "results.h5"
    seen: list[tuple[str, bool]] = []
    real_write, real_replace = io.write_dataset, atomic.os.replace

    def writing(file, item):
        if item.path == "estimation/errors":
            (temporary,) = temporaries_of(out)
            seen.append(("writing", is_stale(temporary)))
        real_write(file, item)

    def replacing(source, destination):
        seen.append(("renaming", is_stale(source)))
        real_replace(source, destination)

    monkeypatch.setattr(io, "write_dataset", writing)
    monkeypatch.setattr(atomic.os, "replace", replacing)
    synthetic._write(out, synthetic._synthetic_result())
    assert seen == [("writing", False), ("renaming", False)]
    assert temporaries_of(out) == []


def test_temporaries_without_a_lock_token_are_judged_by_their_pid(tmp_path):
    """Temporaries named by a liaison that did not lock them (``<name>.tmp-<pid>``)."""
    out = tmp_path / "results.h5"
    dead = tmp_path / f"results.h5.tmp-{_dead_pid()}"
    alive = tmp_path / f"results.h5.tmp-{os.getpid()}"
    dead.write_bytes(b"x")
    alive.write_bytes(b"x")
    assert remove_stale_temporaries(out) == [dead]
    assert alive.exists()


def test_only_temporaries_are_touched_and_only_of_their_output(tmp_path):
    out = tmp_path / "results.h5"
    names = [
        "results.h5",
        "results.h5.tmp-notes",  # not a temporary's suffix
        f"other.h5.tmp-{_dead_pid()}-0a1b2c3d",  # another output's, stale
        "results.h5.parts",
    ]
    for name in names:
        (tmp_path / name).write_bytes(b"x")
    assert remove_stale_temporaries(out) == []
    assert remove_stale_in(tmp_path) == [tmp_path / names[2]]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        n for n in names if "other" not in n
    )


def test_two_processes_writing_one_output_at_once_both_succeed(tmp_path):
    """Each write cleans the stale temporaries first: it must never remove the other
    process's live one (its rename would then fail)."""
    helpers = Path(__file__).with_name("test_hdf5.py")
    script = textwrap.dedent(
        """
        import importlib.util, sys
        spec = importlib.util.spec_from_file_location("helpers", sys.argv[1])
        helpers = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(helpers)
        result = helpers._synthetic_result(seed=int(sys.argv[3]))
        for _ in range(8):
            helpers._write(sys.argv[2], result)
        """
    )
    out = tmp_path / "results.h5"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", script, str(helpers), str(out), str(seed)],
            stderr=subprocess.PIPE,
            text=True,
        )
        for seed in (1, 2)
    ]
    errors = [proc.communicate(timeout=120)[1] for proc in procs]
    assert [proc.returncode for proc in procs] == [0, 0], errors
    assert read_campaign(out).result.seed in (1, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.h5"]
