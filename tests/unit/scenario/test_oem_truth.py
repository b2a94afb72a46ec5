"""OEM trajectories as truth (issue 13 item 5): `trajectory: {oem: FILE, object: NAME}`.

Oracles: scipy's BarycentricInterpolator (Lagrange) and KroghInterpolator (Hermite, repeated
nodes) on the same nodes for the interpolation; the propagated truth (dynamics.propagate)
for a CRTBP trajectory written to an OEM by the library's writer and read back as truth; the
campaign on the propagated truth for the campaign on the OEM."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from ccsds_messages import header
from scipy.interpolate import BarycentricInterpolator, KroghInterpolator

from liaison_cli.campaign.inputs import truth_states
from liaison_cli.campaign.monte_carlo import run_campaign
from liaison_cli.ccsds import Epochs, write_oem
from liaison_cli.ccsds.export import oem_from_states
from liaison_cli.dynamics.ephemeris import crtbp_to_eme2000
from liaison_cli.dynamics.propagate import propagate
from liaison_cli.errors import ScenarioError
from liaison_cli.scenario import load_scenario, load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign
from liaison_cli.scenario.oem_truth import _windows, hermite, lagrange

BASELINE = Path(__file__).parents[3] / "scenarios" / "paper" / "baseline.yaml"
SHORT = (
    BASELINE.read_text()
    .replace("duration_s: 1209600.0", "duration_s: 21600.0")
    .replace("after_day: 6", "after_day: 0.1")
)
#: OEM spacing: five times the 60 s measurement grid, so that most grid epochs fall between
#: OEM states and the interpolation is exercised.
OEM_STEP_S = 300.0


def test_lagrange_is_scipys_polynomial_on_the_same_nodes():
    rng = np.random.default_rng(1)
    nodes = np.cumsum(rng.uniform(50.0, 70.0, 40))
    values = np.stack([np.sin(nodes / 400.0), np.cos(nodes / 250.0) * 1e6], axis=1)
    t = rng.uniform(nodes[0], nodes[-1], 200)
    got = lagrange(nodes, values, t, 7)
    idx = _windows(nodes, t, 8)
    for q in range(t.size):
        want = BarycentricInterpolator(nodes[idx[q]], values[idx[q]])(t[q])
        np.testing.assert_allclose(got[q], want, rtol=1e-10, atol=1e-6 * np.abs(values).max())


def test_hermite_is_scipys_krogh_with_repeated_nodes():
    rng = np.random.default_rng(2)
    nodes = np.cumsum(rng.uniform(50.0, 70.0, 30))
    w = np.array([1 / 300.0, 1 / 500.0, 1 / 700.0])
    pos = 1e6 * np.sin(nodes[:, None] * w)
    vel = 1e6 * w * np.cos(nodes[:, None] * w)
    states = np.concatenate([pos, vel], axis=1)
    t = rng.uniform(nodes[0], nodes[-1], 100)
    got = hermite(nodes, states, t, 7)
    idx = _windows(nodes, t, 4)
    for q in range(t.size):
        xs = np.repeat(nodes[idx[q]], 2)
        ys = np.empty((8, 3))
        ys[0::2], ys[1::2] = pos[idx[q]], vel[idx[q]]
        krogh = KroghInterpolator(xs, ys)
        np.testing.assert_allclose(got[q, :3], krogh(t[q]), rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(got[q, 3:], krogh.derivative(t[q]), rtol=1e-9, atol=1e-9)


def _oem_scenario(tmp_path: Path, interpolation: tuple[str, int]) -> tuple[Path, object]:
    """The short baseline's propagated truth written as an OEM (EME2000, TDB, every
    OEM_STEP_S) and a scenario taking both spacecraft's truth from it."""
    setup = assemble_campaign(load_scenario_text(SHORT))[0]
    system = setup.truth_dynamics
    t = np.arange(0.0, setup.duration_s + OEM_STEP_S, OEM_STEP_S)
    truth = propagate(system, setup.initial_states_si, t).states  # (2, T, 6) rotating SI
    scale = np.array(
        [system.units.length_m] * 3 + [system.units.length_m / system.units.time_s] * 3
    )
    kw = {
        "epoch_tdb_jd": setup.epoch.tdb_jd,
        "mass_ratio": system.mass_ratio,
        "time_unit_s": system.units.time_s,
    }
    inertial = np.stack([crtbp_to_eme2000(truth[s] / scale, t, **kw) for s in range(2)])
    oem = oem_from_states(
        header=header(),
        epoch=Epochs.parse_one(setup.epoch.tdb_iso(decimals=9), "TDB"),
        t_s=t,
        names=setup.spacecraft,
        states_si=inertial,
        center_name="EARTH",
        ref_frame="EME2000",
        interpolation=interpolation,
        decimals=9,
    )
    (tmp_path / "truth.oem").write_text(write_oem(oem))
    block = "spacecraft:\n" + "".join(
        f"  - name: {name}\n    trajectory: {{oem: truth.oem, object: {name}}}\n"
        for name in setup.spacecraft
    )
    text = re.sub(r"spacecraft:\n.*?\n(?=links:)", block + "\n", SHORT, flags=re.S)
    assert "trajectory:" in text and "initial_state" not in text
    path = tmp_path / "from_oem.yaml"
    path.write_text(text)
    return path, setup


@pytest.mark.parametrize("interpolation", [("LAGRANGE", 7), ("HERMITE", 7)])
def test_oem_truth_reproduces_the_propagated_truth(tmp_path, interpolation):
    path, propagated = _oem_scenario(tmp_path, interpolation)
    setup = assemble_campaign(load_scenario(path))[0]
    # the initial state: the OEM's first state mapped back (to the printed 16 digits and
    # the two frame maps' rounding: ~1e-7 m at lunar distance)
    np.testing.assert_allclose(setup.initial_states_si, propagated.initial_states_si, rtol=0,
                               atol=1e-5)  # fmt: skip
    t = np.arange(0.0, setup.duration_s + 1.0, 60.0)
    ours = truth_states(setup, t)
    ref = propagate(propagated.truth_dynamics, propagated.initial_states_si, t).states
    dr = np.linalg.norm(ours[..., :3] - ref[..., :3], axis=-1)
    dv = np.linalg.norm(ours[..., 3:] - ref[..., 3:], axis=-1)
    # at the OEM's own epochs: exact but for the printed digits and the maps
    on_node = np.isclose(np.mod(t, OEM_STEP_S), 0.0)
    assert dr[:, on_node].max() < 1e-5 and dv[:, on_node].max() < 1e-9
    # between them: the interpolation's error, degree 7 on 300 s steps, against its usual
    # a-posteriori estimate, the difference from the same interpolation two degrees higher
    # (measured: LPF near periapsis 21.5 m Lagrange / 0.082 m Hermite, estimates 22.6 m and
    # 0.095 m; LUMIO below 1e-6 m), plus the printed digits' and frame maps' floor
    method, degree = interpolation
    f = lagrange if method == "LAGRANGE" else hermite
    for s, trajectory in enumerate(setup.truth_trajectories):
        low = f(trajectory.t_s, trajectory.states_m, t, degree)
        high = f(trajectory.t_s, trajectory.states_m, t, degree + 2)
        est_r = np.linalg.norm(low[:, :3] - high[:, :3], axis=-1).max()
        est_v = np.linalg.norm(low[:, 3:] - high[:, 3:], axis=-1).max()
        assert dr[s].max() <= 1.5 * est_r + 1e-5, (s, dr[s].max(), est_r)
        assert dv[s].max() <= 1.5 * est_v + 1e-8, (s, dv[s].max(), est_v)


def test_a_campaign_on_the_oem_truth_is_the_propagated_one(tmp_path):
    path, propagated = _oem_scenario(tmp_path, ("HERMITE", 7))
    setup = assemble_campaign(load_scenario(path))[0]
    a = run_campaign(setup, n_runs=4, seed=5)
    b = run_campaign(propagated, n_runs=4, seed=5)
    # the truth differs by the interpolation error (measured 0.074 m, LPF, Hermite 7 on 300 s
    # steps); the filter then sees measurements that differ by as much, and its errors move
    # by about that (measured 0.087 m): not more than 3x
    d_truth = np.abs(a.truth_states - b.truth_states)[..., :3].max()
    d_r = np.nanmax(np.abs(a.errors[..., :3] - b.errors[..., :3]))
    assert d_r < 3 * d_truth, (d_r, d_truth)
    # so the statistics differ by at most that: |RMS(x) - RMS(y)| <= RMS(x - y) <= sqrt(3)
    # times the largest component difference (triangle inequality; measured: 2e-6 relative)
    for s, name in enumerate(setup.spacecraft):
        ra, rb = a.summary.spacecraft[name], b.summary.spacecraft[name]
        d_rs = np.nanmax(
            np.abs(a.errors[..., 6 * s : 6 * s + 3] - b.errors[..., 6 * s : 6 * s + 3])
        )
        d_vs = np.nanmax(
            np.abs(a.errors[..., 6 * s + 3 : 6 * s + 6] - b.errors[..., 6 * s + 3 : 6 * s + 6])
        )
        assert abs(ra.position_rms_m - rb.position_rms_m) <= np.sqrt(3) * d_rs
        assert abs(ra.velocity_rms_m_s - rb.velocity_rms_m_s) <= np.sqrt(3) * d_vs


def test_oem_truth_errors_are_located(tmp_path):
    path, _ = _oem_scenario(tmp_path, ("LAGRANGE", 7))
    text = path.read_text()
    cases = {
        "unknown object": (text.replace("object: LPF", "object: CAPSTONE"), "trajectory.object"),
        "missing file": (text.replace("oem: truth.oem, object: LPF", "oem: none.oem, object: LPF"),
                         "trajectory.oem"),
        "span not covered": (text.replace("duration_s: 21600.0", "duration_s: 43200.0"),
                             "trajectory.oem"),
    }  # fmt: skip
    for kind, (damaged, key) in cases.items():
        bad = tmp_path / "bad.yaml"
        bad.write_text(damaged)
        with pytest.raises(ScenarioError) as info:
            assemble_campaign(load_scenario(bad))
        message = str(info.value)
        assert key in message and "bad.yaml" in message, (kind, message)
    # a hole in LPF's states: 20 state lines gone mid-segment (a 21-step jump)
    lines = (tmp_path / "truth.oem").read_text().splitlines(keepends=True)
    lpf = next(i for i, line in enumerate(lines) if line.startswith("OBJECT_NAME = LPF"))
    first = next(i for i in range(lpf, len(lines)) if lines[i].startswith("META_STOP")) + 1
    while not lines[first][:1].isdigit():  # COMMENT lines before the states
        first += 1
    cut = first + 30
    original = "".join(lines)
    (tmp_path / "truth.oem").write_text("".join(lines[:cut] + lines[cut + 20 :]))
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario(path))
    message = str(info.value)
    assert "trajectory.oem" in message and "without a gap" in message, message
    assert f"line {cut + 1} of" in message and "truth.oem" in message, message
    (tmp_path / "truth.oem").write_text(original)
    frame = (tmp_path / "truth.oem").read_text().replace("REF_FRAME = EME2000", "REF_FRAME = ICRF")
    (tmp_path / "truth.oem").write_text(frame)
    with pytest.raises(ScenarioError) as info:
        assemble_campaign(load_scenario(path))
    assert "trajectory.oem" in str(info.value) and "ICRF" in str(info.value)


def test_a_gap_is_a_sudden_step_not_a_gradual_one():
    """first_gap: a variable-step ephemeris (each step 1.5 times the last, as an adaptive
    integrator's output around an apolune) has none; a hole in a regular grid is found at the
    step before the first state after it, at either end too."""
    from liaison_cli.scenario.oem_truth import first_gap

    assert first_gap(np.cumsum(np.concatenate([[0.0], 60.0 * 1.5 ** np.arange(12)]))) is None
    t = 60.0 * np.arange(100.0)
    assert first_gap(t) is None
    holed = np.delete(t, np.arange(40, 55))  # 15 states gone: a 16-step jump
    assert first_gap(holed) == 39
    assert first_gap(np.append(t, t[-1] + 6000.0)) == 99
    assert first_gap(np.concatenate([[-6000.0], t])) == 0
