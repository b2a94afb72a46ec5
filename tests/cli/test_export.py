"""`liaison export` and `liaison propagate` end to end on a 3-hour, 2-run baseline: every file
written is read back by our readers (to the printed precision) and by the independent parser
ccsds-ndm (GPL-3, test extra only) with warnings as errors; the OEM's first state is the
scenario's initial state mapped; a result without an epoch exits 2 with a message saying to
add `epoch_utc`, and writes nothing."""

from __future__ import annotations

import re
import shutil
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
from ccsds_messages import assert_within_printed
from ccsds_ndm.ndm_io import NdmIo
from typer.testing import CliRunner

from liaison_cli.ccsds import read_oem, read_opm, read_tdm
from liaison_cli.ccsds.kvn import format_number
from liaison_cli.cli import app
from liaison_cli.cli.navdata import StateFrame
from liaison_cli.frames import Frame
from liaison_cli.results import read_campaign
from liaison_cli.results.layout import NO_CALENDAR_EPOCH
from liaison_cli.results.trajectory_file import read_trajectories
from liaison_cli.time import Epoch

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
MINIMAL = REPO / "tests" / "data" / "scenarios" / "minimal.yaml"
runner = CliRunner()
_KM = 1000.0


def _short_baseline(directory: Path, hours: float = 3.0) -> Path:
    text = (PAPER / "baseline.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", f"duration_s: {hours * 3600.0}")
    text = text.replace("after_day: 6 ", f"after_day: {hours / 48.0} ")
    path = directory / "baseline_short.yaml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    """A 3-hour, 2-run baseline results file (the paper's epoch 2024-04-18T21:00:00 UTC)."""
    directory = tmp_path_factory.mktemp("export")
    scenario = _short_baseline(directory)
    out = directory / "results.h5"
    result = runner.invoke(app, ["run", str(scenario), "--runs", "2", "-o", str(out), "--no-plots"])
    assert result.exit_code == 0, result.output
    return out


def _printed(values_si, km_per_unit: float = _KM) -> np.ndarray:
    """The values as the file prints them (16 significant digits of the value in km)."""
    return np.vectorize(lambda v: float(format_number(v)))(np.asarray(values_si) / km_per_unit)


def _frame(stored) -> StateFrame:
    ref = stored.state_reference
    return StateFrame.of(
        ref.frame,
        Epoch.from_tdb_jd(*ref.epoch_tdb_jd),
        stored.resolved_parameters["system"],
        where="test",
    )


def _ndm(path: Path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return NdmIo().from_string(path.read_text())


def test_export_truth_tdm_and_opm_read_back_by_ours_and_by_ccsds_ndm(campaign, tmp_path):
    oem, tdm, opm = tmp_path / "truth.oem", tmp_path / "run1.tdm", tmp_path / "start.opm"
    result = runner.invoke(
        app,
        [
            "export",
            str(campaign),
            "--run",
            "1",
            "--oem",
            str(oem),
            "--tdm",
            str(tdm),
            "--initial-estimate",
            str(opm),
        ],
    )
    assert result.exit_code == 0, result.output
    stored = read_campaign(campaign)
    r = stored.result
    frame = _frame(stored)

    # OEM: one segment per spacecraft; the first state is the scenario's initial state mapped
    # (resolved state_rot_si, the scenario's own numbers) to the printed precision
    message = read_oem(oem)
    assert [s.object_name for s in message.segments] == list(r.spacecraft)
    for k, segment in enumerate(message.segments):
        assert (segment.ref_frame, segment.center_name, segment.epochs.time_system) == (
            "EME2000",
            "EARTH",
            "TDB",
        )
        initial = np.array(
            stored.resolved_parameters["spacecraft"][r.spacecraft[k]]["state_rot_si"]
        )
        first = frame.to_eme2000(initial[None], np.zeros(1))[0]
        assert_within_printed(segment.states_si[0], first, _KM)
        mapped = frame.to_eme2000(r.truth_states[k], r.t_s)
        assert_within_printed(segment.states_si, mapped, _KM)
        t_back = segment.epochs.seconds_since(segment.epochs[0])
        np.testing.assert_allclose(t_back, r.t_s, rtol=0, atol=1e-9)  # 9 decimals printed
        assert any("instantaneous Earth-Moon frame" in c for c in segment.comments)

    # TDM: the run's measurement values, its 1-sigma, initiator / transponder
    track = read_tdm(tdm)
    link = stored.resolved_parameters["links"][0]
    values = r.measurement_values[1][:, 0]
    measured = np.isfinite(values)
    ranges = np.concatenate([s.range_m for s in track.segments])
    assert_within_printed(ranges, values[measured], _KM)
    for s in track.segments:
        assert s.participants == (link["initiator"], link["transponder"])
        assert s.range_sigma_m == pytest.approx(
            float(r.measurement_sigma[measured][0, 0]), rel=1e-15
        )
    epochs = np.concatenate(
        [s.range_epochs.seconds_since(track.segments[0].range_epochs[0]) for s in track.segments]
    )
    t_meas = r.measurement_t_s[measured]
    np.testing.assert_allclose(epochs, t_meas - t_meas[0], rtol=0, atol=1e-9)

    # OPM per spacecraft: the run's initial estimate = truth + stored error at t = 0 (float32
    # rounding of the stored error), mapped; the a-priori covariance rotated, SPD
    for k, name in enumerate(r.spacecraft):
        start = read_opm(tmp_path / f"start_{name}.opm")
        estimate_rot = r.truth_states[k, 0] + r.errors[1, 0, 6 * k : 6 * k + 6]
        expected = frame.to_eme2000(estimate_rot[None], np.zeros(1))[0]
        tolerance = np.abs(frame.jacobian(estimate_rot, [0.0])[0]) @ (
            np.abs(r.errors[1, 0, 6 * k : 6 * k + 6]) * 2.0**-15
        )
        assert np.all(np.abs(start.state_si - expected) <= tolerance + 1e-6)
        assert np.all(np.linalg.eigvalsh(start.covariance_si) > 0)
        # the rotation keeps the a priori's size: trace of the position block = 3 sigma^2
        # times (d / L)^2, the Earth-Moon distance over the CRTBP unit at the epoch
        sigma = stored.resolved_parameters["campaign"]["filter"]["position_sigma_m"]
        ratio = np.trace(start.covariance_si[:3, :3]) / (3 * sigma**2)
        assert 0.9 < ratio < 1.2

    # ccsds-ndm: each file parsed with warnings as errors, the same numbers
    tree = _ndm(oem)
    assert [seg.metadata.object_name for seg in tree.body.segment] == list(r.spacecraft)
    row = tree.body.segment[0].data.state_vector[0]
    theirs = [getattr(row, a) for a in ("x", "y", "z", "x_dot", "y_dot", "z_dot")]
    theirs = [t.value if hasattr(t, "value") else float(t) for t in theirs]
    first_line = next(line for line in oem.read_text().splitlines() if line[:4] == "2024")
    np.testing.assert_array_equal(theirs, [float(v) for v in first_line.split()[1:]])
    tree = _ndm(tdm)
    got = [
        o.range for seg in tree.body.segment for o in seg.data.observation if o.range is not None
    ]
    text = [
        float(line.split()[-1])
        for line in tdm.read_text().splitlines()
        if line.startswith("RANGE =")
    ]
    np.testing.assert_array_equal(got, text)
    assert len(got) == int(measured.sum())
    tree = _ndm(tmp_path / f"start_{r.spacecraft[0]}.opm")
    assert tree.body.segment.metadata.ref_frame == "EME2000"


def test_export_estimate_carries_a_covariance_and_utc_epochs_start_at_epoch_utc(campaign, tmp_path):
    oem = tmp_path / "estimate.oem"
    result = runner.invoke(
        app, ["export", str(campaign), "--oem", str(oem), "--estimate", "--time-system", "UTC"]
    )
    assert result.exit_code == 0, result.output
    assert "no full filter covariance" in result.output  # said, since the file has sigmas only
    stored = read_campaign(campaign)
    r = stored.result
    frame = _frame(stored)
    message = read_oem(oem)
    # the scenario's epoch_utc, written by ERFA from the TDB Julian date and back to UTC
    assert message.segments[0].epochs.format()[0] == "2024-04-18T21:00:00.000000000"
    for k, segment in enumerate(message.segments):
        estimate = r.truth_states[k] + r.errors[0][:, 6 * k : 6 * k + 6]
        assert_within_printed(segment.states_si, frame.to_eme2000(estimate, r.t_s), _KM)
        cov = segment.covariance.matrices_si  # (T, 6, 6), EME2000
        # the position variance is invariant under the rotation up to the (d / L)^2 scale
        sigma2 = np.sum(r.sigmas[0][:, 6 * k : 6 * k + 3] ** 2, axis=1)
        ratio = np.trace(cov[:, :3, :3], axis1=1, axis2=2) / sigma2
        assert np.all((ratio > 0.9) & (ratio < 1.2))
    _ndm(oem)  # ccsds-ndm reads the covariance section without a warning


def test_export_step_propagates_the_truth_again_through_the_stored_states(campaign, tmp_path):
    """--step 600s: 19 states over the 3 hours, every sixth at a stored epoch and equal to the
    stored truth mapped (the re-propagation is checked to 1 mm inside; here to 1 mm too)."""
    oem = tmp_path / "fine.oem"
    result = runner.invoke(app, ["export", str(campaign), "--oem", str(oem), "--step", "600s"])
    assert result.exit_code == 0, result.output
    stored = read_campaign(campaign)
    r = stored.result
    frame = _frame(stored)
    message = read_oem(oem)
    for k, segment in enumerate(message.segments):
        assert len(segment.epochs) == 19
        at_stored = segment.states_si[::3]  # 600 s steps, 1800 s stored stride
        expected = frame.to_eme2000(r.truth_states[k], r.t_s)
        assert np.abs(at_stored[:, :3] - expected[:, :3]).max() <= 1e-3
        assert_within_printed(segment.states_si[0], expected[0], _KM)
    bad = runner.invoke(app, ["export", str(campaign), "--oem", str(oem), "--estimate",
                              "--step", "60s"])  # fmt: skip
    assert bad.exit_code == 2 and "--step" in bad.output


def test_bad_export_requests_exit_2_with_a_message(campaign, tmp_path):
    oem = tmp_path / "x.oem"
    cases = [
        (["export", str(campaign), "--run", "7", "--oem", str(oem)], "runs 0 to 1"),
        (["export", str(campaign)], "nothing to write"),
        (["export", str(campaign), "--oem", str(oem), "--time-system", "GPS"], "TDB, UTC"),
        (["export", str(tmp_path / "missing.h5"), "--oem", str(oem)], "missing.h5"),
    ]
    for args, words in cases:
        result = runner.invoke(app, args)
        assert result.exit_code == 2, (args, result.output)
        assert words in result.output, (args, result.output)
        assert "Traceback" not in result.output
    assert not oem.exists()


def test_jacobian_is_exact_for_the_affine_mapping(campaign):
    """f(x1) - f(x2) = J (x1 - x2) at one epoch, for random pairs: the mapping is affine in the
    state (docs/design/frames.md), so its finite-difference Jacobian is exact."""
    stored = read_campaign(campaign)
    frame = _frame(stored)
    rng = np.random.default_rng(3)
    x1 = stored.result.truth_states[:, 3]  # (2, 6)
    dx = rng.normal(size=(2, 6)) * [2e7, 2e7, 2e7, 50.0, 50.0, 50.0]
    t = stored.result.t_s[[3, 3]]
    J = frame.jacobian(x1, t)
    df = frame.to_eme2000(x1 + dx, t) - frame.to_eme2000(x1, t)
    scale = np.abs(frame.to_eme2000(x1, t)).max(axis=0)
    residual = np.abs(df - np.einsum("nij,nj->ni", J, dx))
    assert np.all(residual <= 1e-12 * scale[None, :]), residual / scale  # rounding of f alone


def test_export_without_an_epoch_exits_2_saying_to_add_epoch_utc(campaign, tmp_path):
    """A results file whose states have no calendar epoch (its attributes removed, as the
    writer leaves them without epoch_utc)."""
    copy = tmp_path / "no_epoch.h5"
    shutil.copy(campaign, copy)
    with h5py.File(copy, "r+") as f:
        for name in ("epoch_utc", "epoch_tdb_jd"):
            f["truth/states"].attrs.pop(name, None)
        f["truth/states"].attrs["epoch"] = NO_CALENDAR_EPOCH
    oem = tmp_path / "x.oem"
    result = runner.invoke(app, ["export", str(copy), "--oem", str(oem)])
    assert result.exit_code == 2
    assert "epoch_utc" in result.output and "no_epoch.h5" in result.output
    assert "Traceback" not in result.output
    assert not oem.exists()


def test_propagate_writes_hdf5_and_an_oem_whose_first_state_is_the_initial_state(tmp_path):
    scenario = _short_baseline(tmp_path)
    out, oem = tmp_path / "traj.h5", tmp_path / "traj.oem"
    result = runner.invoke(
        app,
        [
            "propagate",
            str(scenario),
            "--days",
            "0.125",
            "--step",
            "900s",
            "-o",
            str(out),
            "--oem",
            str(oem),
        ],
    )
    assert result.exit_code == 0, result.output
    stored = read_trajectories(out)
    assert stored.frame == Frame.EM_ROTATING.value and stored.epoch_utc.startswith(
        "2024-04-18T21:00"
    )
    np.testing.assert_array_equal(stored.t_s, 900.0 * np.arange(13))
    with h5py.File(out) as f:
        for key in ("time/t_s", "trajectory/states", "trajectory/states_eme2000"):
            assert "units" in f[key].attrs and "frame" in f[key].attrs and "epoch" in f[key].attrs
    message = read_oem(oem)
    system = {"mass_ratio": 0.01215, "length_unit_m": 384747960.0, "time_unit_s": 375235.2}
    frame = StateFrame.of(
        Frame.EM_ROTATING, Epoch.from_utc("2024-04-18T21:00:00"), system, where=""
    )
    for k, segment in enumerate(message.segments):
        first = frame.to_eme2000(stored.states_si[k, :1], np.zeros(1))
        assert_within_printed(segment.states_si[:1], first, _KM)
        assert_within_printed(segment.states_si, stored.states_eme2000_si[k], _KM)
    _ndm(oem)


def test_propagate_an_ephemeris_scenario_each_spacecraft_with_its_own_srp(tmp_path):
    """Issue 12's acceptance: `liaison propagate scenarios/paper/ephemeris.yaml --oem` writes an
    OEM that our reader and ccsds-ndm read back; its states are the GCRF propagation of each
    spacecraft with its own SRP surface (dynamics/fleet.py), rotated by the frame bias."""
    from liaison_cli.dynamics.fleet import propagate_fleet
    from liaison_cli.dynamics.propagate import propagate
    from liaison_cli.frames import icrf_to_eme2000
    from liaison_cli.scenario import load_scenario
    from liaison_cli.scenario.assemble import assemble

    scenario = PAPER / "ephemeris.yaml"
    out, oem = tmp_path / "eph.h5", tmp_path / "eph.oem"
    result = runner.invoke(
        app,
        ["propagate", str(scenario), "--days", "0.25", "--step", "600s", "-o", str(out),
         "--oem", str(oem)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    stored = read_trajectories(out)
    assert stored.frame == Frame.EARTH_CENTRED_INERTIAL.value
    simulation = assemble(load_scenario(scenario))
    initial = np.stack([sc.state_rot_nd for sc in simulation.spacecraft])
    initial_si = simulation.dynamics.units.state_to_si(initial)
    t_s = 600.0 * np.arange(37)
    expected = propagate_fleet(simulation.dynamics, initial_si, t_s).states
    np.testing.assert_allclose(stored.states_si, expected, rtol=0, atol=1e-6)
    # LPF with LUMIO's surface (the row the one-model call took) is another trajectory
    lumio_model = simulation.dynamics.for_spacecraft(0)
    wrong = propagate(lumio_model, initial_si[1:], t_s).states[0]
    assert np.abs(wrong[-1, :3] - expected[1, -1, :3]).max() > 1e-3
    message = read_oem(oem)
    for k, segment in enumerate(message.segments):
        assert segment.ref_frame == "EME2000" and segment.center_name == "EARTH"
        eme = np.stack([icrf_to_eme2000(x) for x in expected[k]])
        assert_within_printed(segment.states_si, eme, _KM)
    _ndm(oem)


def test_propagate_oem_without_an_epoch_exits_2_and_writes_nothing(tmp_path):
    out, oem = tmp_path / "t.h5", tmp_path / "t.oem"
    result = runner.invoke(app, ["propagate", str(MINIMAL), "-o", str(out), "--oem", str(oem)])
    assert result.exit_code == 2
    assert "epoch_utc" in result.output
    assert not out.exists() and not oem.exists()


@pytest.mark.parametrize(
    "name",
    [p.stem for p in sorted(PAPER.glob("*.yaml")) if "base:" not in p.read_text()],
)
def test_every_paper_scenario_carries_the_papers_epoch(name):
    """Paper: 18 April 2024 21:00:00 UTC (the HFMres start); sweeps inherit it via base."""
    from liaison_cli.scenario import load_scenario

    assert load_scenario(PAPER / f"{name}.yaml").epoch.utc_iso() == "2024-04-18T21:00:00.000"


def test_the_builtin_default_and_the_sweeps_bases_carry_the_papers_epoch():
    from liaison_cli.scenario import load_default_scenario, load_scenario

    assert load_default_scenario().epoch.utc_iso() == "2024-04-18T21:00:00.000"
    for path in PAPER.glob("*.yaml"):
        base = re.search(r"^base: (\S+)", path.read_text(), re.MULTILINE)
        if base is not None:  # a sweep inherits its base's epoch
            scenario = load_scenario(PAPER / base.group(1))
            assert scenario.epoch.utc_iso() == "2024-04-18T21:00:00.000", path
