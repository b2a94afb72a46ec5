"""Output paths checked before any work starts: a file or directory liaison is about to write
must be writable, and an existing file it would replace must be one of its own of the right
kind, so that a bad ``--output`` fails in a moment instead of after the campaign."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Collection
from pathlib import Path

from liaison_cli.errors import OutputPathError
from liaison_cli.results.layout import FORMAT_NAME
from liaison_cli.results.reading import file_format
from liaison_cli.results.sweep_file import SWEEP_FORMAT_NAME

#: Kinds of liaison files, by their root ``format`` attribute.
RESULTS = "results"
SWEEP = "sweep"
ESTIMATE = "estimate"
_KINDS = {FORMAT_NAME: RESULTS, SWEEP_FORMAT_NAME: SWEEP, "liaison_estimate": ESTIMATE}
_DESCRIPTIONS = {
    RESULTS: "a liaison results file ('liaison run', 'liaison observability')",
    SWEEP: "a liaison sweep file ('liaison sweep')",
    ESTIMATE: "a liaison estimate file ('liaison estimate')",
}


def check_output_file(
    path: str | os.PathLike,
    *,
    replaceable: Collection[str] = (RESULTS,),
    force: bool = False,
) -> Path:
    """Check that liaison can write the file ``path``; return it as a Path.

    Parameters
    ----------
    path : str | os.PathLike
        The output file (``--output``).
    replaceable : collection of str
        The kinds of existing file that may be replaced or extended: ``"results"`` (a liaison
        results file: ``liaison run``, ``liaison observability``) and/or ``"sweep"`` (a liaison
        sweep file: ``liaison sweep`` resumes it). Any other existing file is refused.
    force : bool
        Accept any existing regular file (the user asked to replace it).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputPathError
        With a one-line message saying what to do, when ``path`` is a directory, its directory
        does not exist, is not a directory or is not writable, or when ``path`` exists and is
        not a regular file or not of a replaceable kind.
    """
    path = Path(path)
    unknown = set(replaceable) - set(_DESCRIPTIONS)
    if unknown:
        raise ValueError(
            f"replaceable holds {sorted(unknown)}, expected kinds among {sorted(_DESCRIPTIONS)}"
        )
    if path.is_dir():
        raise OutputPathError(
            f"{path} is a directory; give a file name for --output, e.g. {path / 'results.h5'}"
        )
    _check_writable_directory(path.parent, purpose=f"write {path.name}")
    if path.exists() or path.is_symlink():
        if not path.is_file():
            raise OutputPathError(f"{path} exists and is not a regular file; give another --output")
        if not force:
            found = file_format(path)
            kind = _KINDS.get(found or "")
            if kind not in replaceable:
                if kind is not None:
                    what = _DESCRIPTIONS[kind]
                elif found is None:
                    what = "not an HDF5 file"
                elif found == "":
                    what = "an HDF5 file, but not liaison's"
                else:
                    what = f"an HDF5 file of format {found!r}"
                wanted = " or ".join(_DESCRIPTIONS[k].split(" (")[0] for k in replaceable)
                raise OutputPathError(
                    f"{path} exists and is {what}, not {wanted or 'a file liaison replaces'}; "
                    "liaison will not replace it: give another --output, or delete the file first"
                )
    return path


def check_output_directory(path: str | os.PathLike) -> Path:
    """Check that liaison can write into the directory ``path`` (made if missing); return it.

    Raises
    ------
    OutputPathError
        With a one-line message saying what to do, when ``path`` exists and is not a
        directory, or when it (or, if it does not exist yet, the nearest existing directory
        above it, where it would be made) is not writable.
    """
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            raise OutputPathError(
                f"{path} exists and is not a directory; give a directory for --output, or "
                "delete the file"
            )
        _check_writable_directory(path, purpose="write into it")
        return path
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputPathError(
            f"cannot make directory {path}: {ancestor} is not a directory; give another --output"
        )
    _check_writable_directory(ancestor, purpose=f"make {path}")
    return path


def _check_writable_directory(directory: Path, *, purpose: str) -> None:
    """Raise OutputPathError unless a file can be created in ``directory``.

    ``os.access`` answers from the permission bits (which do not stop root) and the mount;
    creating an unnamed temporary file (``O_TMPFILE`` where the system has it, else a named one
    removed at once) is the test that counts: ACLs, read-only or full file systems too.
    """
    if not directory.exists():
        raise OutputPathError(
            f"directory {directory} does not exist (to {purpose}); create it "
            f"(mkdir -p {directory}) or give another --output"
        )
    if not directory.is_dir():
        raise OutputPathError(
            f"{directory} is not a directory (to {purpose}); give another --output"
        )
    if not os.access(directory, os.W_OK | os.X_OK):
        raise OutputPathError(
            f"directory {directory} is not writable (to {purpose}): permission denied; give an "
            "--output in a writable directory"
        )
    try:
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as error:
        raise OutputPathError(
            f"cannot write in directory {directory} (to {purpose}): "
            f"{error.strerror or error}; give an --output in a writable directory"
        ) from error


__all__ = ["RESULTS", "SWEEP", "check_output_directory", "check_output_file"]
