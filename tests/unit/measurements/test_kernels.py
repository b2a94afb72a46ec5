"""The one measurement model (measurements/kernels.py, measurements/observables.py): the
light-time range against independent root-findings of the light-time equation, the kernel
codes derived from the Observable enum, and the package's use of the kernels only."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from liaison_cli.constants import SPEED_OF_LIGHT_M_S
from liaison_cli.dynamics.propagate import propagate
from liaison_cli.errors import InputError
from liaison_cli.measurements import kernels
from liaison_cli.measurements.observables import (
    Observable,
    ObservableSpec,
    distance_m,
    predict,
    predict_between,
)

C = SPEED_OF_LIGHT_M_S
PACKAGE = Path(__file__).resolve().parents[3] / "liaison_cli"


def _inertial(r_rot, v_rot, omega_rad_s, dt_s):
    """Position at ``t + dt_s`` in the inertial frame aligned with the rotating one at ``t``,
    of a point moving in a straight line in inertial space (numpy cross product and scipy
    rotations: written apart from the kernel's component formulas)."""
    omega = np.array([0.0, 0.0, omega_rad_s])
    v_inertial = v_rot + np.cross(omega, r_rot)
    return r_rot + dt_s * v_inertial


def _light_time_by_brentq(x_i, x_t, omega_rad_s):
    """Two-way range (m) from brentq on each leg's light-time equation, straight-line inertial
    motion of both ends (the kernel's model), bracketed by hand."""
    r_i, v_i, r_t, v_t = x_i[:3], x_i[3:], x_t[:3], x_t[3:]

    def downlink(tau):  # transponder at t - tau, initiator at t
        return np.linalg.norm(r_i - _inertial(r_t, v_t, omega_rad_s, -tau)) - C * tau

    tau_d = brentq(downlink, 0.0, 10.0, xtol=1e-18, rtol=1e-15)

    def uplink(tau):  # initiator at t - tau_d - tau, transponder at t - tau_d
        turn = _inertial(r_t, v_t, omega_rad_s, -tau_d)
        sent = _inertial(r_i, v_i, omega_rad_s, -tau_d - tau)
        return np.linalg.norm(turn - sent) - C * tau

    tau_u = brentq(uplink, 0.0, 10.0, xtol=1e-18, rtol=1e-15)
    return 0.5 * C * (tau_d + tau_u)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("omega_rad_s", [0.0, 1.0 / (4.343 * 86400.0)])
def test_light_time_range_matches_brentq_on_the_light_time_equation(seed, omega_rad_s):
    rng = np.random.default_rng(seed)
    x_i = np.concatenate([rng.uniform(-4e8, 4e8, 3), rng.uniform(-2e3, 2e3, 3)])
    x_t = np.concatenate([rng.uniform(-4e8, 4e8, 3), rng.uniform(-2e3, 2e3, 3)])
    got = predict_between(kernels.RANGE_LIGHT_TIME, x_i, x_t, frame_rate_rad_s=omega_rad_s)
    # brentq's tolerance, 1e-15 of tau ~ 1 s, is 3e-7 m of range
    assert float(got.value) == pytest.approx(_light_time_by_brentq(x_i, x_t, omega_rad_s), abs=1e-6)


def _true_two_way_range(system, state_initiator, state_transponder):
    """Two-way range (m) received by the initiator at the states' epoch, the ends moving along
    the CRTBP (solve_ivp one second back, dense output), light straight in the inertial frame
    aligned with the rotating one at reception (scipy rotation), brentq on both legs."""
    units = system.units
    omega = 1.0 / units.time_s
    dense = [
        solve_ivp(
            lambda _t, y: system.derivatives_nd(y),
            (0.0, -1.0 / units.time_s),
            units.state_from_si(x),
            method="DOP853",
            rtol=1e-13,
            atol=1e-15,
            dense_output=True,
        ).sol
        for x in (state_initiator, state_transponder)
    ]

    def position(end, dt_s):
        """Inertial position (m) of an end at ``dt_s`` from reception, axes aligned then."""
        r_rot = dense[end](dt_s / units.time_s)[:3] * units.length_m
        return Rotation.from_rotvec([0.0, 0.0, omega * dt_s]).apply(r_rot)

    r_rx = position(0, 0.0)
    tau_d = brentq(lambda tau: np.linalg.norm(r_rx - position(1, -tau)) - C * tau, 0.0, 0.9)
    r_turn = position(1, -tau_d)
    tau_u = brentq(
        lambda tau: np.linalg.norm(r_turn - position(0, -tau_d - tau)) - C * tau, 0.0, 0.9 - tau_d
    )
    return 0.5 * C * (tau_d + tau_u)


def test_light_time_range_along_the_paper_orbits_matches_the_true_light_time(
    earth_moon, paper_states
):
    """The full light-time equation along the propagated CRTBP truth
    (:func:`_true_two_way_range`) against the kernel's straight-line model: the ends'
    accelerations over the light time are the only difference. LPF's inertial acceleration
    reaches 1 m/s^2 at periselene and its uplink left ``2 rho / c`` < 0.6 s earlier, so its
    position is off by up to ``a tau^2 / 2`` = 0.18 m, half of which (the range is the mean
    of the legs) reaches the range: 0.09 m, measured 0.076 m at the start, periselene
    (docs/design/measurements.md)."""
    units = earth_moon.units
    t_rx = np.arange(0.0, 2 * 86400.0 + 1, 4 * 3600.0)
    states = propagate(earth_moon, units.state_to_si(paper_states), t_rx).states
    lpf, lumio = 1, 0  # the baseline's initiator and transponder
    spec = ObservableSpec(
        initiator=lpf, transponder=lumio, observable=Observable.RANGE, light_time=True
    )
    kernel = predict(spec, states, frame_rate_rad_s=1.0 / units.time_s).value
    truth = [
        _true_two_way_range(earth_moon, states[lpf, k], states[lumio, k]) for k in range(t_rx.size)
    ]
    assert np.abs(kernel - np.array(truth)).max() < 0.1


def test_light_time_correction_at_the_paper_geometry_is_minus_rhodot_rho_over_c(
    earth_moon, paper_states
):
    """To first order in v / c the two-way correction (reception time tag) is ``-rhodot rho /
    c``; the rest is second order, ``rho (|V_i| + |V_t|)^2 / c^2`` (a few mm). Over the
    paper's first two days it reaches hundreds of metres, far above PN ranging's 2.98 m
    (docs/design/measurements.md gives the 14-day numbers)."""
    units = earth_moon.units
    t = np.arange(0.0, 2 * 86400.0 + 1, 600.0)
    states = propagate(earth_moon, units.state_to_si(paper_states), t).states
    rate = 1.0 / units.time_s
    spec = {
        lt: ObservableSpec(initiator=1, transponder=0, observable=Observable.RANGE, light_time=lt)
        for lt in (False, True)
    }
    geometric = predict(spec[False], states).value
    corrected = predict(spec[True], states, frame_rate_rad_s=rate).value
    rho_dot = predict(
        ObservableSpec(initiator=1, transponder=0, observable=Observable.RANGE_RATE), states
    ).value
    omega = np.array([0.0, 0.0, rate])
    speed = np.linalg.norm(states[..., 3:] + np.cross(omega, states[..., :3]), axis=-1)
    second_order = geometric * speed.sum(axis=0) ** 2 / C**2
    first_order = -rho_dot * geometric / C
    assert np.all(np.abs(corrected - first_order - geometric) <= second_order)
    assert np.abs(corrected - geometric).max() > 100 * 2.98


def test_distance_is_the_instantaneous_range():
    x_i = np.array([[1e8, 0.0, 0.0, 1.0, 2.0, 3.0]])
    x_t = np.array([[0.0, 3e7, 4e7, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(distance_m(x_i, x_t), [np.sqrt(1e16 + 9e14 + 16e14)])


def test_kernel_codes_derive_from_the_observable():
    assert Observable.RANGE.code == kernels.RANGE
    assert Observable.RANGE_RATE.code == kernels.RANGE_RATE
    spec = ObservableSpec(initiator=0, transponder=1, observable=Observable.RANGE)
    assert spec.code == kernels.RANGE
    lt = ObservableSpec(initiator=0, transponder=1, observable=Observable.RANGE, light_time=True)
    assert lt.code == kernels.RANGE_LIGHT_TIME
    assert len({kernels.RANGE, kernels.RANGE_RATE, kernels.RANGE_LIGHT_TIME}) == 3
    # the scenario file's spellings are the enum's values
    assert Observable("range_rate") is Observable.RANGE_RATE


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"observable": Observable.RANGE_RATE, "light_time": True}, "light_time"),
        ({"transponder": 0}, "two ends"),
    ],
)
def test_bad_spec_is_refused(fields, message):
    base = {"initiator": 0, "transponder": 1, "observable": Observable.RANGE}
    with pytest.raises(InputError, match=message):
        ObservableSpec(**(base | fields))


def test_mismatched_state_arrays_are_refused():
    with pytest.raises(InputError, match=r"\(\.\.\., 6\)"):
        predict_between(kernels.RANGE, np.zeros((3, 6)), np.zeros((2, 6)))


def test_coincident_ends_give_nan_not_an_exception():
    """numpy's error model in the kernels: the filter flags the run instead of crashing."""
    x = np.array([1e8, 0.0, 0.0, 1.0, 0.0, 0.0])
    pred = predict_between(kernels.RANGE_RATE, x, x)
    assert np.isnan(pred.value) and np.isnan(pred.partials_initiator).all()


def test_the_package_uses_the_kernels_not_the_numpy_oracle():
    """measurements/crosslink.py is the tests' oracle: no package module imports it."""
    pattern = re.compile(
        r"measurements\.crosslink|from liaison_cli\.measurements import .*crosslink"
    )
    users = [
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if p.name != "crosslink.py" and pattern.search(p.read_text())
    ]
    assert users == []
