"""The ephemeris force model: accelerations and partials, solar radiation pressure, shadows."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ephemeris_reference import PAPER_SURFACES, paper_epoch_tdb, paper_system
from hypothesis import given, settings
from hypothesis import strategies as st

from liaison_cli import constants
from liaison_cli.dynamics.ephemeris import (
    EPHEMERIS_MODEL_ID,
    MODEL_HEADER_SIZE,
    P_SPACECRAFT,
    SPACECRAFT_SIZE,
    EphemerisSystem,
    SpacecraftSurface,
    conical_visible_fraction,
)
from liaison_cli.errors import InputError

EPOCH = paper_epoch_tdb()
LUMIO = PAPER_SURFACES["lumio"]
LPF = PAPER_SURFACES["lpf"]


def _system(srp=True, shadow="none", spacecraft=LPF):
    return paper_system(spacecraft, srp=srp, shadow=shadow)  # 14 days


@pytest.fixture(scope="module")
def system():
    return _system()


def test_kernel_params_layout_is_header_table_spacecraft(system):
    """``[model header | shared table | Cr, area, mass]``: per-spacecraft numbers last."""
    p = system.kernel_params
    assert system.model_id == EPHEMERIS_MODEL_ID
    assert p.size == MODEL_HEADER_SIZE + system.table.size + SPACECRAFT_SIZE
    assert int(p[P_SPACECRAFT]) == p.size - SPACECRAFT_SIZE
    np.testing.assert_array_equal(p[-3:], [1.8, 3.0, 280.0])
    other = system.with_spacecraft(LUMIO).kernel_params
    np.testing.assert_array_equal(other[:-3], p[:-3])  # the shared part is shared


@settings(max_examples=40, deadline=None)
@given(
    t_days=st.floats(0.0, 14.0),
    radius_km=st.floats(8_000.0, 500_000.0),
    lon=st.floats(0.0, 2 * math.pi),
    lat=st.floats(-1.4, 1.4),
    speed_km_s=st.floats(0.0, 3.0),
)
def test_partials_match_central_differences(system, t_days, radius_km, lon, lat, speed_km_s):
    """da/dr (point masses with indirect terms and SRP) against central differences, to
    1e-6 of its largest entry; da/dv is zero.  States closer than 2000 km to the Moon's centre
    are moved out (the Moon's point mass is singular there)."""
    t = t_days * 86400.0
    moon = system.body_states_m(t)[0, 0, :3]
    r = (
        radius_km
        * 1e3
        * np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    )
    if np.linalg.norm(r - moon) < 2.0e6:
        r = moon + 2.0e6 * (r - moon) / max(np.linalg.norm(r - moon), 1.0)
    state = np.concatenate([r, [speed_km_s * 1e3, 0.0, 0.0]])
    _, dadr, dadv = system.acceleration_si(t, state)
    h = 1e-5 * min(np.linalg.norm(r), np.linalg.norm(r - moon))
    fd = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(6)
        e[j] = h
        fd[:, j] = (
            system.acceleration_si(t, state + e)[0] - system.acceleration_si(t, state - e)[0]
        ) / (2 * h)
    assert np.abs(fd - dadr).max() <= 1e-6 * np.abs(dadr).max()
    assert not dadv.any()


def test_acceleration_equals_an_independent_sum_of_point_masses(system):
    """The kernel against the formula written out in numpy (bodies from the same table)."""
    t = 3.3 * 86400.0
    moon, sun = system.body_states_m(t)[0, :, :3]
    r = moon + np.array([1.2e6, -3.0e6, 0.5e6])
    ours = system.acceleration_si(t, np.concatenate([r, np.zeros(3)]))[0]
    a = -system.gm_earth_m3_s2 * r / np.linalg.norm(r) ** 3
    for gm, b in ((system.gm_moon_m3_s2, moon), (system.gm_sun_m3_s2, sun)):
        a += gm * ((b - r) / np.linalg.norm(b - r) ** 3 - b / np.linalg.norm(b) ** 3)
    s = r - sun
    a += (
        constants.SOLAR_RADIATION_PRESSURE_1AU_N_M2
        * (constants.ASTRONOMICAL_UNIT_M / np.linalg.norm(s)) ** 2
        * 1.8 * 3.0 / 280.0 * s / np.linalg.norm(s)
    )  # fmt: skip
    np.testing.assert_allclose(ours, a, rtol=1e-12, atol=1e-18)


def test_srp_magnitude_and_direction_in_full_sun():
    """SRP alone = P0 (AU / rho)^2 Cr A / m, pointing from the Sun to the spacecraft: the
    difference of the model with and without SRP on a sunlit state."""
    on, off = _system(srp=True, shadow="conical"), _system(srp=False)
    t = 86400.0
    sun = on.body_states_m(t)[0, 1, :3]
    r = -2.0e8 * sun / np.linalg.norm(sun)
    r = r + np.array([0.0, 0.0, 5.0e7])  # off the anti-Sun line: no shadow
    state = np.concatenate([r, np.zeros(3)])
    a = on.acceleration_si(t, state)[0] - off.acceleration_si(t, state)[0]
    s = r - sun
    rho = np.linalg.norm(s)
    expected = (
        constants.SOLAR_RADIATION_PRESSURE_1AU_N_M2
        * (constants.ASTRONOMICAL_UNIT_M / rho) ** 2
        * 1.8
        * 3.0
        / 280.0
    )
    assert on.shadow_factor(t, r) == 1.0
    assert np.linalg.norm(a) == pytest.approx(expected, rel=1e-9)
    assert np.dot(a, s) / (np.linalg.norm(a) * rho) == pytest.approx(1.0, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# Shadows
# ---------------------------------------------------------------------------------------------


def _anti_sun_point(system, t, distance_m, offset_m, body="earth"):
    """A point ``distance_m`` behind the body on the anti-Sun line, moved ``offset_m``
    perpendicular to it."""
    moon, sun = system.body_states_m(t)[0, :, :3]
    centre = np.zeros(3) if body == "earth" else moon
    u = (sun - centre) / np.linalg.norm(sun - centre)
    perp = np.cross(u, [0.0, 0.0, 1.0])
    perp /= np.linalg.norm(perp)
    return centre - distance_m * u + offset_m * perp


@pytest.mark.parametrize("shadow", ["conical", "cylindrical"])
def test_shadow_limits_full_sun_and_umbra(shadow):
    s = _system(shadow=shadow)
    t = 2 * 86400.0
    sunward = -_anti_sun_point(s, t, 4.0e7, 0.0)
    assert s.shadow_factor(t, sunward) == 1.0
    assert s.shadow_factor(t, _anti_sun_point(s, t, 4.0e7, 3.0e7)) == 1.0
    assert s.shadow_factor(t, _anti_sun_point(s, t, 2.0e7, 0.0)) == 0.0  # Earth umbra
    assert s.shadow_factor(t, _anti_sun_point(s, t, 4.0e6, 0.0, body="moon")) == 0.0
    assert _system(shadow="none").shadow_factor(t, _anti_sun_point(s, t, 2.0e7, 0.0)) == 1.0


def test_conical_penumbra_is_between_and_monotonic():
    """Across the Earth's penumbra at 400,000 km the visible fraction rises from 0 to 1
    monotonically; the cylinder switches once, inside that band."""
    con, cyl = _system(shadow="conical"), _system(shadow="cylindrical")
    t = 5 * 86400.0
    offsets = np.linspace(0.0, 1.2e7, 1201)
    nu = np.array([con.shadow_factor(t, _anti_sun_point(con, t, 4.0e8, d)) for d in offsets])
    step = np.array([cyl.shadow_factor(t, _anti_sun_point(cyl, t, 4.0e8, d)) for d in offsets])
    assert nu[0] == 0.0 and nu[-1] == 1.0
    assert np.all(np.diff(nu) >= -1e-12)
    penumbra = (nu > 0) & (nu < 1)
    assert penumbra.sum() > 100  # a band thousands of km wide
    edge = offsets[np.argmax(step > 0)]
    assert offsets[penumbra].min() < edge < offsets[penumbra].max()
    # the cylinder's edge is the Earth's radius
    assert edge == pytest.approx(constants.RADIUS_EARTH_EQUATORIAL_M, abs=1e4)


@pytest.mark.parametrize(("body", "distance_m"), [("earth", 4.0e8), ("moon", 5.0e6)])
def test_conical_shadow_gradient_matches_central_differences(body, distance_m):
    """The gradient the STM uses, against central differences of the shadow factor, across
    the penumbra of the Earth (at 400 000 km) and of the Moon (5 000 km behind it)."""
    s = _system(shadow="conical")
    t = 5 * 86400.0
    radius = constants.RADIUS_EARTH_EQUATORIAL_M if body == "earth" else constants.RADIUS_MOON_M
    checked = 0
    for offset in np.linspace(0.5 * radius, 1.5 * radius, 1000):
        r = _anti_sun_point(s, t, distance_m, offset, body=body)
        nu, grad = s.shadow_gradient(t, r)
        if not 0.02 < nu < 0.98:
            continue
        h = 1.0
        fd = np.array(
            [
                (s.shadow_factor(t, r + h * e) - s.shadow_factor(t, r - h * e)) / (2 * h)
                for e in np.eye(3)
            ]
        )
        assert np.abs(fd - grad).max() <= 1e-5 * np.linalg.norm(grad)
        checked += 1
    assert checked > 5  # the sweep did cross the penumbra
    assert not s.shadow_gradient(t, _anti_sun_point(s, t, 4.0e7, 3.0e7))[1].any()  # full sun


def _visible_fraction_by_quadrature(a, b, c, n=1601):
    """The fraction of a disc of radius ``a`` outside a disc of radius ``b`` at distance ``c``,
    counted on an n x n grid (flat-sky; an oracle independent of the lens-area formula)."""
    x = np.linspace(-a, a, n)
    X, Y = np.meshgrid(x, x)
    sun = X**2 + Y**2 <= a * a
    body = (X - c) ** 2 + Y**2 <= b * b
    return (sun & ~body).sum() / sun.sum()


@pytest.mark.parametrize(
    ("a_deg", "b_deg", "c_deg"),
    [
        (0.266, 0.5, 0.4),
        (0.266, 0.5, 0.7),
        (0.266, 0.2, 0.3),
        (0.266, 0.2, 0.03),
        (0.266, 0.9, 1.0),
    ],
)
def test_conical_overlap_matches_quadrature(a_deg, b_deg, c_deg):
    """Apparent radii ``a`` (Sun), ``b`` (body) and separation ``c`` set by placing the Sun and
    the body; the lens formula against a grid count (partial and annular cases)."""
    a, b, c = np.radians([a_deg, b_deg, c_deg])
    sun_dist, body_dist = 1.5e11, 1.0e8
    sun_radius, body_radius = sun_dist * math.sin(a), body_dist * math.sin(b)
    s = sun_dist * np.array([1.0, 0.0, 0.0])  # Sun from the spacecraft
    d = -body_dist * np.array([math.cos(c), math.sin(c), 0.0])  # spacecraft from the body
    nu = conical_visible_fraction(*d, *s, body_radius, sun_radius)
    assert nu == pytest.approx(_visible_fraction_by_quadrature(a, b, c), abs=3e-3)
    if c_deg == 0.03:  # annular: 1 - b^2 / a^2 exactly
        assert nu == pytest.approx(1 - (b / a) ** 2, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------------------------


def test_bad_inputs_are_clear_errors():
    with pytest.raises(InputError, match="needs the spacecraft's reflectivity"):
        _system(srp=True, spacecraft=None)
    with pytest.raises(InputError, match="shadow must be one of"):
        _system(shadow="umbral")
    with pytest.raises(InputError, match="mass_kg must be a finite number > 0"):
        SpacecraftSurface(reflectivity=1.0, area_m2=1.0, mass_kg=0.0)
    with pytest.raises(InputError, match="GM override key"):
        EphemerisSystem.create(
            "de405", epoch_tdb_jd=EPOCH, span_s=(0.0, 1.0), gm_overrides_m3_s2={"mars": 1.0}
        )


def test_gm_override_replaces_the_header_value():
    s = EphemerisSystem.create(
        "de405", epoch_tdb_jd=EPOCH, span_s=(0.0, 1.0), gm_overrides_m3_s2={"earth": 3.986e14}
    )
    assert s.gm_earth_m3_s2 == 3.986e14
    assert s.gm_moon_m3_s2 == pytest.approx(constants.GM_MOON_M3_S2, rel=1e-13)


def test_synodic_mapping_matches_an_independent_one_and_puts_the_moon_on_the_moon(system):
    """``em_synodic_to_geocentric`` against the tests' own mapping (tests/ephemeris_reference)
    for the paper's LUMIO state; the Moon's rotating position (1 - mu, 0, 0) at rest maps to
    the ephemeris' Moon state exactly (position and velocity)."""
    from ephemeris_reference import synodic_to_geocentric
    from paper_values import LUMIO_STATE_ROT_ND

    t = 2.5 * 86400.0
    moon = system.body_states_m(t)[0, 0]
    mu = system.gm_moon_m3_s2 / (system.gm_earth_m3_s2 + system.gm_moon_m3_s2)
    np.testing.assert_allclose(
        system.em_synodic_to_geocentric(LUMIO_STATE_ROT_ND, t),
        synodic_to_geocentric(LUMIO_STATE_ROT_ND, moon, mu),
        rtol=1e-13,
        atol=1e-6,
    )
    at_moon = system.em_synodic_to_geocentric(np.array([1 - mu, 0, 0, 0, 0, 0]), t)
    np.testing.assert_allclose(at_moon[:3], moon[:3], rtol=0, atol=1e-6)
    np.testing.assert_allclose(at_moon[3:], moon[3:], rtol=0, atol=1e-9)
