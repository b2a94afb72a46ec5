"""Reading results files safely: open one, and read its attributes and datasets so that every
failure (missing, not HDF5, incomplete, damaged) is one ResultsFileError naming the file and
the dataset, with what to do about it."""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import h5py

from liaison_cli.errors import LiaisonError, ResultsFileError

#: What h5py raises for a damaged or unreadable object: OSError (HDF5 errors, e.g. "Can't
#: synchronously read data (filter returned failure during read)" for a corrupt gzip chunk),
#: RuntimeError and KeyError (broken object headers, links), ValueError (undecodable text).
DAMAGED = (OSError, RuntimeError, KeyError, ValueError)

#: The fix a damaged file calls for.
_RERUN = "the file is damaged; rerun the campaign that wrote it"


def reason(error: BaseException) -> str:
    """Return the cause of an h5py error: the text in its last parentheses, else the message.

    h5py words an HDF5 error as ``"<what failed> (<cause>)"``; the cause is what a user can
    recognise (``filter returned failure during read``, ``bad object header version``).
    """
    text = str(error).strip() or type(error).__name__
    match = re.search(r"\(([^()]+)\)\s*$", text)
    return match.group(1) if match else text


def file_format(path: str | os.PathLike) -> str | None:
    """Return the root ``format`` attribute of an HDF5 file (``""`` if it has none), or None
    when ``path`` is not a readable HDF5 file."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with h5py.File(path, "r") as file:
            return text(file.attrs.get("format", ""))
    except DAMAGED:
        return None


def open_file(path: Path, *, what: str = "results file", writer: str = "'liaison run'") -> Any:
    """Open ``path`` for reading; raise ResultsFileError if it is missing or not HDF5.

    Parameters
    ----------
    path : Path
    what : str
        What the file should be, for the messages (``"results file"``, ``"sweep file"``).
    writer : str
        The command that writes such a file, for the messages.
    """
    if not path.exists():
        raise ResultsFileError(f"{what} {path} does not exist; give the file {writer} wrote")
    if not path.is_file():
        raise ResultsFileError(f"{path} is not a file; give the {what} {writer} wrote")
    try:
        return h5py.File(path, "r")
    except DAMAGED as error:
        cause = reason(error)
        if "unable to lock file" in cause:  # HDF5's lock: another program is writing it
            raise ResultsFileError(
                f"{path} cannot be opened ({cause}): another program is writing it; wait for "
                "it to finish, or close it, and retry"
            ) from error
        raise ResultsFileError(
            f"{path} is not an HDF5 file, or is damaged ({cause}); give a {what} written by "
            f"{writer}, or rerun it"
        ) from error


@contextlib.contextmanager
def guarded(path: Path) -> Iterator[None]:
    """Turn an h5py failure escaping the block into a ResultsFileError naming ``path``.

    The :class:`Reader` names the dataset when it is the one reading; this catches the rest
    (group listings, attributes read by h5py while opening an object).
    """
    try:
        yield
    except LiaisonError:
        raise
    except DAMAGED as error:
        raise ResultsFileError(f"{path} cannot be read ({reason(error)}): {_RERUN}") from error


class Reader:
    """Attribute and dataset access below one group of an open file, each failure a one-line
    ResultsFileError naming the file and the object.

    Parameters
    ----------
    group : h5py.Group
        The file's root or a group (e.g. a sweep case); keys are relative to it.
    path : Path
        The file, for the messages.
    required_by : str
        What requires a missing object, for the messages (e.g. ``"results format version 1"``).
    optional : frozenset
        Keys that are optional in the layout (said so when one is missing anyway).
    """

    def __init__(
        self,
        group: Any,
        path: Path,
        *,
        required_by: str,
        optional: frozenset = frozenset(),
    ):
        self.group = group
        self.path = path
        self._required_by = required_by
        self._optional = optional
        self._prefix = group.name.strip("/")

    def where(self, key: str) -> str:
        """The object's path in the file (a sweep case's group prefixed)."""
        if not key:
            return self._prefix or "/"
        return f"{self._prefix}/{key}" if self._prefix else key

    def damaged(self, key: str, error: BaseException, kind: str = "dataset") -> ResultsFileError:
        return ResultsFileError(
            f"{self.path}: {kind} {self.where(key)!r} cannot be read ({reason(error)}): {_RERUN}"
        )

    def missing(self, key: str, kind: str = "dataset") -> ResultsFileError:
        optional = " (optional)" if key in self._optional else ""
        return ResultsFileError(
            f"{self.path} lacks {kind} {self.where(key)!r}{optional}, which {self._required_by} "
            "requires; the file is incomplete or was edited, rerun the campaign"
        )

    def has(self, key: str) -> bool:
        try:
            return key in self.group
        except DAMAGED as error:
            raise self.damaged(key, error, "object") from error

    def node(self, key: str) -> Any:
        """The group or dataset at ``key`` ("" for this group itself)."""
        if not key:
            return self.group
        if not self.has(key):
            raise self.missing(key)
        try:
            return self.group[key]
        except DAMAGED as error:
            raise self.damaged(key, error, "object") from error

    def dataset(self, key: str) -> h5py.Dataset:
        node = self.node(key)
        if not isinstance(node, h5py.Dataset):
            raise self.missing(key)
        return node

    def members(self, key: str) -> list[str]:
        """The names of the members of group ``key``, in file order."""
        node = self.node(key)
        if not isinstance(node, h5py.Group):
            raise self.missing(key, "group")
        try:
            return list(node.keys())
        except DAMAGED as error:
            raise self.damaged(key, error, "group") from error

    def value(self, key: str) -> Any:
        """The whole dataset ``key``: a numpy array, a scalar, or str for text."""
        dataset = self.dataset(key)
        try:
            if h5py.check_string_dtype(dataset.dtype) is not None:
                return dataset.asstr()[()]
            return dataset[()]
        except DAMAGED as error:
            raise self.damaged(key, error) from error

    def array(self, key: str) -> Any:
        dataset = self.dataset(key)
        try:
            return dataset[()]
        except DAMAGED as error:
            raise self.damaged(key, error) from error

    def strings(self, key: str) -> tuple[str, ...]:
        return tuple(str(value) for value in self.value(key))

    def text(self, key: str) -> str:
        return str(self.value(key))

    def attribute(self, key: str, name: str, default: Any = ...) -> Any:
        """Attribute ``name`` of object ``key`` ("" for this group); ``default`` if absent,
        else a missing attribute is an error."""
        node = self.node(key)
        try:
            if name not in node.attrs:
                if default is not ...:
                    return default
                raise ResultsFileError(
                    f"{self.path}: {self.where(key)!r} lacks attribute {name!r}, which "
                    f"{self._required_by} requires; the file is incomplete or was edited, rerun "
                    "the campaign"
                )
            value = node.attrs[name]
        except LiaisonError:
            raise
        except DAMAGED as error:
            raise self.damaged(
                f"{key}@{name}" if key else f"@{name}", error, "attribute"
            ) from error
        return text(value) if isinstance(value, bytes) else value


def text(value: Any) -> str:
    """Return an HDF5 string attribute as str (h5py may give bytes for fixed-length text)."""
    return value.decode() if isinstance(value, bytes) else str(value)


__all__ = ["DAMAGED", "Reader", "file_format", "guarded", "open_file", "reason", "text"]
