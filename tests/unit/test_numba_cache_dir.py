"""The numba cache directory is keyed by the package's sources (liaison_cli/__init__.py).

numba checks only the file that defines a cached kernel; the filter kernel inlines helpers
from other modules (estimation/process_noise.py, consistency.py, measurements/kernels.py), so
an edit of one of those alone must still give a fresh cache, or a stale kernel silently gives
the old numbers.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import liaison_cli

PACKAGE = Path(liaison_cli.__file__).resolve().parent


def _copy(tmp_path: Path) -> Path:
    root = tmp_path / "liaison_cli"
    shutil.copytree(PACKAGE, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def test_an_edit_of_an_inlined_helper_changes_the_fingerprint(tmp_path):
    root = _copy(tmp_path)
    before = liaison_cli.source_fingerprint(root)
    assert before == liaison_cli.source_fingerprint(PACKAGE)  # contents, not location
    helper = root / "estimation" / "process_noise.py"
    original = helper.read_bytes()
    helper.write_bytes(original + b"\n# an edit\n")
    assert liaison_cli.source_fingerprint(root) != before
    helper.write_bytes(original)
    assert liaison_cli.source_fingerprint(root) == before


def test_a_new_module_changes_the_fingerprint(tmp_path):
    root = _copy(tmp_path)
    before = liaison_cli.source_fingerprint(root)
    (root / "analysis" / "new.py").write_text("X = 1\n")
    assert liaison_cli.source_fingerprint(root) != before


def test_the_default_cache_directory_ends_with_the_fingerprint(monkeypatch, tmp_path):
    monkeypatch.delenv(liaison_cli.NUMBA_CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path = Path(liaison_cli.numba_cache_dir())
    assert path.name == liaison_cli.source_fingerprint()
    assert path.parent == tmp_path / "liaison" / "numba"


def test_a_cache_directory_the_user_set_is_used_as_given(monkeypatch, tmp_path):
    monkeypatch.setenv(liaison_cli.NUMBA_CACHE_ENV, str(tmp_path / "mine"))
    assert liaison_cli.numba_cache_dir() == str(tmp_path / "mine")
