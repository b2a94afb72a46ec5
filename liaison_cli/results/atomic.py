"""Atomic output files: written under a locked temporary name beside the output and renamed over
it when complete; a temporary whose writer is gone (killed) is removed by the next write.

Liveness of a temporary is a lock, not a pid: its writer holds a shared ``flock`` on it from the
moment it exists until it has been renamed (or removed), so a cleaner that can take an exclusive
lock without blocking knows that no process has it open any more, whatever pids were reused
since. The lock is shared rather than exclusive so that a reader opening the output (HDF5 takes
a shared lock) in the instant between the rename and the writer's close is not refused.
docs/design/results-file.md ("Atomic write") describes the protocol.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
from collections.abc import Iterator
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: an open file cannot be deleted there, which is the lock
    fcntl = None  # type: ignore[assignment]

#: What separates an output's name from its temporaries' suffix: ``<name>.tmp-<pid>-<token>``.
TEMPORARY_MARK = ".tmp-"
#: ``<pid>-<token>`` (this module's temporaries) or ``<pid>`` (those of liaison before locks).
_SUFFIX = re.compile(r"(?P<pid>[0-9]+)(?:-(?P<token>[0-9a-f]+))?")
#: Errors of ``flock`` meaning "no locks on this file system" rather than "locked".
_NO_LOCKS = (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL)

#: Pass as ``locking=`` to ``h5py.File`` on a temporary: HDF5's own lock (an exclusive flock on
#: a second descriptor) would conflict with the writer's lock on the same file.
HDF5_LOCKING = False


def temporaries_of(path: str | os.PathLike) -> list[Path]:
    """Return the temporaries of output ``path`` present in its directory, live or stale."""
    path = Path(path)
    prefix = path.name + TEMPORARY_MARK
    try:
        entries = list(path.parent.iterdir())
    except OSError:  # no directory (yet): no temporaries
        return []
    return sorted(
        entry
        for entry in entries
        if entry.name.startswith(prefix) and _SUFFIX.fullmatch(entry.name[len(prefix) :])
    )


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporaries of output ``path`` whose writer is gone; return those removed.

    A temporary another live process is writing is left alone (see the module docstring).
    """
    return [temporary for temporary in temporaries_of(path) if _remove_if_stale(temporary)]


def remove_stale_in(directory: str | os.PathLike) -> list[Path]:
    """Remove every stale temporary in ``directory``, whatever its output; return those removed."""
    directory = Path(directory)
    try:
        entries = sorted(directory.iterdir())
    except OSError:
        return []
    removed = []
    for entry in entries:
        _, mark, suffix = entry.name.rpartition(TEMPORARY_MARK)
        if mark and _SUFFIX.fullmatch(suffix) and _remove_if_stale(entry):
            removed.append(entry)
    return removed


def is_stale(temporary: str | os.PathLike) -> bool:
    """Return True if no live process is writing ``temporary`` (it exists, its lock is free).

    Where locks are unavailable (a file system without ``flock``, or a temporary named by a
    liaison that did not lock), the writer's pid in the name decides: stale once that process
    no longer exists on this host.
    """
    return _probe(Path(temporary), remove=False)


def _remove_if_stale(temporary: Path) -> bool:
    return _probe(temporary, remove=True)


def _probe(temporary: Path, *, remove: bool) -> bool:
    """Take ``temporary``'s lock without blocking; if it is free, optionally remove the file."""
    suffix = temporary.name.rpartition(TEMPORARY_MARK)[2]
    match = _SUFFIX.fullmatch(suffix)
    if fcntl is None:
        if not remove:
            return False  # Windows: only an attempt to delete tells
        try:
            temporary.unlink()  # refused while the writer has it open
        except OSError:
            return False
        return True
    try:
        descriptor = os.open(temporary, os.O_RDWR)  # read-write: NFS emulates flock by fcntl
    except OSError:  # gone, or not ours to judge
        return False
    try:
        locked_writer = match is not None and match["token"] is not None
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False  # a live writer holds it
        except OSError as error:
            if error.errno not in _NO_LOCKS:
                return False
            locked_writer = False  # no locks here: fall back to the pid
        if not locked_writer and (match is None or _pid_alive(int(match["pid"]))):
            return False
        if not _same_file(descriptor, temporary):
            return False  # renamed or replaced since we opened it
        if remove:
            temporary.unlink(missing_ok=True)  # while holding the lock: no writer can take it
        return True
    finally:
        os.close(descriptor)


def _pid_alive(pid: int) -> bool:
    """Return True if process ``pid`` exists on this host (POSIX: signal 0 sends nothing)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, another user's
        return True
    return True


def _same_file(descriptor: int, path: Path) -> bool:
    try:
        named = os.stat(path)
    except OSError:
        return False
    opened = os.fstat(descriptor)
    return (named.st_dev, named.st_ino) == (opened.st_dev, opened.st_ino)


class _LockedTemporary:
    """A new temporary beside ``output``, created and locked by this process."""

    def __init__(self, output: Path):
        for _ in range(100):
            name = f"{output.name}{TEMPORARY_MARK}{os.getpid()}-{secrets.token_hex(4)}"
            path = output.with_name(name)
            try:
                descriptor = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o666)
            except FileExistsError:
                continue
            if fcntl is not None:
                try:
                    fcntl.flock(descriptor, fcntl.LOCK_SH | fcntl.LOCK_NB)
                except BlockingIOError:  # a cleaner took it in the instant before us
                    os.close(descriptor)
                    continue
                except OSError as error:
                    if error.errno not in _NO_LOCKS:
                        os.close(descriptor)
                        raise
                    # no locks on this file system: cleaners fall back to our pid
            if not _same_file(descriptor, path):  # a cleaner removed it before we locked it
                os.close(descriptor)
                continue
            self.path, self.descriptor = path, descriptor
            return
        raise OSError(f"could not create a temporary file beside {output} after 100 attempts")

    def relock(self) -> None:
        """Take the lock again: where ``flock`` is emulated by POSIX locks (NFS), closing any
        other descriptor of the file (h5py's) released it."""
        if fcntl is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self.descriptor, fcntl.LOCK_SH | fcntl.LOCK_NB)

    def copy_from(self, source: Path) -> None:
        """Fill the temporary with the bytes of ``source``, through the locked descriptor."""
        with (
            open(source, "rb") as reader,
            open(self.descriptor, "wb", closefd=False) as writer,
        ):
            shutil.copyfileobj(reader, writer, 1 << 20)

    def close(self) -> None:
        if self.descriptor >= 0:
            os.close(self.descriptor)
            self.descriptor = -1


@contextlib.contextmanager
def atomic_output(
    path: str | os.PathLike, *, copy_from: str | os.PathLike | None = None
) -> Iterator[Path]:
    """Yield a locked temporary file beside ``path`` to write; rename it to ``path`` at the end.

    The stale temporaries of ``path`` (their writers were killed) are removed first. When the
    block ends normally, the temporary is flushed to disk (``fsync``) and renamed over ``path``
    (``os.replace``, atomic on POSIX and Windows); on any exception, Ctrl-C included, it is
    removed and the exception re-raised, so ``path`` holds its previous content or the whole
    new file, never a partial one.

    Parameters
    ----------
    path : str | os.PathLike
        The output file.
    copy_from : str | os.PathLike, optional
        A file whose bytes the temporary starts with (to extend an existing file); else the
        temporary starts empty.

    Yields
    ------
    Path
        The temporary; open it with h5py as ``h5py.File(t, mode, locking=HDF5_LOCKING)``.
    """
    path = Path(path)
    remove_stale_temporaries(path)
    temporary = _LockedTemporary(path)
    try:
        if copy_from is not None:
            temporary.copy_from(Path(copy_from))
        yield temporary.path
        temporary.relock()
        os.fsync(temporary.descriptor)  # the rename never publishes a file still in the cache
        if fcntl is None:  # Windows renames no open file; there the open handle was the lock
            temporary.close()
        os.replace(temporary.path, path)
        _fsync_directory(path.parent)
    except BaseException:
        temporary.path.unlink(missing_ok=True)
        raise
    finally:
        temporary.close()


def _fsync_directory(directory: Path) -> None:
    """Flush a directory entry (the rename) to disk; not possible on Windows, where it is moot."""
    try:
        descriptor = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)


__all__ = [
    "HDF5_LOCKING",
    "TEMPORARY_MARK",
    "atomic_output",
    "is_stale",
    "remove_stale_in",
    "remove_stale_temporaries",
    "temporaries_of",
]
