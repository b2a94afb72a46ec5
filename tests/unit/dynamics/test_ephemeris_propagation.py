"""The ephemeris model through the one propagator: 14 days of LUMIO and LPF against an
independent oracle (scipy's DOP853 on a plain-Python right-hand side calling jplephem), STMs
against finite differences, with and without shadows."""

from __future__ import annotations

import numpy as np
import pytest
from ephemeris_reference import (
    PAPER_SURFACES,
    JplephemBodies,
    has_extended_precision,
    lanes_step,
    lpf_state,
    lumio_state,
    paper_epoch_tdb,
    paper_system,
)
from paper_values import FOURTEEN_DAYS_S
from scipy.integrate import solve_ivp

from liaison_cli import constants
from liaison_cli.dynamics import lanes as lk
from liaison_cli.dynamics.ephemeris import (
    MODEL_HEADER_SIZE,
    P_SPACECRAFT,
    P_TABLE,
    EphemerisSystem,
    SpacecraftSurface,
)
from liaison_cli.dynamics.lanes import LANES
from liaison_cli.dynamics.propagate import derivatives, propagate
from liaison_cli.errors import PropagationError

EPOCH = paper_epoch_tdb()
SURFACES = PAPER_SURFACES


def _system(spacecraft: str, srp: bool, shadow: str = "none", days: float = 14.0):
    return paper_system(SURFACES[spacecraft], srp=srp, shadow=shadow, days=days)


def _initial_state(system: EphemerisSystem, spacecraft: str) -> np.ndarray:
    moon = system.body_states_m(0.0)[0, 0]
    if spacecraft == "lpf":
        return lpf_state(moon, system.gm_moon_m3_s2)
    return lumio_state(moon, system.gm_earth_m3_s2, system.gm_moon_m3_s2)


def _oracle(spacecraft: str, srp: bool, t: np.ndarray) -> np.ndarray:
    """solve_ivp DOP853 (rtol 1e-13, atol 1e-12 m and m/s) with the force model written out in
    numpy and the bodies from jplephem (split date, extended precision); GMs from jplephem's
    copy of the DE405 header, not from liaison."""
    ref = JplephemBodies("de405", EPOCH)
    s = SURFACES[spacecraft]
    k = s.reflectivity * s.area_m2 / s.mass_kg if srp else 0.0
    p0, au = constants.SOLAR_RADIATION_PRESSURE_1AU_N_M2, constants.ASTRONOMICAL_UNIT_M

    def rhs(t_s, y):
        r = y[:3]
        moon, sun = ref.positions(t_s)
        a = -ref.gm_earth * r / np.linalg.norm(r) ** 3
        for gm, b in ((ref.gm_moon, moon), (ref.gm_sun, sun)):
            d = b - r
            a = a + gm * (d / np.linalg.norm(d) ** 3 - b / np.linalg.norm(b) ** 3)
        if k:
            u = r - sun
            rho = np.linalg.norm(u)
            a = a + p0 * (au / rho) ** 2 * k * u / rho
        return np.concatenate([y[3:], a])

    moon0 = ref.states(0.0)[0, 0]
    x0 = (
        lpf_state(moon0, ref.gm_moon)
        if spacecraft == "lpf"
        else lumio_state(moon0, ref.gm_earth, ref.gm_moon)
    )
    sol = solve_ivp(rhs, (t[0], t[-1]), x0, method="DOP853", rtol=1e-13, atol=1e-12, t_eval=t)
    assert sol.success
    return sol.y.T


@pytest.mark.slow
@pytest.mark.skipif(not has_extended_precision(), reason="the oracle needs extended precision")
@pytest.mark.parametrize("srp", [False, True], ids=["srp_off", "srp_on_shadow_none"])
@pytest.mark.parametrize("spacecraft", ["lumio", "lpf"])
def test_14_days_agree_with_the_jplephem_oracle(spacecraft, srp):
    """Issue acceptance: <= 1 m over 14 days with SRP off and with SRP on and no shadow."""
    system = _system(spacecraft, srp)
    t = np.linspace(0.0, FOURTEEN_DAYS_S, 57)
    ours = propagate(system, _initial_state(system, spacecraft), t).states
    ref = _oracle(spacecraft, srp, t)
    error = np.linalg.norm(ours[:, :3] - ref[:, :3], axis=1)
    print(f"{spacecraft} srp={srp}: max |dr| = {error.max():.3e} m, final {error[-1]:.3e} m")
    assert error.max() <= 1.0


def _fd_stm(system, x0, t, h_r, h_v, **kw):
    """Fourth-order central differences (stencil -2h..2h) of the final state, ``(6, 6)``."""
    steps = np.array([h_r] * 3 + [h_v] * 3)
    starts = []
    for j in range(6):
        for s in (1, -1, 2, -2):
            x = x0.copy()
            x[j] += s * steps[j]
            starts.append(x)
    f = propagate(system, np.stack(starts), t, **kw).states[:, -1].reshape(6, 4, 6)
    return np.stack(
        [(8 * (f[j, 0] - f[j, 1]) - (f[j, 2] - f[j, 3])) / (12 * steps[j]) for j in range(6)], 1
    )


def _relative(system, stm, fd):
    """max |FD - Phi| / max |Phi| in canonical units (every block of one size)."""
    s = system.units.state_scale
    nd = lambda m: m * s[None, :] / s[:, None]  # noqa: E731
    return np.abs(nd(fd) - nd(stm)).max() / np.abs(nd(stm)).max()


@pytest.mark.parametrize(
    ("spacecraft", "h_r", "h_v"),
    # LPF's 14-day map stretches 1 m to ~1000 km: a smaller stencil keeps FD's truncation down
    [("lumio", 10.0, 1e-2), ("lpf", 2.0, 2e-3)],
)
def test_stm_matches_finite_differences_over_14_days(spacecraft, h_r, h_v):
    """Issue acceptance: the 14-day STM (third-body and SRP partials) against finite
    differences to <= 1e-6 relative, SRP on, no shadow."""
    system = _system(spacecraft, srp=True)
    x0 = _initial_state(system, spacecraft)
    t = np.array([0.0, FOURTEEN_DAYS_S])
    stm = propagate(system, x0, t, with_stm=True).stms[-1]
    rel = _relative(system, stm, _fd_stm(system, x0, t, h_r, h_v))
    print(f"{spacecraft}: STM vs FD {rel:.2e}")
    assert rel <= 1e-6


def test_stm_across_a_penumbra_crossing_includes_the_shadow_partials():
    """LPF crosses the Moon's penumbra (first at day 0.92).  Over a 10-minute filter interval
    spanning the crossing, the STM (with the conical shadow's gradient) maps a 1 km / 1 cm/s
    initial error to within 1/1000 of the paper's PN range noise (2.98 m) and 1/100 of its
    range-rate noise (0.97 mm/s, Table radioparam) of finite differences, as closely as
    without any shadow (the differences' own floor); without the gradient it was 1.0 um/s
    (13x the floor)."""
    errors = {}
    for shadow in ("none", "conical"):
        system = _system("lpf", srp=True, shadow=shadow, days=1.0)
        x0 = _initial_state(system, "lpf")
        t_cross = 0.9213 * 86400.0
        grid = np.linspace(t_cross - 300.0, t_cross + 300.0, 11)
        states = propagate(system, x0, np.concatenate([[0.0], grid])).states[1:]
        nu = [system.shadow_factor(tk, xk[:3]) for tk, xk in zip(grid, states, strict=True)]
        if shadow == "conical":
            assert min(nu) < 1.0 and max(nu) == 1.0  # the interval does cross the shadow edge
        x_start = states[0]
        t = np.array([grid[0], grid[-1]])
        stm = propagate(system, x_start, t, with_stm=True).stms[-1]
        fd = _fd_stm(system, x_start, t, 1.0, 1e-3)
        mapped = np.abs((fd - stm) @ np.diag([1e3] * 3 + [1e-2] * 3)).sum(axis=1)
        errors[shadow] = (mapped[:3].max(), mapped[3:].max())
    print(f"mapped 1 km / 1 cm/s error (m, m/s): {errors}")
    assert errors["conical"][0] <= 1e-3 * 2.98 and errors["conical"][1] <= 1e-2 * 0.97e-3
    assert errors["conical"][1] <= 3 * errors["none"][1]


def test_stm_through_two_days_of_eclipses_matches_finite_differences():
    """Two days of LPF (four passes through the Moon's shadow), conical shadow: the STM
    against fourth-order differences to <= 1e-6 relative.  (Over 14 days the differences
    straddle the penumbra's edges, where the shadow's gradient jumps, and the comparison
    loses meaning: docs/design/ephemeris.md.)"""
    system = _system("lpf", srp=True, shadow="conical", days=2.0)
    x0 = _initial_state(system, "lpf")
    t = np.array([0.0, 2 * 86400.0])
    stm = propagate(system, x0, t, with_stm=True).stms[-1]
    rel = _relative(system, stm, _fd_stm(system, x0, t, 1.0, 1e-3))
    print(f"lpf 2 days conical: STM vs FD {rel:.2e}")
    assert rel <= 1e-6


def test_a_propagation_beyond_the_packed_granules_fails_clearly():
    """The table holds the granules covering ``span_s`` and one more each side (4-day Moon
    granules): 40 days past a 1-day span is beyond them."""
    system = _system("lumio", srp=False, days=1.0)
    x0 = _initial_state(system, "lumio")
    with pytest.raises(PropagationError, match="non-finite"):
        propagate(system, x0, np.array([0.0, 40 * 86400.0]))


#: Eight SRP surfaces, one per lane: Cr, area and mass all differ (the filter's lanes carry
#: (run, spacecraft) rows whose only difference is this block); Cr A / m from 0.02 to 0.07 m^2/kg.
LANE_SURFACES = tuple(
    SpacecraftSurface(reflectivity=1.0 + 0.1 * i, area_m2=0.4 + 0.5 * i, mass_kg=20.0 + 10.0 * i)
    for i in range(LANES)
)


def _shadow_lanes(system: EphemerisSystem, t_s: float) -> np.ndarray:
    """``(LANES, 6)`` geocentric states at ``t_s`` behind the Moon: on the anti-Sun axis 3000 km
    past its centre (umbra), across the shadow's edge (penumbra) and beyond it (full sun)."""
    moon, sun = system.body_states_m(np.array([t_s]))[0, :, :3]
    u = (sun - moon) / np.linalg.norm(sun - moon)
    side = np.cross(u, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    lateral = np.array([0.0, 1.0e6, 1.72e6, 1.735e6, 1.745e6, 1.76e6, 2.5e6, 2.0e7])
    r = moon - 3.0e6 * u + lateral[:, None] * side
    v = np.outer(np.linspace(-1.0, 1.0, LANES), [800.0, -1200.0, 300.0])
    return np.hstack([r, v])


def _padded_rows(rows: np.ndarray) -> np.ndarray:
    """``rows`` with one more slot: a zero after the even rows, and before the packed table of
    the odd ones (their table offset one further along): every number of the model the same,
    the table at another offset (so another table, to the lanes)."""
    out = np.zeros((rows.shape[0], rows.shape[1] + 1))
    out[0::2, :-1] = rows[0::2]
    out[1::2, :MODEL_HEADER_SIZE] = rows[1::2, :MODEL_HEADER_SIZE]
    out[1::2, MODEL_HEADER_SIZE + 1 :] = rows[1::2, MODEL_HEADER_SIZE:]
    out[1::2, [P_TABLE, P_SPACECRAFT]] += 1
    return out


@pytest.mark.parametrize("with_stm", [True, False])
@pytest.mark.parametrize("shadow", ["conical", "cylindrical", "none"])
def test_ephemeris_lanes_kernel_equals_the_scalar_derivatives_bit_for_bit(shadow, with_stm):
    """The lanes kernel (Moon and Sun once per table, the force model and the variational
    equations vectorised over lanes) gives, bit for bit, what ``derivatives`` (the scalar model
    dispatch of every other propagation) gives for each lane: lanes with eight different
    surfaces, in the Moon's umbra, penumbra and full sun, every other one with its table at
    another offset (so evaluating its own Moon and Sun)."""
    system = _system("lpf", srp=True, shadow=shadow, days=1.0).for_fleet(LANE_SURFACES)
    t_s = 0.4 * 86400.0
    states = _shadow_lanes(system, t_s)
    if shadow == "conical":
        nu = [system.for_spacecraft(0).shadow_factor(t_s, r) for r in states[:, :3]]
        assert nu[0] == 0.0 and nu[-1] == 1.0 and sum(0.0 < v < 1.0 for v in nu) >= 2, nu
    rows = _padded_rows(system.kernel_params)
    S = np.zeros(lk.LANE_SCRATCH_SIZE)
    S[: 6 * LANES] = (states / system.units.state_scale).T.ravel()
    S[6 * LANES : 42 * LANES] = np.random.default_rng(3).standard_normal(36 * LANES)
    y_in = S[: 42 * LANES].reshape(42, LANES).T.copy()
    t = t_s / system.units.time_s
    lk._ephemeris_lanes_setup(rows, S)
    assert list(S[lk._at(lk._E_LEADER, 0) : lk._at(lk._E_LEADER, LANES)]) == [0, 1] * 4
    lk._ephemeris_derivatives_lanes(t, S, rows, with_stm, False)
    n = 42 if with_stm else 6
    got = S[lk._LANE_OUT : lk._LANE_OUT + n * LANES].reshape(n, LANES).T
    dy, acc, dadr, dadv = np.empty(n), np.empty(3), np.empty((3, 3)), np.empty((3, 3))
    for lane in range(LANES):
        y = y_in[lane, :n].copy()
        derivatives(system.model_id, t, y, rows[lane], dy, with_stm, acc, dadr, dadv)
        np.testing.assert_array_equal(got[lane], dy, err_msg=f"lane {lane}")


def test_lanes_integrator_carries_each_lanes_surface():
    """An hour of eight LPF-like lanes with eight surfaces (conical shadow) against the
    fixed-step propagation of each spacecraft with its own model (``propagate``, the same 8
    steps): equal to rounding (the lanes group their stage sums), and bit for bit equal to a
    batch whose lanes all carry that lane's surface. Another lane's surface is far off."""
    system = _system("lpf", srp=True, shadow="conical", days=1.0).for_fleet(LANE_SURFACES)
    x0 = _initial_state(system, "lpf")
    starts = x0 + np.outer(np.arange(LANES), [1e3, -2e3, 5e2, 1.0, -0.5, 0.2])
    scale = system.units.state_scale
    h, n = 3600.0 / system.units.time_s, 8
    rows = system.kernel_params
    got = lanes_step(system.model_id, rows, starts / scale, h, n)
    t = np.array([0.0, 3600.0])
    for lane in range(LANES):
        alone = system.for_spacecraft(lane)
        ref = propagate(alone, starts[lane], t, with_stm=True, steps_per_interval=n)
        np.testing.assert_allclose(got[lane, :6] * scale, ref.states[-1], rtol=1e-12, atol=1e-6)
        stm = alone.units.stm_to_si(got[lane, 6:].reshape(6, 6))
        np.testing.assert_allclose(stm, ref.stms[-1], rtol=1e-10, atol=1e-13)
        same = lanes_step(system.model_id, np.tile(rows[lane], (LANES, 1)), starts / scale, h, n)
        np.testing.assert_array_equal(got[lane], same[lane], err_msg=f"lane {lane}")
    other = propagate(system.for_spacecraft(0), starts[-1], t, steps_per_interval=n).states[-1]
    print(
        f"lane 7 with lane 0's surface: {np.linalg.norm(got[-1, :3] * scale[:3] - other[:3]):.3g} m"
    )
    assert np.linalg.norm(got[-1, :3] * scale[:3] - other[:3]) > 1e-2
