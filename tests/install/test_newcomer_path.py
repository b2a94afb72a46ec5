"""The README's newcomer sequence on a fresh virtual environment (issue 10).

``pip install .`` (non-editable), a first ``liaison run`` (numba compiles its kernels) and a
second one (the kernels load from numba's cache), then ``pip install -e ".[test]"`` and
``liaison --version`` from another directory. Before the fix, the first run wrote numba's cache
files into ``site-packages/liaison_cli/*/__pycache__/``; the editable install's uninstall left
that directory behind and every later ``liaison`` failed with ``ImportError: cannot import
name '__version__' from 'liaison_cli' (unknown location)``. And the first (compiling) run's
numbers differed from the cached runs' by ~1e-8 relative (a fastmath flag): the two runs here
must print the same summary to the last bit.

The new environment sees this environment's third-party packages through a ``.pth`` file (so
that nothing is downloaded but the build backend) but not liaison itself, whose distribution
and editable finder are left out; the numba cache goes to a temporary user cache directory.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BASELINE = REPO / "scenarios" / "paper" / "baseline.yaml"

pytestmark = pytest.mark.slow


def _sh(args: list[str], *, cwd: Path, env: dict[str, str], timeout: float = 600.0):
    result = subprocess.run(
        args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    assert result.returncode == 0, (
        f"{' '.join(map(str, args))} exited {result.returncode}\n"
        f"stdout:\n{result.stdout[-4000:]}\nstderr:\n{result.stderr[-4000:]}"
    )
    return result


def _parent_packages(tmp: Path) -> Path:
    """A directory of links to this environment's packages, liaison's own files left out."""
    out = tmp / "parent-packages"
    out.mkdir()
    seen: set[str] = set()
    for key in ("purelib", "platlib"):
        site = Path(sysconfig.get_paths()[key])
        if not site.is_dir() or str(site) in seen:
            continue
        seen.add(str(site))
        for entry in site.iterdir():
            name = entry.name.lower()
            if name.endswith(".pth") or "liaison" in name or (out / entry.name).exists():
                continue
            (out / entry.name).symlink_to(entry)
    return out


def _source_copy(tmp: Path) -> Path:
    """The repository's tracked files (a clean clone's content), without build leftovers."""
    out = tmp / "src"
    ignore = shutil.ignore_patterns(
        ".git", "__pycache__", "*.egg-info", "build", "dist", "*.h5", ".hypothesis", "*_plots"
    )
    shutil.copytree(REPO, out, ignore=ignore, symlinks=True)
    return out


def test_readme_commands_in_order_leave_a_working_liaison(tmp_path):
    src = _source_copy(tmp_path)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    bin_dir = venv / ("Scripts" if os.name == "nt" else "bin")
    python = bin_dir / "python"
    purelib = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    Path(purelib, "_liaison_test_parent.pth").write_text(f"{_parent_packages(tmp_path)}\n")
    home = tmp_path / "home"
    home.mkdir()
    env = {
        key: value
        for key, value in os.environ.items()
        if not key.startswith(("NUMBA_", "PYTHON", "VIRTUAL_ENV", "PIP_REQUIRE"))
    }
    env.update(
        PATH=f"{bin_dir}{os.pathsep}{env.get('PATH', '')}",
        VIRTUAL_ENV=str(venv),
        HOME=str(home),
        XDG_CACHE_HOME=str(home / ".cache"),
        PIP_DISABLE_PIP_VERSION_CHECK="1",
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()

    # README command 1, on a short arc: `pip install .` then `liaison run`
    _sh(["pip", "install", "."], cwd=src, env=env)
    scenario = elsewhere / "short.yaml"
    scenario.write_text(
        BASELINE.read_text()
        .replace("duration_s: 1209600.0", "duration_s: 10800.0")
        .replace("after_day: 6 ", "after_day: 0.0625 ")
    )
    summaries, notices = [], []
    for attempt in ("compiling", "cached"):
        out = _sh(
            ["liaison", "run", str(scenario), "--runs", "3", "--json", "-o", f"{attempt}.h5"],
            cwd=elsewhere,
            env=env,
        )
        summaries.append(json.loads(out.stdout))
        notices.append("compiling the numba kernels" in out.stderr)
    assert notices == [True, False], "the first run must say it compiles, the second not"
    installed = Path(purelib) / "liaison_cli"
    compiled = [p for p in installed.rglob("*") if p.suffix in (".nbi", ".nbc")]
    assert not compiled, f"numba wrote its cache inside the installed package: {compiled[:3]}"
    cache = home / ".cache" / "liaison" / "numba"
    assert any(cache.rglob("*.nbi")), f"no numba index in the per-user cache {cache}"
    for summary in summaries:  # wall time and output paths are the only differences
        summary.pop("elapsed_s")
        summary.pop("output", None)
    assert summaries[0] == summaries[1], "the compiling run and the cached run differ"

    # README command 2's install, then liaison from another directory
    _sh(["pip", "install", "-e", ".[test]"], cwd=src, env=env)
    version = _sh(["liaison", "--version"], cwd=elsewhere, env=env)
    assert version.stdout.startswith("liaison "), version.stdout
    where = _sh(
        [python, "-c", "import liaison_cli; print(liaison_cli.__file__)"], cwd=elsewhere, env=env
    )
    assert Path(where.stdout.strip()).resolve() == (src / "liaison_cli" / "__init__.py").resolve()
