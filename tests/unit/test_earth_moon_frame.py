"""The instantaneous Earth-Moon frame of a real Moon (frames.synodic_to_geocentric and its
inverse) and the IERS frame bias ICRF -> EME2000, on the DE405 Moon of the paper's epoch."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from liaison_cli import constants, frames
from liaison_cli.dynamics.ephemeris import EphemerisSystem
from tests.ephemeris_reference import paper_epoch_tdb

FOURTEEN_DAYS_S = 14 * 86400.0

MU = 0.01215  # the paper's CRTBP mass ratio
T_UNIT_S = constants.EARTH_MOON_TIME_UNIT_S
MAS = np.pi / 180.0 / 3600.0 / 1000.0


@pytest.fixture(scope="module")
def moon():
    system = EphemerisSystem.create(
        "de405", epoch_tdb_jd=paper_epoch_tdb(), span_s=(0.0, FOURTEEN_DAYS_S)
    )
    return system


finite = st.floats(-1.5, 1.5, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    state=st.lists(finite, min_size=6, max_size=6),
    t_s=st.floats(0.0, FOURTEEN_DAYS_S),
    fixed_unit=st.booleans(),
)
def test_synodic_geocentric_round_trip(moon, state, t_s, fixed_unit):
    """geocentric_to_synodic inverts synodic_to_geocentric, in both time conventions."""
    s = np.array(state)
    unit = T_UNIT_S if fixed_unit else None
    m = moon.body_states_m(np.array([t_s]))[0, 0]
    a = moon.moon_acceleration_m_s2(np.array([t_s]))[0] if fixed_unit else None
    geo = frames.synodic_to_geocentric(s, m, MU, unit, a)
    back = frames.geocentric_to_synodic(geo, m, MU, unit, a)
    np.testing.assert_allclose(back, s, atol=1e-12)


def test_primaries_map_to_earth_and_moon(moon):
    """The Earth (-mu, at rest) maps to the origin at rest; the Moon (1 - mu, at rest) to the
    ephemeris' Moon state, position and velocity (a point fixed in the frame moves with it)."""
    m = moon.body_states_m(np.linspace(0.0, FOURTEEN_DAYS_S, 7))[:, 0]
    earth = np.tile([-MU, 0, 0, 0, 0, 0.0], (7, 1))
    np.testing.assert_allclose(frames.synodic_to_geocentric(earth, m, MU), 0.0, atol=1e-6)
    at_moon = frames.synodic_to_geocentric(earth + [1.0, 0, 0, 0, 0, 0], m, MU, T_UNIT_S)
    np.testing.assert_allclose(at_moon[:, :3], m[:, :3], rtol=0, atol=1e-6)
    np.testing.assert_allclose(at_moon[:, 3:], m[:, 3:], rtol=0, atol=1e-9)


def test_velocity_is_the_derivative_of_position_with_the_fixed_time_unit(moon):
    """With the CRTBP's time unit, an exported trajectory is self-consistent: a rotating
    trajectory rho(t) = rho0 + rho' t/T mapped sample by sample has velocities equal to the
    central difference of its positions: to 1e-8 relative (the difference's own truncation,
    (30 s x 2.7e-6 rad/s)^2 / 6 ~ 1e-9) with the plane's turn, while leaving the turn out is
    an error of ~1e-4 relative (0.08 m/s on this LUMIO-like state) that the test must see."""
    rho0 = np.array([1.15, 0.02, -0.15, 0.01, -0.2, 0.03])
    t = 3.0 * 86400.0
    h = 30.0

    def state(tt, turn=True):
        s = rho0.copy()
        s[:3] += rho0[3:] * tt / T_UNIT_S
        m = moon.body_states_m(np.array([tt]))[0, 0]
        a = moon.moon_acceleration_m_s2(np.array([tt]))[0] if turn else None
        return frames.synodic_to_geocentric(s, m, MU, T_UNIT_S, a)

    numeric = (state(t + h)[:3] - state(t - h)[:3]) / (2 * h)
    np.testing.assert_allclose(state(t)[3:], numeric, rtol=1e-8)
    without_turn = np.linalg.norm(state(t, turn=False)[3:] - numeric) / np.linalg.norm(numeric)
    assert 1e-5 < without_turn < 1e-3


def test_frame_bias_matches_the_iers_offsets():
    """ICRF_TO_EME2000 against the IERS frame-bias angles (IERS Conventions 2010, section 5.5.4:
    d_alpha0 = -14.6 mas, xi0 = -16.617 mas, eta0 = -6.8192 mas): B ~ R1(-eta0) R2(xi0) R3(da0)
    to first order, and a rotation (orthonormal, det 1)."""
    B = frames.ICRF_TO_EME2000
    da0, xi0, eta0 = -14.6 * MAS, -16.617 * MAS, -6.8192 * MAS
    first_order = np.eye(3) + np.array([[0.0, da0, -xi0], [-da0, 0.0, -eta0], [xi0, eta0, 0.0]])
    np.testing.assert_allclose(B, first_order, rtol=0, atol=1e-3 * MAS)
    np.testing.assert_allclose(B @ B.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(B) == pytest.approx(1.0, abs=1e-15)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-4e8, 4e8, allow_nan=False), min_size=6, max_size=6))
def test_eme2000_round_trip(state):
    s = np.array(state)
    np.testing.assert_allclose(frames.eme2000_to_icrf(frames.icrf_to_eme2000(s)), s, atol=1e-6)
    # a rotation by the bias' angle, sqrt(14.6^2 + 16.617^2 + 6.8192^2) = 23.1 mas: it moves a
    # vector by at most that angle times its length (9 m at the Moon's distance)
    moved = frames.icrf_to_eme2000(s) - s
    for part in (slice(0, 3), slice(3, 6)):
        bound = 23.2 * MAS * np.linalg.norm(s[part]) + 1e-6
        assert np.linalg.norm(moved[part]) <= bound


def test_crtbp_to_eme2000_round_trip_and_primaries():
    """crtbp_to_eme2000 and eme2000_to_crtbp invert each other on a 14-day grid, and the Moon
    (1 - mu, at rest) lands on the DE405 Moon rotated to EME2000."""
    from liaison_cli.dynamics.ephemeris import crtbp_to_eme2000, eme2000_to_crtbp

    rng = np.random.default_rng(3)
    t = np.linspace(0.0, FOURTEEN_DAYS_S, 50)
    rot = np.concatenate([rng.uniform(-1.2, 1.2, (50, 3)), rng.uniform(-0.5, 0.5, (50, 3))], 1)
    rot[0] = [1 - MU, 0, 0, 0, 0, 0]
    kw = dict(epoch_tdb_jd=paper_epoch_tdb(), mass_ratio=MU, time_unit_s=T_UNIT_S)
    eme = crtbp_to_eme2000(rot, t, **kw)
    np.testing.assert_allclose(eme2000_to_crtbp(eme, t, **kw), rot, atol=1e-12)
    system = EphemerisSystem.create("de405", epoch_tdb_jd=paper_epoch_tdb(), span_s=(0.0, 1.0))
    moon = frames.icrf_to_eme2000(system.body_states_m(np.array([0.0]))[0, 0])
    np.testing.assert_allclose(eme[0], moon, rtol=0, atol=1e-6)
