"""The shadow's smooth pieces (dynamics/shadow_regions.py) and the adaptive propagator's steps
that end on their edges: the truth of a campaign across LPF's shadow crossings against small
fixed steps (an oracle that neither interpolates nor controls its step)."""

from __future__ import annotations

import numpy as np
import pytest
from ephemeris_reference import PAPER_SURFACES, lpf_state, paper_epoch_tdb, paper_system

from liaison_cli import constants
from liaison_cli.dynamics.ephemeris import (
    EphemerisSystem,
    conical_fraction_gradient,
)
from liaison_cli.dynamics.propagate import propagate
from liaison_cli.dynamics.shadow_regions import (
    ANNULAR,
    FULL_SUN,
    PARTIAL,
    UMBRA,
    conical_region,
    shadow_region,
)

EPOCH = paper_epoch_tdb()
LPF = PAPER_SURFACES["lpf"]
#: The paper's PN range noise (Table radioparam, 2.98 m) gives LPF a converged 1-sigma of
#: 0.059 mm/s (docs/paper-reproduction.md, Figure HFMres): the truth's steps must be far
#: below it. 1e-8 m/s is 1/6000 of it (the dense output across an edge was 1.25e-6 m/s off).
DEFECT_M_S = 1e-8


def _system(shadow: str, days: float) -> EphemerisSystem:
    return paper_system(LPF, shadow=shadow, days=days)


def test_regions_are_the_branches_of_the_conical_fraction():
    """Behind a body, sweeping the offset from the shadow's axis: full sun where ``nu = 1``,
    umbra where ``nu = 0``, partial where ``0 < nu < 1`` and annular where ``nu`` is the
    annulus' ``1 - b^2 / a^2`` (Montenbruck & Gill 2000, section 3.4.2): the geometry of the
    Sun's disc (a = 0.27 deg at 1 AU) and a body's (b) as seen from the spacecraft."""
    sun_radius, body_radius = constants.RADIUS_SUN_M, constants.RADIUS_MOON_M
    au = constants.ASTRONOMICAL_UNIT_M
    seen = set()
    for distance in (5.0e6, 3.0e8, 1.0e9):  # in front of the umbra's tip, near it, beyond it
        for offset in np.linspace(0.0, 2.0 * body_radius + 1e-2 * distance, 4001):
            d = np.array([-distance, offset, 0.0])  # spacecraft relative to the body
            s = np.array([au, 0.0, 0.0]) - d  # Sun relative to the spacecraft
            region = conical_region(*d, *s, body_radius, sun_radius)
            nu = conical_fraction_gradient(*d, *s, body_radius, sun_radius)[0]
            seen.add(region)
            if region == FULL_SUN:
                assert nu == 1.0
            elif region == UMBRA:
                assert nu == 0.0
            elif region == ANNULAR:
                a = np.arcsin(sun_radius / np.linalg.norm(s))
                b = np.arcsin(body_radius / np.linalg.norm(d))
                assert nu == pytest.approx(1.0 - b * b / (a * a), rel=1e-12)
            else:
                assert region == PARTIAL and 0.0 < nu < 1.0
    assert seen == {FULL_SUN, PARTIAL, ANNULAR, UMBRA}


def test_combined_region_is_four_earth_plus_moon_and_zero_without_shadow():
    system = _system("conical", 1.0)
    params = system.kernel_params
    t = 0.5 * 86400.0
    moon, sun = system.body_states_m(t)[0, :, :3]
    behind_moon = moon - 4.0e6 * (sun - moon) / np.linalg.norm(sun - moon)
    behind_earth = -2.0e7 * sun / np.linalg.norm(sun)
    assert shadow_region(*behind_moon, *moon, *sun, 2, params) == 4 * FULL_SUN + UMBRA
    assert shadow_region(*behind_earth, *moon, *sun, 2, params) == 4 * UMBRA + FULL_SUN
    assert shadow_region(*behind_earth, *moon, *sun, 1, params) == 4 * UMBRA + FULL_SUN
    assert shadow_region(*behind_earth, *moon, *sun, 0, params) == FULL_SUN


@pytest.mark.parametrize("shadow", ["conical", "cylindrical"])
def test_truth_across_lpf_shadow_edges_matches_small_fixed_steps(shadow):
    """LPF's days 5 to 6.5 (three passes through the Moon's umbra, twelve edges) on the
    campaign's 60 s grid, adaptive steps with dense output as a campaign's truth: each
    60 s interval, from the truth at its start, against 600 fixed 8th-order steps of 0.1 s
    (no interpolation, no step control: an independent path through the same model). Before
    the steps ended on the edges, the worst interval here was 2.5e-7 m/s and 3.7e-5 m off
    (conical; 2.0e-6 m/s and 2.1 mm with the cylinder); now 2.7e-9 m/s and 2.2e-6 m
    (docs/design/ephemeris.md, "Shadow edges")."""
    system = _system(shadow, 6.6)
    x0 = lpf_state(system.body_states_m(0.0)[0, 0], system.gm_moon_m3_s2)
    t = np.arange(5.0 * 86400.0, 6.5 * 86400.0 + 1.0, 60.0)
    truth = propagate(system, x0, np.concatenate([[0.0], t])).states[1:]
    nu = np.array([system.shadow_factor(tk, xk[:3]) for tk, xk in zip(t, truth, strict=True)])
    edges = np.flatnonzero(np.diff(np.digitize(nu, [1e-300, 1.0])) != 0)  # umbra, partial, sun
    assert edges.size >= (6 if shadow == "cylindrical" else 12)  # the arc crosses the edges
    near = np.unique(np.clip(edges[:, None] + np.arange(-5, 6), 0, t.size - 2))
    worst_v = worst_r = 0.0
    for k in near:
        step = propagate(system, truth[k], t[k : k + 2], steps_per_interval=600).states[-1]
        worst_r = max(worst_r, np.abs(step[:3] - truth[k + 1, :3]).max())
        worst_v = max(worst_v, np.abs(step[3:] - truth[k + 1, 3:]).max())
    print(f"{shadow}: {near.size} intervals, worst {worst_r:.2e} m {worst_v:.2e} m/s")
    assert worst_v <= DEFECT_M_S
    assert worst_r <= 1e-5  # 1/45 000 of its 0.45 m position 1-sigma
