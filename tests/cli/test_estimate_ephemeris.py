"""CCSDS import on an ephemeris scenario (issues 12 + 13): `liaison run` -> `liaison export
--oem --tdm --initial-estimate` -> `liaison estimate --tdm [--initial-estimate]` gives run 0
back, and an OEM written by `liaison propagate` serves as `trajectory: {oem, object}` truth.
The ephemeris model's states are GCRF; EME2000 differs by the IERS frame bias only.

References: run 0 of the same scenario and seed in memory (a run's draws are its own), at
full precision, checked against the results file's float32 run 0; ERFA's frame bias matrix
(``erfa.bp00``) for the estimate's OEM; the scenario's own propagation for the OEM truth and,
between the OEM's states, the usual a-posteriori estimate of the interpolation error (the
same interpolation two degrees higher). What is still refused (no epoch, an OPM in another
frame) is one located error, exit 2, no output."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import erfa
import h5py
import numpy as np
import pytest
from ccsds_messages import assert_within_printed
from estimate_helpers import campaign_P0, run0_estimates
from typer.testing import CliRunner

from liaison_cli.campaign.inputs import truth_states
from liaison_cli.campaign.monte_carlo import run_campaign
from liaison_cli.ccsds import parse_opm, read_oem
from liaison_cli.cli import app
from liaison_cli.frames import Frame
from liaison_cli.results import read_campaign
from liaison_cli.results.estimate_file import read_estimate
from liaison_cli.scenario import load_scenario
from liaison_cli.scenario.assemble import assemble_campaign
from liaison_cli.scenario.oem_truth import lagrange
from liaison_cli.scenario.tracking_reader import initial_estimate_from_opms

runner = CliRunner()
REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
_KM = 1000.0
#: `liaison propagate`'s default OEM step (s): LPF's perilune needs it (docs/design/ccsds.md).
OEM_STEP_S = 60.0


def _edited(text: str, *changes: tuple[str, str]) -> str:
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new)
    return text


#: The paper's HFMres scenario (DE405, SRP, conical shadow, time-derived ranging), one day,
#: run 0's initial estimate drawn 10x closer to the truth than the paper's (500 m, 1 mm/s):
#: the EKF's covariance depends on where it linearises, and an estimate started from the
#: scenario's a priori (the truth) linearises about another trajectory than run 0, by an
#: amount linear in their a-priori difference. Measured at 24 h: 3.8e-3 relative with the
#: paper's draws (run 0 started 718 m off), 3.8e-4 with these (72 m); the filter's own a
#: priori (1 km, 1 cm/s) is the paper's.
ONE_DAY = _edited(
    (PAPER / "ephemeris.yaml").read_text(),
    ("duration_s: 1209600.0 ", "duration_s: 86400.0 "),
    ("after_day: 6 ", "after_day: 0.5 "),
    (
        "initial_error: {position_m: 500.0, velocity_m_s: 0.001}",
        "initial_error: {position_m: 50.0, velocity_m_s: 0.0001}",
    ),
)


def _ok(result) -> None:
    assert result.exit_code == 0, result.output


def _refused(result, *words: str) -> str:
    """Exit 2, one ``error:`` line naming ``words``, no traceback."""
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in result.output, result.output
    for word in words:
        assert word in result.output, (word, result.output)
    return result.output


@dataclass(frozen=True)
class Exported:
    root: Path
    scenario: Path
    results: Path
    tdm: Path
    opms: tuple[Path, ...]


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Exported:
    """One run of the one-day scenario and its run 0 exported: TDM (TDB), OPMs, truth OEM."""
    root = tmp_path_factory.mktemp("estimate_ephemeris")
    scenario = root / "ephemeris_1d.yaml"
    scenario.write_text(ONE_DAY)
    results = root / "results.h5"
    _ok(runner.invoke(app, ["run", str(scenario), "--runs", "1", "-o", str(results), "--no-plots"]))
    export = [
        "export", str(results), "--run", "0", "--oem", str(root / "truth.oem"),
        "--tdm", str(root / "run0.tdm"), "--initial-estimate", str(root / "start.opm"),
    ]  # fmt: skip
    _ok(runner.invoke(app, export))
    opms = (root / "start_LUMIO.opm", root / "start_LPF.opm")
    assert all(p.is_file() for p in opms)
    return Exported(root, scenario, results, root / "run0.tdm", opms)


@pytest.fixture(scope="module")
def reference(exported):
    """``(setup, campaign)``: run 0 at full precision (the results file keeps 16 bits of the
    errors), the file's run 0: its stored errors to their rounding at the stored epochs."""
    stored = read_campaign(exported.results)
    setup = assemble_campaign(load_scenario(exported.scenario))[0]
    assert setup.truth_dynamics.frame is Frame.EARTH_CENTRED_INERTIAL
    campaign = run_campaign(setup, n_runs=1, seed=stored.result.seed)
    at = np.searchsorted(campaign.t_s, stored.result.t_s)
    np.testing.assert_array_equal(campaign.t_s[at], stored.result.t_s)
    np.testing.assert_allclose(
        np.asarray(stored.result.errors[0], dtype=float), campaign.errors[0][at], rtol=2.0**-15
    )
    return setup, campaign


def _estimate(exported, out: Path, *extra: str):
    args = ["estimate", str(exported.scenario), "--tdm", str(exported.tdm), "-o", str(out)]
    _ok(runner.invoke(app, [*args, *extra, "--json"]))
    return read_estimate(out)


def test_estimate_of_the_exported_tdm_gives_run0s_covariance(exported, reference, tmp_path):
    """From the scenario's a priori (its initial states, not run 0's drawn estimate): the
    final 1-sigma of every state is run 0's to 1e-3 (the EKF linearises about another
    estimate), on run 0's grid; the file says the states are GCRF."""
    _, campaign = reference
    out = tmp_path / "estimate.h5"
    stored = _estimate(exported, out)
    np.testing.assert_allclose(stored.arrays["t_s"], campaign.t_s, rtol=0, atol=1e-6)
    rel = np.abs(stored.arrays["sigmas"][-1] / campaign.sigmas[0, -1] - 1.0)
    assert rel.max() < 1e-3, rel.max()
    with h5py.File(out) as f:
        assert f["estimate/states"].attrs["frame"] == Frame.EARTH_CENTRED_INERTIAL.value


def test_estimate_from_the_exported_opms_gives_run0_and_its_oem(exported, reference, tmp_path):
    """From run 0's initial estimate as exported (OPMs in EME2000, the frame bias applied
    and undone): the a priori is run 0's to 1e-9 of its sigma, the whole history run 0's to
    1e-6 of its sigma, the sigmas to 1e-6; the estimate's OEM is those states rotated by
    ERFA's frame bias, to the printed digits."""
    setup, campaign = reference
    run0 = run0_estimates(campaign)
    opms = [(parse_opm(p.read_text()), str(p)) for p in exported.opms]
    x0, P0 = initial_estimate_from_opms(setup, opms)
    sd = np.sqrt(np.diag(P0))
    np.testing.assert_allclose(sd, np.sqrt(np.diag(campaign_P0(setup))), rtol=1e-9)
    assert np.max(np.abs(x0 - run0[0, : x0.size]) / sd) < 1e-9

    oem = tmp_path / "estimate.oem"
    extra = ["--oem", str(oem)]
    for path in exported.opms:
        extra += ["--initial-estimate", str(path)]
    stored = _estimate(exported, tmp_path / "estimate.h5", *extra)
    off = np.abs(stored.arrays["states"] - run0) / campaign.sigmas[0]
    assert off.max() < 1e-6, off.max()
    np.testing.assert_allclose(stored.arrays["sigmas"], campaign.sigmas[0], rtol=1e-6)
    np.testing.assert_allclose(
        stored.arrays["prefit_residuals"], campaign.residuals[0], rtol=0,
        atol=1e-6 * float(np.nanmin(stored.arrays["measurement_sigma"])),
    )  # fmt: skip

    bias = erfa.bp00(2451545.0, 0.0)[0]  # r_EME2000 = B r_GCRF
    message = read_oem(oem)
    assert [s.object_name for s in message.segments] == list(setup.spacecraft)
    for k, segment in enumerate(message.segments):
        assert (segment.ref_frame, segment.center_name) == ("EME2000", "EARTH")
        gcrf = stored.arrays["states"][:, 6 * k : 6 * k + 6]
        expected = np.concatenate([gcrf[:, :3] @ bias.T, gcrf[:, 3:] @ bias.T], axis=1)
        assert_within_printed(segment.states_si, expected, _KM)
        assert any("frame bias" in c for c in segment.comments), segment.comments


def _from_oem(text: str, oem: str) -> str:
    """``text`` with each spacecraft's ``initial_state`` block replaced by its trajectory in
    ``oem`` (the spacecraft's other keys, its SRP surface, kept)."""
    names = iter(re.findall(r"^  - name: (\S+)$", text.split("\nlinks:")[0], flags=re.M))
    out = re.sub(
        r"^    initial_state:\n(?:      .*\n)+",
        lambda _: f"    trajectory: {{oem: {oem}, object: {next(names)}}}\n",
        text,
        flags=re.M,
    )
    assert "initial_state" not in out.split("\nlinks:")[0] and out.count("trajectory: {") == 2
    return out


def test_a_propagated_oem_is_the_propagation_as_truth(exported, reference, tmp_path):
    """`liaison propagate` of the ephemeris scenario (EME2000 OEM, 60 s; `liaison export
    --step 60s` of its run writes the same states), then the same scenario with both
    spacecraft's truth from that OEM: the initial states and the truth at the OEM's epochs
    are the propagation's (printed digits, 1 ns epochs, the frame bias there and back);
    between them the truth is within 1.5x the interpolation's usual error estimate
    (Lagrange 9 minus Lagrange 7, what the OEM says)."""
    propagated, _ = reference
    oem = tmp_path / "propagated.oem"
    run = ["propagate", str(exported.scenario), "--oem", str(oem), "-o", str(tmp_path / "t.h5")]
    _ok(runner.invoke(app, run))
    segments = read_oem(oem).segments
    assert [(s.interpolation, s.interpolation_degree) for s in segments] == [("LAGRANGE", 7)] * 2
    # `liaison export --step 60s` propagates the results file's truth again, each spacecraft
    # with its own SRP surface, as `liaison propagate` does: the same states
    again = tmp_path / "export_step.oem"
    _ok(runner.invoke(app, ["export", str(exported.results), "--oem", str(again), "--step", "60s"]))
    for ours, theirs in zip(read_oem(again).segments, segments, strict=True):
        np.testing.assert_array_equal(ours.epochs.seconds_since(theirs.epochs[0]),
                                      theirs.epochs.seconds_since(theirs.epochs[0]))  # fmt: skip
        np.testing.assert_allclose(ours.states_si, theirs.states_si, rtol=0, atol=1e-6)
    path = tmp_path / "from_oem.yaml"
    path.write_text(_from_oem(ONE_DAY, oem.name))
    setup = assemble_campaign(load_scenario(path))[0]
    assert setup.truth_dynamics.frame is Frame.EARTH_CENTRED_INERTIAL
    np.testing.assert_allclose(
        setup.initial_states_si, propagated.initial_states_si, rtol=0, atol=1e-5
    )
    t = np.arange(0.0, setup.duration_s + 1.0, OEM_STEP_S / 4.0)
    ours = truth_states(setup, t)
    ref = truth_states(propagated, t)
    dr = np.linalg.norm(ours[..., :3] - ref[..., :3], axis=-1)
    dv = np.linalg.norm(ours[..., 3:] - ref[..., 3:], axis=-1)
    on_node = np.isclose(np.mod(t, OEM_STEP_S), 0.0)
    assert dr[:, on_node].max() < 1e-5 and dv[:, on_node].max() < 1e-9, (
        dr[:, on_node].max(axis=1),
        dv[:, on_node].max(axis=1),
    )
    for s, trajectory in enumerate(setup.truth_trajectories):
        assert (trajectory.method, trajectory.degree) == ("LAGRANGE", 7)
        low = lagrange(trajectory.t_s, trajectory.states_m, t, 7)
        high = lagrange(trajectory.t_s, trajectory.states_m, t, 9)
        est_r = np.linalg.norm(low[:, :3] - high[:, :3], axis=-1).max()
        est_v = np.linalg.norm(low[:, 3:] - high[:, 3:], axis=-1).max()
        assert dr[s].max() <= 1.5 * est_r + 1e-5, (s, dr[s].max(), est_r)
        assert dv[s].max() <= 1.5 * est_v + 1e-9, (s, dv[s].max(), est_v)


def _without_epoch(text: str) -> str:
    return re.sub(r"^epoch_utc:.*\n", "", text, flags=re.M)


def test_a_crtbp_scenario_without_epoch_is_still_refused(exported, tmp_path):
    """A CRTBP scenario without a calendar epoch has no orientation in space: `liaison
    estimate` on a TDM, and an OEM as its truth, are each one located error, exit 2, no
    output file."""
    baseline = _without_epoch((PAPER / "baseline.yaml").read_text())
    assert "epoch_utc" not in baseline
    scenario = tmp_path / "no_epoch.yaml"
    scenario.write_text(baseline)
    out = tmp_path / "estimate.h5"
    args = ["estimate", str(scenario), "--tdm", str(exported.tdm), "-o", str(out)]
    _refused(runner.invoke(app, args), "no_epoch.yaml", "epoch_utc")
    assert not out.exists()

    (tmp_path / "truth.oem").write_text((exported.root / "truth.oem").read_text())
    scenario = tmp_path / "oem_no_epoch.yaml"
    scenario.write_text(_from_oem(baseline, "truth.oem"))
    out = tmp_path / "results.h5"
    args = ["run", str(scenario), "-o", str(out), "--no-plots"]
    _refused(runner.invoke(app, args), "oem_no_epoch.yaml", "trajectory.oem", "epoch_utc")
    assert not out.exists()


def test_an_opm_in_another_frame_is_still_refused(exported, tmp_path):
    """An OPM in GCRF (not EME2000) for the ephemeris scenario: one located CCSDS error
    naming the file and REF_FRAME, exit 2, no output file."""
    opm = tmp_path / "gcrf.opm"
    opm.write_text(
        _edited(exported.opms[0].read_text(), ("REF_FRAME = EME2000", "REF_FRAME = GCRF"))
    )
    out = tmp_path / "estimate.h5"
    args = ["estimate", str(exported.scenario), "--tdm", str(exported.tdm), "-o", str(out),
            "--initial-estimate", str(opm)]  # fmt: skip
    _refused(runner.invoke(app, args), "gcrf.opm", "REF_FRAME", "GCRF")
    assert not out.exists()
