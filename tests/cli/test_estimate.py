"""`liaison estimate SCENARIO --tdm FILE` (issue 13 item 4): the JSON structure of the issue,
the HDF5 file (units, dimension scales), the OEM of the estimate read back by our reader, and
malformed TDMs each refused with one located error, exit 2, no traceback, no output."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import pytest
from ccsds_messages import header
from typer.testing import CliRunner

from liaison_cli.campaign.monte_carlo import run_campaign
from liaison_cli.ccsds import Epochs, read_oem, write_tdm
from liaison_cli.ccsds.export import tdm_from_measurements
from liaison_cli.cli import app
from liaison_cli.results.estimate_file import read_estimate
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

runner = CliRunner()
BASELINE = Path(__file__).parents[2] / "scenarios" / "paper" / "baseline.yaml"
#: Three hours of the paper's baseline (12 states, range only), with its epoch.
SHORT = (
    BASELINE.read_text()
    .replace("duration_s: 1209600.0", "duration_s: 10800.0")
    .replace("after_day: 6", "after_day: 0.05")
)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The scenario file and a TDM of run 0 of its campaign (library writer, TDB epochs)."""
    assert "duration_s: 10800.0" in SHORT
    root = tmp_path_factory.mktemp("estimate")
    scenario = root / "short.yaml"
    scenario.write_text(SHORT)
    setup = assemble_campaign(load_scenario_text(SHORT))[0]
    result = run_campaign(setup, n_runs=1, seed=3)
    names = setup.spacecraft
    links = {
        o.name.rpartition(".")[0]: (names[o.spec.initiator], names[o.spec.transponder])
        for o in setup.observables
    }
    tdm = tdm_from_measurements(
        header=header(),
        epoch=Epochs.parse_one(setup.epoch.tdb_iso(decimals=9), "TDB"),
        t_s=result.measurement_t_s,
        observable_names=result.observable_names,
        values=result.measurement_values[0],
        sigmas=result.measurement_sigma,
        links=links,
        decimals=9,
    )
    path = root / "run0.tdm"
    path.write_text(write_tdm(tdm))
    return scenario, path


def test_estimate_json_files_and_oem(files, tmp_path):
    scenario, tdm = files
    out, oem = tmp_path / "est.h5", tmp_path / "est.oem"
    args = ["estimate", str(scenario), "--tdm", str(tdm), "-o", str(out), "--oem", str(oem)]
    run = runner.invoke(app, [*args, "--json"])
    assert run.exit_code == 0, run.output
    doc = json.loads(run.stdout)
    assert set(doc) == {"spacecraft", "residuals"}
    assert set(doc["residuals"]) == {"used", "rejected", "rms"}
    for row in doc["spacecraft"].values():
        assert set(row) == {
            "position_sigma_final_m",
            "velocity_sigma_final_m_s",
            "position_error_final_m",
            "velocity_error_final_m_s",
        }
        assert row["position_sigma_final_m"] > 0 and row["position_error_final_m"] is not None
    stored = read_estimate(out)
    assert stored.summary == doc
    with h5py.File(out) as f:

        def check(name, node):
            if isinstance(node, h5py.Dataset):
                assert "units" in node.attrs, name

        f.visititems(check)
        assert f["estimate/states"].dims[0][0].name == "/estimate/time"
    # the OEM: one segment per spacecraft, the epochs of the filter
    read = read_oem(oem)
    assert [s.object_name for s in read.segments] == ["LUMIO", "LPF"]
    assert len(read.segments[0].epochs) == stored.arrays["t_s"].size
    # liaison report draws the residuals from the file
    run = runner.invoke(app, ["report", str(out), "-o", str(tmp_path / "rep")])
    assert run.exit_code == 0, run.output
    assert (tmp_path / "rep" / "residuals.png").stat().st_size > 0
    assert "measurements used" in (tmp_path / "rep" / "report.md").read_text()
    # without a truth: errors null
    run = runner.invoke(app, [*args[:4], "-o", str(tmp_path / "b.h5"), "--no-truth", "--json"])
    assert run.exit_code == 0, run.output
    rows = json.loads(run.stdout)["spacecraft"].values()
    assert all(r["position_error_final_m"] is None for r in rows)
    # the table form
    run = runner.invoke(app, [*args[:4], "-o", str(tmp_path / "c.h5")])
    assert run.exit_code == 0 and "post-fit RMS" in run.output


def _replace(text: str, old: str, new: str, count: int = 1) -> str:
    assert old in text, old
    return text.replace(old, new, count)


def _first_record(text: str) -> str:
    return next(line for line in text.splitlines() if line.startswith("RANGE ="))


#: kind -> (damage to the valid TDM text, keyword the error must name)
MALFORMED = {
    "participant not in the scenario": (
        lambda t: _replace(t, "PARTICIPANT_1 = LPF", "PARTICIPANT_1 = CAPSTONE"),
        "PARTICIPANT_1",
    ),
    "participants not linked": (
        lambda t: _replace(t, "PARTICIPANT_2 = LUMIO", "PARTICIPANT_2 = LPF"),
        "PARTICIPANT_2",
    ),
    "one-way path": (lambda t: _replace(t, "PATH = 1,2,1", "PATH = 1,2"), "PATH"),
    "unsupported time system": (
        lambda t: _replace(t, "TIME_SYSTEM = TDB", "TIME_SYSTEM = GPS"),
        "TIME_SYSTEM",
    ),
    "range units not km": (
        lambda t: _replace(t, "RANGE_UNITS = km", "RANGE_UNITS = RU"),
        "RANGE_UNITS",
    ),
    "a data type the link does not measure": (
        lambda t: "\n".join(
            line
            for line in _replace(t, "RANGE =", "DOPPLER_INSTANTANEOUS =", 10**9).splitlines()
            if not line.startswith("COMMENT RANGE 1-sigma")
        ),
        "DOPPLER_INSTANTANEOUS",
    ),
    "record before the scenario epoch": (
        lambda t: _replace(t, _first_record(t), "RANGE = 2024-04-18T20:00:00.000000000 7.0e4"),
        "RANGE",
    ),
    "epochs not increasing": (
        lambda t: _replace(t, _first_record(t), _first_record(t) + "\n" + _first_record(t)),
        "RANGE",
    ),
    "unknown keyword": (lambda t: _replace(t, "MODE = SEQUENTIAL", "MODES = SEQUENTIAL"), "MODES"),
    "malformed number": (
        lambda t: _replace(t, _first_record(t), _first_record(t).rsplit(" ", 1)[0] + " 7.0e4x"),
        "RANGE",
    ),
    "missing DATA_STOP": (lambda t: _replace(t, "DATA_STOP", ""), "DATA_STOP"),
    "malformed sigma comment": (
        lambda t: _replace(t, "COMMENT RANGE 1-sigma: ", "COMMENT RANGE 1-sigma: x"),
        "COMMENT",
    ),
    "unknown time tag reference": (
        lambda t: _replace(t, "TIMETAG_REF = RECEIVE", "TIMETAG_REF = TRANSMIT"),
        "TIMETAG_REF",
    ),
}


@pytest.mark.parametrize("kind", sorted(MALFORMED))
def test_malformed_tdm_is_one_located_error(files, tmp_path, kind):
    scenario, tdm = files
    damage, keyword = MALFORMED[kind]
    bad = tmp_path / "bad.tdm"
    bad.write_text(damage(tdm.read_text()))
    out = tmp_path / "est.h5"
    run = runner.invoke(app, ["estimate", str(scenario), "--tdm", str(bad), "-o", str(out)])
    assert run.exit_code == 2, run.output
    lines = [line for line in run.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), run.output
    assert str(bad) in lines[0] and keyword in lines[0], lines[0]
    assert "Traceback" not in run.output
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]
