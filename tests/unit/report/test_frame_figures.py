"""Figures of an ephemeris result (issue 12 item 7): its states are GCRF (Earth-centred
inertial), so its trajectories are drawn in GCRF and again in the instantaneous Earth-Moon
rotating frame of the ephemeris' Moon, and every figure of states names its frame.

One short campaign (scenarios/paper/ephemeris.yaml over 1 day, 2 runs) through `liaison run`
and `liaison report`; the rotating-frame lines are checked against the stored GCRF states
mapped independently (the DE405 Moon from dynamics.ephemeris, frames.geocentric_to_synodic)
and against a reference that needs no frame mapping at all (distances to the Moon)."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from matplotlib.image import imread
from typer.testing import CliRunner

from liaison_cli import frames
from liaison_cli.cli import app
from liaison_cli.dynamics.ephemeris import EphemerisSystem
from liaison_cli.frames import Frame
from liaison_cli.report import figures
from liaison_cli.report.earth_moon_view import EarthMoonFrame
from liaison_cli.report.markdown import write_report
from liaison_cli.results import read_campaign

PAPER = Path(__file__).resolve().parents[3] / "scenarios" / "paper"
runner = CliRunner()
PAIRS = ((0, 1), (0, 2), (1, 2))


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """`liaison run` of the paper's ephemeris scenario over 1 day with 2 runs, figures on."""
    tmp = tmp_path_factory.mktemp("ephemeris_report")
    text = (PAPER / "ephemeris.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", "duration_s: 86400.0")
    text = text.replace("runs: 100 ", "runs: 2 ").replace("after_day: 6 ", "after_day: 0.5 ")
    (tmp / "e.yaml").write_text(text)
    result = runner.invoke(app, ["run", str(tmp / "e.yaml"), "-o", str(tmp / "e.h5")])
    assert result.exit_code == 0, result.output
    return tmp


@pytest.fixture(scope="module")
def stored(run_dir):
    return read_campaign(run_dir / "e.h5")


@pytest.fixture(scope="module")
def independent_moon(stored):
    """``(T, 6)`` the DE405 Moon at the stored epochs and the model's mass ratio, straight from
    the ephemeris model (not through report/ nor campaign/)."""
    t = stored.result.t_s
    system = EphemerisSystem.create(
        "de405", epoch_tdb_jd=stored.state_reference.epoch_tdb_jd, span_s=(t[0], t[-1])
    )
    return system.body_states_m(t)[:, 0], system.mass_ratio, system.units.length_m


def png_size(path: Path) -> tuple[int, int]:
    height, width = imread(path).shape[:2]
    return width, height


def test_run_and_report_draw_the_trajectories_in_both_frames(run_dir, tmp_path):
    plots = run_dir / "e_plots"
    assert sorted(p.name for p in plots.glob("*.png")) == [
        "rms_error_sigma.png",
        "trajectories.png",
        "trajectories_rotating.png",
    ]
    result = runner.invoke(app, ["report", str(run_dir / "e.h5"), "-o", str(tmp_path / "r")])
    assert result.exit_code == 0, result.output
    out = tmp_path / "r"
    names = sorted(p.name for p in out.glob("*.png"))
    assert names == [
        "consistency.png",
        "estimation_error_LPF.png",
        "estimation_error_LUMIO.png",
        "filter_efficiency.png",
        "rms_error_sigma.png",
        "trajectories.png",
        "trajectories_rotating.png",
    ]
    assert all(png_size(out / name) == (1320, 720) for name in names)
    text = (out / "report.md").read_text()
    assert "### Trajectories in GCRF" in text and "](trajectories.png)" in text
    assert "### Trajectories in the Earth-Moon rotating frame" in text
    assert "](trajectories_rotating.png)" in text
    assert "components in the GCRF (Earth-centred inertial, ICRF axes)" in text
    assert "rotating frame" not in text.split("### Trajectories in the Earth-Moon")[0]


def test_every_figure_of_states_names_gcrf(stored, independent_moon):
    result, frame = stored.result, stored.state_reference.frame
    assert frame is Frame.EARTH_CENTRED_INERTIAL
    fig = figures.plot_trajectories(result, frame=frame, moon_states_m=independent_moon[0])
    assert [ax.get_xlabel() for ax in fig.axes] == [
        "GCRF x [1000 km]",
        "GCRF x [1000 km]",
        "GCRF y [1000 km]",
    ]
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "GCRF y [1000 km]",
        "GCRF z [1000 km]",
        "GCRF z [1000 km]",
    ]
    assert "GCRF (Earth-centred inertial" in fig.get_suptitle()
    assert "rotating" not in fig.get_suptitle()
    error = figures.plot_estimation_error(result, "LUMIO", frame=frame)
    assert [ax.get_ylabel() for ax in error.axes] == [
        "GCRF x [m]",
        "GCRF x [mm/s]",
        "GCRF y [m]",
        "GCRF y [mm/s]",
        "GCRF z [m]",
        "GCRF z [mm/s]",
    ]
    assert "components: GCRF" in error.get_suptitle()
    assert "rotating" not in error.get_suptitle()
    rms = figures.plot_rms_error_and_sigma(result, frame=frame)
    assert "components: GCRF" in rms.get_suptitle()


def test_the_gcrf_figure_draws_the_stored_states_and_the_moons_track(stored, independent_moon):
    result = stored.result
    moon = independent_moon[0]
    fig = figures.plot_trajectories(result, frame=stored.state_reference.frame, moon_states_m=moon)
    for ax, (a, b) in zip(fig.axes, PAIRS, strict=True):
        lines = ax.get_lines()
        for s in range(len(result.spacecraft)):  # a line and its initial dot per spacecraft
            x, y = lines[2 * s].get_data()
            assert np.allclose(x, result.truth_states[s, :, a] * 1e-6, rtol=0, atol=1e-12)
            assert np.allclose(y, result.truth_states[s, :, b] * 1e-6, rtol=0, atol=1e-12)
        track = lines[2 * len(result.spacecraft)]  # the Moon's track, in the ephemeris' axes
        assert np.allclose(track.get_xdata(), moon[:, a] * 1e-6, rtol=0, atol=1e-9)
        assert np.allclose(track.get_ydata(), moon[:, b] * 1e-6, rtol=0, atol=1e-9)


def test_the_rotating_figure_is_the_mapping_of_the_stored_gcrf_states(stored, independent_moon):
    result = stored.result
    moon, mu, length_m = independent_moon
    earth_moon = EarthMoonFrame.from_resolved(stored.resolved_parameters, result.t_s)
    fig = figures.plot_trajectories_rotating(result, earth_moon)
    # reference 1: the stored states mapped here, with the model's own Moon and mass ratio
    # (positions: rho = C^T r / d - mu, whatever the time unit and the plane-turn term)
    expected = frames.geocentric_to_synodic(result.truth_states, moon, mu)[..., :3] * length_m
    # reference 2, no frame mapping: each spacecraft's distance to the Moon in the figure, in
    # Earth-Moon distances x l*, is its GCRF distance to the Moon times l* / d(t)
    d = np.linalg.norm(moon[:, :3], axis=-1)
    to_moon = np.linalg.norm(result.truth_states[..., :3] - moon[:, :3], axis=-1) * length_m / d
    for ax, (a, b) in zip(fig.axes, PAIRS, strict=True):
        lines = ax.get_lines()
        moon_dot = lines[2 * len(result.spacecraft)]
        assert np.allclose(moon_dot.get_xdata(), [[(1 - mu) * length_m * 1e-6, 0, 0][a]])
        assert np.allclose(moon_dot.get_ydata(), [[(1 - mu) * length_m * 1e-6, 0, 0][b]])
        for s in range(len(result.spacecraft)):
            x, y = lines[2 * s].get_data()
            assert np.allclose(x, expected[s, :, a] * 1e-6, rtol=0, atol=1e-9)  # 1 mm
            assert np.allclose(y, expected[s, :, b] * 1e-6, rtol=0, atol=1e-9)
        assert ax.get_xlabel().startswith("rotating ")
    rotating = earth_moon.rotating_states_m(result.truth_states)[..., :3]
    drawn = np.linalg.norm(rotating - earth_moon.moon_rotating_m, axis=-1)
    assert np.allclose(drawn, to_moon, rtol=1e-12, atol=1e-6)
    assert "Earth-Moon rotating frame (instantaneous, DE405 Moon" in fig.get_suptitle()
    # LUMIO is on its quasi-halo beyond the Moon (EML2 side), LPF within 10,000 km of the Moon
    lumio, lpf = result.spacecraft.index("LUMIO"), result.spacecraft.index("LPF")
    assert np.all(rotating[lumio, :, 0] > earth_moon.moon_rotating_m[0])
    assert np.all(np.linalg.norm(rotating[lpf] - earth_moon.moon_rotating_m, axis=-1) < 1e7)


def test_the_rotating_view_round_trips_to_the_stored_states(stored):
    result = stored.result
    earth_moon = EarthMoonFrame.from_resolved(stored.resolved_parameters, result.t_s)
    back = earth_moon.inertial_states_m(earth_moon.rotating_states_m(result.truth_states))
    assert np.allclose(back[..., :3], result.truth_states[..., :3], rtol=0, atol=1e-6)  # m
    assert np.allclose(back[..., 3:], result.truth_states[..., 3:], rtol=0, atol=1e-9)  # m/s


def test_an_ephemeris_that_cannot_be_loaded_skips_the_rotating_figure(run_dir, tmp_path):
    """The GCRF figure needs only the file; the rotating one needs the ephemeris: a kernel
    that is not at hand is said, not a traceback."""
    copy = tmp_path / "moved.h5"
    copy.write_bytes((run_dir / "e.h5").read_bytes())
    with h5py.File(copy, "r+") as f:
        resolved = json.loads(f["scenario/resolved"][()])
        resolved["system"]["ephemeris"] = "elsewhere.bsp"
        del f["scenario/resolved"]
        f["scenario/resolved"] = json.dumps(resolved)
    report = write_report(copy, tmp_path / "out")
    names = [p.name for p in report.figures]
    assert "trajectories.png" in names and "trajectories_rotating.png" not in names
    (skipped,) = [reason for name, reason in report.skipped if "rotating frame" in name]
    assert "elsewhere.bsp" in skipped
