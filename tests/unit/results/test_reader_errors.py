"""Every failure to read a results or sweep file is one ResultsFileError line naming the file
(and the dataset, when one is at fault): missing, not HDF5, truncated, not liaison's, newer,
incomplete, and a corrupt gzip chunk (h5py: "filter returned failure during read")."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

from liaison_cli.errors import ResultsFileError
from liaison_cli.results import (
    has_observability,
    read_campaign,
    read_observability,
    read_overview,
    read_summary,
)
from liaison_cli.results.layout import FORMAT_VERSION
from liaison_cli.results.sweep_file import (
    CaseSource,
    SweepCaseRecord,
    case_group,
    finished_cases,
    read_sweep,
    write_sweep,
)

READERS = {
    "read_campaign": read_campaign,
    "read_overview": read_overview,
    "read_summary": read_summary,
    "read_observability": read_observability,
    "has_observability": has_observability,
    "read_sweep": read_sweep,
}
#: Readers of one campaign (the others read other kinds of file).
CAMPAIGN_READERS = ("read_campaign", "read_overview", "read_summary")


def corrupt_chunk(path: Path, dataset: str, chunk: int = 1) -> None:
    """Overwrite 32 bytes in the middle of one stored (gzip) chunk of ``dataset``, located with
    h5py's low-level chunk index: inflate then fails its check, as on a damaged disk."""
    with h5py.File(path, "r") as file:
        info = file[dataset].id.get_chunk_info(chunk)
        assert file[dataset].compression == "gzip" and info.size > 64
    with open(path, "r+b") as raw:
        raw.seek(info.byte_offset + info.size // 2)
        raw.write(b"\0" * 32)


def one_line(error: pytest.ExceptionInfo) -> str:
    message = str(error.value)
    assert "\n" not in message and "Traceback" not in message
    return message


def sweep_of(tmp_path: Path, part: Path) -> Path:
    """A sweep file of one case, 'a', copied from the campaign file ``part``."""
    record = SweepCaseRecord(
        name="a", index=0, status="ok", fingerprint="f" * 64, seed=1, n_runs=5, overrides={}
    )
    return write_sweep(
        tmp_path / "sweep.h5",
        sweep_name="tiny",
        sweep_text="name: tiny\n",
        base_text="name: base\n",
        sweep_seed=1,
        seeds="derived",
        mode="product",
        software_version="0.1.0",
        cases=[(record, CaseSource(part))],
    )


@pytest.mark.parametrize("reader", READERS)
def test_a_missing_file_is_named(tmp_path, reader):
    with pytest.raises(ResultsFileError) as error:
        READERS[reader](tmp_path / "missing.h5")
    message = one_line(error)
    assert f"{tmp_path / 'missing.h5'} does not exist" in message


@pytest.mark.parametrize("reader", READERS)
def test_a_file_that_is_not_hdf5_is_named(tmp_path, reader):
    path = tmp_path / "notes.h5"
    path.write_text("not hdf5")
    with pytest.raises(ResultsFileError) as error:
        READERS[reader](path)
    assert f"{path} is not an HDF5 file" in one_line(error)


@pytest.mark.parametrize("reader", READERS)
def test_a_truncated_file_is_named(tmp_path, reader, campaign_file):
    """What a writer killed in the middle would leave, were the write not atomic."""
    data = campaign_file.read_bytes()
    campaign_file.write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultsFileError) as error:
        READERS[reader](campaign_file)
    assert f"{campaign_file} is not an HDF5 file, or is damaged (truncated file" in one_line(error)


@pytest.mark.parametrize("reader", READERS)
def test_a_foreign_hdf5_file_is_named(tmp_path, reader):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as file:
        file["x"] = 1.0
    with pytest.raises(ResultsFileError) as error:
        READERS[reader](path)
    message = one_line(error)
    assert f"{path} is not a liaison" in message and "format=''" in message


@pytest.mark.skipif(
    os.environ.get("HDF5_USE_FILE_LOCKING", "").upper() == "FALSE", reason="HDF5 locks are off"
)
def test_a_file_another_program_is_writing_says_so(campaign_file):
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import h5py, sys, time; f = h5py.File(sys.argv[1], 'a'); print(1, flush=True); "
            "time.sleep(60)",
            str(campaign_file),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        holder.stdout.readline()
        with pytest.raises(ResultsFileError) as error:
            read_summary(campaign_file)
    finally:
        holder.kill()
        holder.wait()
    assert "another program is writing it; wait for it to finish" in one_line(error)


@pytest.mark.parametrize("reader", CAMPAIGN_READERS + ("read_observability",))
def test_a_newer_format_says_to_upgrade(reader, campaign_file):
    with h5py.File(campaign_file, "a") as file:
        file.attrs["format_version"] = FORMAT_VERSION + 1
    with pytest.raises(ResultsFileError) as error:
        READERS[reader](campaign_file)
    assert "upgrade liaison" in one_line(error)


@pytest.mark.parametrize("reader", CAMPAIGN_READERS)
def test_a_missing_summary_dataset_is_named(reader, campaign_file):
    with h5py.File(campaign_file, "a") as file:
        del file["summary/after_day"]
    with pytest.raises(ResultsFileError) as error:
        READERS[reader](campaign_file)
    assert f"{campaign_file} lacks dataset 'summary/after_day'" in one_line(error)


def test_a_missing_attribute_is_named(campaign_file):
    with h5py.File(campaign_file, "a") as file:
        del file.attrs["seed"]
    with pytest.raises(ResultsFileError) as error:
        read_overview(campaign_file)
    assert "lacks attribute 'seed'" in one_line(error)


def test_a_corrupt_chunk_names_the_dataset(campaign_file):
    corrupt_chunk(campaign_file, "estimation/errors")
    with pytest.raises(ResultsFileError) as error:
        read_campaign(campaign_file)
    message = one_line(error)
    assert message.startswith(f"{campaign_file}: dataset 'estimation/errors' cannot be read (")
    assert "filter" in message and "the file is damaged; rerun" in message
    # the summary and the overview need no per-run array: still readable
    assert read_overview(campaign_file).n_runs == read_summary(campaign_file).diverged_runs + 3


def test_a_corrupt_chunk_of_a_sweep_case_names_its_group(tmp_path, campaign_file):
    sweep = sweep_of(tmp_path, campaign_file)
    corrupt_chunk(sweep, "cases/a/estimation/sigmas", chunk=0)
    assert [case.name for case in read_sweep(sweep).cases] == ["a"]
    with pytest.raises(ResultsFileError) as error:
        read_campaign(sweep, group=case_group("a"))
    assert f"{sweep}: dataset 'cases/a/estimation/sigmas' cannot be read" in one_line(error)


def test_a_missing_sweep_case_group_is_named(tmp_path, campaign_file):
    sweep = sweep_of(tmp_path, campaign_file)
    with pytest.raises(ResultsFileError, match="has no group 'cases/b'"):
        read_campaign(sweep, group=case_group("b"))
    with h5py.File(sweep, "a") as file:
        del file["cases/a"]
    with pytest.raises(ResultsFileError) as error:
        read_sweep(sweep)
    assert "lacks group 'cases/a'" in one_line(error)


def test_a_damaged_sweep_output_is_an_error_and_a_damaged_part_is_recomputed(
    tmp_path, campaign_file
):
    sweep = sweep_of(tmp_path, campaign_file)
    parts = tmp_path / "sweep.h5.parts"
    parts.mkdir()
    (parts / ("e" * 64 + ".h5")).write_bytes(campaign_file.read_bytes()[:1000])
    found = finished_cases(sweep, {"a": "f" * 64, "b": "e" * 64})
    assert found == {"a": CaseSource(sweep, case_group("a"))}  # b's truncated part: redo
    with h5py.File(sweep, "a") as file:
        del file.attrs["sweep_name"]
    with pytest.raises(ResultsFileError, match="lacks attribute 'sweep_name'"):
        read_sweep(sweep)


def test_report_of_a_corrupt_file_is_one_error_naming_the_dataset(tmp_path, campaign_file):
    """`liaison report` reads through liaison_cli.results: the same one-line error."""
    from liaison_cli.report.markdown import write_report

    corrupt_chunk(campaign_file, "estimation/errors")
    with pytest.raises(ResultsFileError) as error:
        write_report(campaign_file, tmp_path / "report")
    assert "dataset 'estimation/errors' cannot be read" in one_line(error)
