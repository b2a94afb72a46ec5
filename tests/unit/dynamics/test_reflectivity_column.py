"""The ephemeris model's Cr column, ``d x / d Cr`` (the STM's dynamic-parameter column that the
filter's estimated or considered Cr needs): the one propagator's column against central
differences of whole propagations with Cr +- h, and the filter's lanes integrator's column
against the one propagator's.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from ephemeris_reference import (
    PAPER_SURFACES,
    lanes_step,
    lpf_state,
    lumio_state,
    paper_epoch_tdb,
    paper_system,
)

from liaison_cli.dynamics.ephemeris import EphemerisSystem, SpacecraftSurface
from liaison_cli.dynamics.lanes import LANES
from liaison_cli.dynamics.model import parameter_columns
from liaison_cli.dynamics.propagate import propagate
from liaison_cli.errors import InputError

EPOCH = paper_epoch_tdb()
SURFACES = PAPER_SURFACES


def _system(spacecraft: str, shadow: str, surface: SpacecraftSurface | None = None):
    return paper_system(surface or SURFACES[spacecraft], shadow=shadow, days=2.0)


def _initial_state(system: EphemerisSystem, spacecraft: str) -> np.ndarray:
    moon = system.body_states_m(0.0)[0, 0]
    if spacecraft == "lpf":
        return lpf_state(moon, system.gm_moon_m3_s2)
    return lumio_state(moon, system.gm_earth_m3_s2, system.gm_moon_m3_s2)


#: LPF's orbit with ten times its area-to-mass ratio: with its own (3 m^2 on 280 kg, ~60 m per
#: unit Cr a day) the central difference below is rounding-limited at ~2e-6 of the column.
LPF_LARGE = SpacecraftSurface(reflectivity=1.8, area_m2=30.0, mass_kg=280.0)


@pytest.mark.parametrize(
    ("spacecraft", "shadow", "surface"),
    [("lpf", "conical", LPF_LARGE), ("lumio", "none", SURFACES["lumio"])],
)
def test_reflectivity_column_matches_central_differences(spacecraft, shadow, surface):
    """d x(t) / d Cr over one day (LPF: two revolutions, 4 minutes in the Moon's penumbra)
    against the central difference of two fixed-step propagations (the same 288 steps) with
    Cr +- 0.5: within 1e-6 of the column's size at every hour, plus the difference's rounding
    (4 ulp of the geocentric position over 2 h). The SRP acceleration is linear in Cr, so the
    difference's truncation error is the dynamics' third order in the tens to thousands of
    metres per unit Cr that a day's SRP displaces."""
    base = _system(spacecraft, shadow, surface)
    x0 = _initial_state(base, spacecraft)
    t = np.linspace(0.0, 86400.0, 25)
    got = propagate(
        base, x0, t, with_stm=True, parameters=("reflectivity",), steps_per_interval=12
    ).parameter_stms[:, :, 0]
    h = 0.5
    cr = surface.reflectivity
    ends = [
        propagate(
            base.with_spacecraft(dataclasses.replace(surface, reflectivity=cr + d)),
            x0,
            t,
            steps_per_interval=12,
        ).states
        for d in (h, -h)
    ]
    reference = (ends[0] - ends[1]) / (2 * h)
    size = np.linalg.norm(reference[:, :3], axis=1)
    rounding = 4 * np.finfo(float).eps * np.linalg.norm(ends[0][:, :3], axis=1) / (2 * h)
    print(f"{spacecraft}: |dr/dCr| after a day {size[-1]:.4g} m")
    assert size[-1] > 10.0  # the column is not trivially small
    for k in range(1, t.size):
        bound = 1e-6 * size[k] + rounding[k]
        np.testing.assert_allclose(got[k, :3], reference[k, :3], rtol=0, atol=bound)
        vel = np.linalg.norm(reference[k, 3:])
        np.testing.assert_allclose(got[k, 3:], reference[k, 3:], rtol=0, atol=1e-6 * vel)


LANE_SURFACES = tuple(
    SpacecraftSurface(reflectivity=1.0 + 0.1 * i, area_m2=0.4 + 0.5 * i, mass_kg=20.0 + 10.0 * i)
    for i in range(LANES)
)


def test_lanes_reflectivity_column_equals_the_one_propagator():
    """Eight LPF-like lanes with eight surfaces, three hours through the Moon's conical shadow:
    the filter's lanes integrator's state, STM and Cr column against the one propagator's
    (``propagate`` with ``parameters=("reflectivity",)``, the same 24 steps) for each lane's
    own model: equal to rounding (the lanes group their stage sums)."""
    system = _system("lpf", "conical").for_fleet(LANE_SURFACES)
    x0 = _initial_state(system, "lpf")
    starts = x0 + np.outer(np.arange(LANES), [1e3, -2e3, 5e2, 1.0, -0.5, 0.2])
    scale = system.units.state_scale
    h, n = 3 * 3600.0 / system.units.time_s, 24
    got = lanes_step(system.model_id, system.kernel_params, starts / scale, h, n, with_cr=True)
    t = np.array([0.0, 3 * 3600.0])
    for lane in range(LANES):
        alone = system.for_spacecraft(lane)
        ref = propagate(
            alone, starts[lane], t, with_stm=True, parameters=("reflectivity",),
            steps_per_interval=n,
        )  # fmt: skip
        np.testing.assert_allclose(got[lane, :6] * scale, ref.states[-1], rtol=1e-12, atol=1e-6)
        stm = alone.units.stm_to_si(got[lane, 6:42].reshape(6, 6))
        np.testing.assert_allclose(stm, ref.state_stms[-1], rtol=1e-10, atol=1e-13)
        column = got[lane, 42:] * scale
        expected = ref.parameter_stms[-1, :, 0]
        assert np.linalg.norm(expected[:3]) > 1.0, "three hours of SRP move LPF by metres"
        np.testing.assert_allclose(column, expected, rtol=1e-10, atol=1e-9)


def test_a_crtbp_lane_keeps_a_zero_reflectivity_column():
    """The CRTBP has no Cr: its lanes' column stays zero (the filter refuses a Cr parameter on
    it before; this is the kernel's own guard)."""
    from liaison_cli.dynamics.crtbp import CrtbpSystem

    crtbp = CrtbpSystem.earth_moon()
    rows = np.tile(crtbp.kernel_params, (LANES, 1))
    states = np.tile([1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0], (LANES, 1))
    got = lanes_step(crtbp.model_id, rows, states, 0.01, 2, with_cr=True)
    assert np.all(got[:, 42:] == 0.0) and np.all(np.isfinite(got))


def test_reflectivity_is_a_parameter_only_with_srp():
    """``reflectivity`` is the ephemeris' dynamic parameter with SRP on; without SRP the model
    has none, and asking for its column is a clear error."""
    on = _system("lumio", "none")
    index, per_internal = parameter_columns(on, ("reflectivity",))
    assert on.kernel_params[index[0]] == SURFACES["lumio"].reflectivity
    assert per_internal[0] == 1.0 and on.parameters["reflectivity"].unit == "1"
    off = dataclasses.replace(on, solar_radiation_pressure=False)
    with pytest.raises(InputError, match="no parameter 'reflectivity'"):
        parameter_columns(off, ("reflectivity",))
