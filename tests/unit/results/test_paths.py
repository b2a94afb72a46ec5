"""Output paths checked before the work (results/paths.py): one actionable line for a missing,
unwritable or wrong output, and liaison's own files accepted as before."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import h5py
import pytest

from liaison_cli.errors import InputError, OutputPathError
from liaison_cli.results import check_output_directory, check_output_file
from liaison_cli.results.sweep_file import SWEEP_FORMAT_NAME

AS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def _sweep_file(path: Path) -> Path:
    with h5py.File(path, "w") as file:
        file.attrs["format"] = SWEEP_FORMAT_NAME
    return path


def _one_line(error: pytest.ExceptionInfo) -> str:
    message = str(error.value)
    assert "\n" not in message
    assert isinstance(error.value, InputError)  # the CLI's exit code 2
    return message


def test_a_new_file_in_a_writable_directory_is_fine(tmp_path):
    assert check_output_file(tmp_path / "r.h5") == tmp_path / "r.h5"
    assert check_output_file(str(tmp_path / "r.h5")) == tmp_path / "r.h5"
    assert os.listdir(tmp_path) == []  # the write probe left nothing


def test_a_missing_directory_is_named_with_the_fix(tmp_path):
    with pytest.raises(OutputPathError) as error:
        check_output_file(tmp_path / "no" / "such" / "r.h5")
    message = _one_line(error)
    assert f"directory {tmp_path / 'no' / 'such'} does not exist" in message
    assert "mkdir -p" in message


def test_a_directory_given_as_the_file_is_refused(tmp_path):
    with pytest.raises(OutputPathError) as error:
        check_output_file(tmp_path)
    assert f"{tmp_path} is a directory" in _one_line(error)


def test_a_parent_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(OutputPathError) as error:
        check_output_file(tmp_path / "notes.txt" / "r.h5")
    assert "is not a directory" in _one_line(error)


def test_a_file_that_is_not_liaisons_is_not_replaced(tmp_path):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text("name: precious\n")
    with pytest.raises(OutputPathError) as error:
        check_output_file(scenario)
    message = _one_line(error)
    assert f"{scenario} exists and is not an HDF5 file" in message
    assert "give another --output" in message
    with h5py.File(tmp_path / "other.h5", "w") as file:
        file["x"] = 1.0
    with pytest.raises(OutputPathError, match="an HDF5 file, but not liaison's"):
        check_output_file(tmp_path / "other.h5")
    assert check_output_file(scenario, force=True) == scenario
    assert scenario.read_text() == "name: precious\n"


def test_liaisons_own_files_are_replaceable_by_kind(tmp_path, campaign_file):
    assert check_output_file(campaign_file) == campaign_file
    sweep = _sweep_file(tmp_path / "sweep.h5")
    with pytest.raises(OutputPathError, match="is a liaison sweep file"):
        check_output_file(sweep)  # `liaison run -o sweep.h5` would lose every case
    assert check_output_file(sweep, replaceable=("sweep",)) == sweep
    with pytest.raises(OutputPathError, match="is a liaison results file"):
        check_output_file(campaign_file, replaceable=("sweep",))
    with pytest.raises(ValueError, match="expected kinds among"):
        check_output_file(sweep, replaceable=("sweeps",))


@pytest.mark.skipif(AS_ROOT or sys.platform == "win32", reason="root ignores permission bits")
def test_a_read_only_directory_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        with pytest.raises(OutputPathError) as error:
            check_output_file(locked / "r.h5")
        assert f"directory {locked} is not writable" in _one_line(error)
        with pytest.raises(OutputPathError, match="is not writable"):
            check_output_directory(locked / "report")
    finally:
        locked.chmod(0o755)


def test_a_directory_where_files_cannot_be_made_is_refused_whoever_runs():
    """sysfs refuses new files even to root, while its permission bits say writable: the
    write probe, not os.access, is what decides."""
    sysfs = Path("/sys")
    if not sysfs.is_dir():
        pytest.skip("no /sys on this system")
    try:
        (sysfs / "liaison-probe").open("w").close()
    except OSError:
        pass
    else:
        pytest.skip("/sys accepts new files here")
    with pytest.raises(OutputPathError) as error:
        check_output_file(sysfs / "r.h5")
    assert "/sys" in _one_line(error)


def test_report_directories(tmp_path, campaign_file):
    assert check_output_directory(tmp_path) == tmp_path
    assert check_output_directory(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert not (tmp_path / "a").exists()  # checked, not made
    with pytest.raises(OutputPathError) as error:
        check_output_directory(campaign_file)
    assert "exists and is not a directory" in _one_line(error)
    with pytest.raises(OutputPathError, match="is not a directory"):
        check_output_directory(campaign_file / "report")
