"""liaison: mission analysis for autonomous crosslink radionavigation (LiAISON) in cislunar space.

The core (dynamics, measurements, estimation, analysis, campaign) is a plain-array library;
``liaison_cli.cli`` is the command-line front end built on it.

Importing the package points numba's cache at a per-user cache directory (docs/design/numba.md)
before any kernel is decorated: compiled kernels must never be written inside the installed
package, where pip does not know them and an uninstall leaves a directory behind that Python
then imports as a namespace package (issue 10).
"""

import os as _os
import sys as _sys

__version__ = "0.1.0"

#: Environment variable that sets numba's cache directory; a value the user set is kept.
NUMBA_CACHE_ENV = "NUMBA_CACHE_DIR"


def source_fingerprint(root: str | None = None) -> str:
    """Return 16 hex digits of SHA-256 over the version and every ``.py`` file of the package
    (relative path and contents, in path order; ``root``: the package directory, by default
    this one).

    numba's cache checks only the file that defines a kernel (its modification time and
    size), while the filter kernel inlines helpers from other modules (process noise, NEES,
    the measurement model): after an edit of one of those alone a cached kernel would be
    stale and silently give the old numbers. Caching under this fingerprint makes any change
    of any source a fresh cache. About 5 ms per import.
    """
    import hashlib
    from pathlib import Path

    root = Path(root) if root is not None else Path(__file__).resolve().parent
    digest = hashlib.sha256(__version__.encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def numba_cache_dir() -> str:
    """Return the directory numba caches liaison's compiled kernels in.

    ``$NUMBA_CACHE_DIR`` when the user set it (used as given: the user then owns staleness);
    otherwise ``<user cache dir>/liaison/numba/<source fingerprint>`` (platformdirs:
    ``~/.cache/liaison/numba/...`` on Linux, ``~/Library/Caches/liaison/numba/...`` on macOS,
    ``%LOCALAPPDATA%\\liaison\\Cache\\numba\\...`` on Windows; :func:`source_fingerprint`).
    """
    given = _os.environ.get(NUMBA_CACHE_ENV)
    if given:
        return given
    import platformdirs

    base = _os.path.join(platformdirs.user_cache_dir("liaison", appauthor=False), "numba")
    return _os.path.join(base, source_fingerprint())


def _configure_numba_cache() -> None:
    """Set ``NUMBA_CACHE_DIR`` (and numba's loaded configuration, if numba is already imported)
    to :func:`numba_cache_dir`, falling back to a per-user temporary directory when that one
    cannot be written. Child processes (sweep workers) inherit the variable."""
    if _os.environ.get(NUMBA_CACHE_ENV):
        return
    import tempfile

    candidates = [numba_cache_dir()]
    uid = getattr(_os, "getuid", lambda: "user")()
    candidates.append(_os.path.join(tempfile.gettempdir(), f"liaison-{uid}", "numba"))
    for path in candidates:
        try:
            _os.makedirs(path, exist_ok=True)
        except OSError:
            continue
        if _os.access(path, _os.W_OK | _os.X_OK):
            break
    else:
        return  # nowhere writable: numba's own default (it then compiles every time)
    _os.environ[NUMBA_CACHE_ENV] = path
    if "numba" in _sys.modules:  # numba read its configuration already: update it
        from numba.core import config

        config.CACHE_DIR = path


_configure_numba_cache()
