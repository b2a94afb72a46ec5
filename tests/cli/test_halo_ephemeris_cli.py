"""`liaison halo --model ephemeris` end to end (issue 12 item 4), on a 10-day arc: the continuity
residuals it prints meet the issue's 1 m / 1 mm/s, the YAML it prints is the corrected initial
state, and the trajectory files read back (ours and ccsds-ndm)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import yaml
from ccsds_messages import assert_within_printed
from ccsds_ndm.ndm_io import NdmIo
from typer.testing import CliRunner

from liaison_cli import frames
from liaison_cli.ccsds import read_oem
from liaison_cli.cli import app
from liaison_cli.results.trajectory_file import read_trajectories

runner = CliRunner()
ARGS = [
    "halo",
    "--point",
    "L2",
    "--family",
    "south",
    "--jacobi",
    "3.09",
    "--model",
    "ephemeris",
    "--epoch",
    "2024-04-18T21:00:00",
    "--days",
    "10",
]


def test_quasi_halo_json_files_and_yaml(tmp_path):
    out, oem = tmp_path / "qh.h5", tmp_path / "qh.oem"
    result = runner.invoke(
        app, [*ARGS, "--json", "-o", str(out), "--oem", str(oem), "--step", "1h"]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert max(summary["position_residuals_m"]) <= 1.0  # issue 12 acceptance
    assert max(summary["velocity_residuals_m_s"]) <= 1e-3
    assert summary["days"] == 10.0 and summary["epoch_utc"] == "2024-04-18T21:00:00.000"
    # the YAML a scenario pastes holds the corrected initial state, exactly (repr digits)
    pasted = yaml.safe_load(summary["scenario_yaml"])
    state = pasted["spacecraft"][0]["initial_state"]
    assert (state["type"], state["central_body"], state["frame"]) == ("cartesian", "earth", "gcrf")
    np.testing.assert_array_equal(state["state"], summary["initial_state_gcrf_si"])
    # the HDF5 trajectory starts there, hourly, and reaches day 10
    stored = read_trajectories(out)
    assert stored.frame == "earth_centred_inertial"
    # to rounding: the propagation returns t = 0 through its canonical units and back (1 ulp)
    np.testing.assert_allclose(
        stored.states_si[0, 0], summary["initial_state_gcrf_si"], rtol=4.5e-16, atol=0
    )
    assert stored.t_s[-1] == 10 * 86400.0 and np.all(np.diff(stored.t_s) <= 3600.0)
    # the OEM: EME2000 = frame bias of the GCRF states, to the printed precision
    message = read_oem(oem)
    expected = frames.icrf_to_eme2000(stored.states_si[0])
    assert_within_printed(message.segments[0].states_si, expected, 1000.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        NdmIo().from_string(oem.read_text())


def test_ephemeris_model_needs_an_epoch_and_a_bad_epoch_exits_2(tmp_path):
    result = runner.invoke(app, ARGS[:-4] + ["--days", "10"])
    assert result.exit_code == 2 and "--epoch" in result.output
    bad = [*ARGS[:-3], "2024-13-18T21:00:00", "--days", "1"]
    result = runner.invoke(app, bad)
    assert result.exit_code == 2 and "2024-13-18T21:00:00" in result.output
    assert "Traceback" not in result.output
