"""Observability Gramian: the two-body rank deficiency and its null space, the STMs against
finite differences of the measurement function, the ranking rule and the normalisations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from liaison_cli.analysis.arc import (
    ObservationArc,
    linearise_along_truth,
)
from liaison_cli.analysis.observability import (
    Normalisation,
    gramian,
    local_observability,
    observability_matrix,
    observability_metrics,
    rank_states,
)
from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.propagate import propagate
from liaison_cli.frames import KeplerianElements, keplerian_to_cartesian
from liaison_cli.measurements.crosslink import predict_range, predict_range_rate
from liaison_cli.measurements.simulate import Observable, ObservableSpec

SPECS = {
    "range": ObservableSpec(initiator=1, transponder=0, observable=Observable.RANGE),
    "range_rate": ObservableSpec(initiator=1, transponder=0, observable=Observable.RANGE_RATE),
}


def _arc(system, states_si, t_s, kinds=("range",), sigma=1.0) -> ObservationArc:
    K = t_s.size - 1
    return linearise_along_truth(
        system,
        states_si,
        t_s,
        spacecraft=("A", "B"),
        observable_names=tuple(f"A-B.{k}" for k in kinds),
        specs=[SPECS[k] for k in kinds],
        sigma=np.full((K, len(kinds)), sigma),
        available=np.ones((K, len(kinds)), dtype=bool),
        prior_sigma=np.tile([1e3] * 3 + [1e-2] * 3, 2),
    )


# ---------------------------------------------------------------------------------------------
# Two-body problem: the orientation of the pair of orbits is unobservable
# ---------------------------------------------------------------------------------------------


def _two_body_states(system: CrtbpSystem) -> np.ndarray:
    """Two inclined, eccentric orbits about the big primary, rotating frame, SI."""
    mu = system.mass_ratio
    orbits = [
        KeplerianElements(
            semi_major_axis_m=0.10,
            eccentricity=0.20,
            inclination_rad=0.5,
            raan_rad=0.3,
            argument_of_periapsis_rad=1.0,
            true_anomaly_rad=0.2,
        ),
        KeplerianElements(
            semi_major_axis_m=0.16,
            eccentricity=0.10,
            inclination_rad=1.1,
            raan_rad=2.0,
            argument_of_periapsis_rad=-0.4,
            true_anomaly_rad=2.5,
        ),
    ]
    states_nd = []
    for elements in orbits:
        # nondimensional elements with GM = 1 - mu: the primary's GM in CRTBP units
        x_in = keplerian_to_cartesian(elements, 1.0 - mu)
        r, v_in = x_in[:3], x_in[3:]
        v_rot = v_in - np.cross([0.0, 0.0, 1.0], r)  # frames coincide at t = 0
        states_nd.append(np.concatenate([r + [-mu, 0.0, 0.0], v_rot]))
    return system.units.state_to_si(np.array(states_nd))


def _rotation_generators(states_nd: np.ndarray, mass_ratio: float) -> np.ndarray:
    """``(3, 12)``: the initial-state perturbations of a rigid rotation of both spacecraft."""
    gens = []
    z = np.array([0.0, 0.0, 1.0])
    for a in np.eye(3):
        g = []
        for x in states_nd:
            r = x[:3] - [-mass_ratio, 0.0, 0.0]
            v = x[3:]
            g.append(np.concatenate([np.cross(a, r), np.cross(a, v) + np.cross(np.cross(a, z), r)]))
        gens.append(np.concatenate(g))
    return np.array(gens)


@pytest.mark.parametrize("kind", ["range", "range_rate"])
def test_two_body_gramian_has_the_orbit_orientation_null_space(kind):
    """With the Moon's mass -> 0 (mass_ratio = 1e-12), both spacecraft move on Kepler orbits
    about the Earth, and the Gramian loses exactly three ranks: the orientation of the pair.

    Derivation. In inertial axes the two-body problem is invariant under every rotation
    ``R`` about the primary, and so is the inter-satellite range ``|r_1 - r_2|`` (and its rate,
    the derivative of an invariant function of time). Rotating both initial states by ``R``
    gives trajectories with the same measurements forever: three directions (the axes of
    ``SO(3)``) the data cannot see. In the rotating frame (unit rate about z; it coincides
    with the inertial one at t = 0, where ``v_in = v + z x r``), the infinitesimal rotation
    about the unit axis ``a`` changes an initial state by

        dr = a x r,    dv = a x v_in - z x (a x r) = a x v + (a x z) x r

    (Jacobi identity), with ``r`` from the primary and ``v`` the rotating-frame velocity; for
    ``a = z`` it is the plain rotation ``(z x r, z x v)``, the symmetry that survives in the
    rotating frame of the CRTBP. The Moon's gravity (any mass_ratio > 0) breaks all three, which
    is the LiAISON argument of the paper's section "Autonomous Radiometric Navigation".
    """
    system = CrtbpSystem(mass_ratio=1e-12, units=CrtbpSystem.earth_moon().units)
    x0 = _two_body_states(system)
    t_s = np.arange(0.0, 2 * 86400.0 + 1.0, 600.0)
    arc = _arc(system, x0, t_s, kinds=(kind,))
    m = observability_metrics(arc, Normalisation.NONDIMENSIONAL)
    s = m.singular_values
    # three singular values at the noise floor, nine far above it (Gramian = O^T O)
    assert np.all(s[-3:] / s[0] < 1e-25)  # about 1e-32: rounding of O's 1e-16
    assert s[-4] / s[0] > 1e-9
    # the null space is spanned by the three rotation generators (nondimensional states)
    gens = _rotation_generators(system.units.state_from_si(x0), system.mass_ratio)
    null = m.right_singular_vectors[:, -3:]
    for g in gens:
        g = g / np.linalg.norm(g)
        assert np.linalg.norm(g - null @ (null.T @ g)) < 1e-9
    # and each generator is (numerically) invisible: its measurement sensitivity vanishes
    O = observability_matrix(arc, Normalisation.NONDIMENSIONAL)
    for g in gens:
        assert np.linalg.norm(O @ g) < 1e-12 * np.linalg.norm(O, 2) * np.linalg.norm(g)


def test_the_moons_gravity_makes_the_same_orbits_fully_observable():
    """The same initial states with the Earth-Moon mass ratio: rank 12 (paper: LiAISON works
    because the gravity field is asymmetric)."""
    weak = CrtbpSystem(mass_ratio=1e-12, units=CrtbpSystem.earth_moon().units)
    x0 = _two_body_states(weak)
    t_s = np.arange(0.0, 2 * 86400.0 + 1.0, 600.0)
    s_weak = observability_metrics(_arc(weak, x0, t_s)).singular_values
    s_full = observability_metrics(_arc(CrtbpSystem.earth_moon(), x0, t_s)).singular_values
    assert s_weak[-1] / s_weak[0] < 1e-25
    assert s_full[-1] / s_full[0] > 1e10 * s_weak[-1] / s_weak[0]


# ---------------------------------------------------------------------------------------------
# The STMs against finite differences of h(x0)
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["range", "range_rate"])
def test_gramian_from_stms_equals_finite_differences_on_a_short_arc(earth_moon, paper_states, kind):
    """``N`` from the propagator's STMs against ``N`` from central differences of the measurement
    at each epoch with respect to the initial states (6 h, 15 min spacing, paper orbits)."""
    units = earth_moon.units
    x0 = units.state_to_si(paper_states)
    t_s = np.arange(0.0, 6 * 3600.0 + 1.0, 900.0)
    arc = _arc(earth_moon, x0, t_s, kinds=(kind,))
    predict = predict_range if kind == "range" else predict_range_rate
    # perturb each nondimensional component by +-h: the 12 perturbed states of each spacecraft
    h = 1e-7  # 38 m and 0.1 mm/s: truncation and rounding both below 1e-7 relative
    steps = np.concatenate([np.eye(6), -np.eye(6)]) * h * units.state_scale
    perturbed = x0[:, None, :] + steps[None]  # (2, 12, 6)
    prop = propagate(earth_moon, perturbed, t_s).states[:, :, 1:]  # (2, 12, K, 6)
    nominal = propagate(earth_moon, x0, t_s).states[:, 1:]  # (2, K, 6)
    O_fd = np.zeros((t_s.size - 1, 12))
    for s in range(2):
        for c in range(6):
            plus, minus = nominal.copy(), nominal.copy()
            plus[s], minus[s] = prop[s, c], prop[s, 6 + c]
            # spec: initiator 1 (B), transponder 0 (A)
            dh = predict(plus[1], plus[0]).value - predict(minus[1], minus[0]).value
            O_fd[:, 6 * s + c] = dh / (2 * h * units.state_scale[c])
    y_unit = units.length_m if kind == "range" else units.velocity_m_s
    O_fd *= np.tile(units.state_scale, 2) / y_unit  # nondimensional, as the Gramian below
    N_fd = O_fd.T @ O_fd
    N = gramian(arc, Normalisation.NONDIMENSIONAL)
    np.testing.assert_allclose(N, N_fd, rtol=0, atol=1e-6 * np.abs(N).max())
    # the singular values the differences resolve (above 1e-13 of the largest; a 6 h arc is
    # nearly singular) agree too
    s, s_fd = (np.linalg.svd(M, compute_uv=False) for M in (N, N_fd))
    resolved = s > 1e-13 * s[0]
    assert resolved.sum() >= 7
    np.testing.assert_allclose(s[resolved], s_fd[resolved], rtol=1e-3)


# ---------------------------------------------------------------------------------------------
# Ranking rule, normalisations, local Gramian
# ---------------------------------------------------------------------------------------------


def test_ranking_follows_the_singular_vector_each_state_lies_along():
    names = ["a", "b", "c"]
    # columns = singular vectors, largest singular value first
    V = np.array(
        [
            [0.1, 0.9, 0.42],  # a lies along vector 2
            [0.98, 0.1, 0.17],  # b along vector 1
            [0.15, 0.42, 0.89],  # c along vector 3
        ]
    )
    assert rank_states(V, names) == ("b", "a", "c")
    # two states along one vector: the larger component first; every state appears once
    V2 = np.array([[0.8, 0.6, 0.0], [0.6, -0.8, 0.0], [0.7, 0.0, 0.71]])
    assert rank_states(V2, names) == ("a", "b", "c")


def test_noise_weighting_divides_a_constant_sigma_out_of_the_si_gramian(earth_moon, paper_states):
    x0 = earth_moon.units.state_to_si(paper_states)
    arc = _arc(earth_moon, x0, np.arange(0.0, 86400.0 + 1.0, 600.0), sigma=3.0)
    si = observability_metrics(arc, Normalisation.SI)
    weighted = observability_metrics(arc, Normalisation.NOISE_WEIGHTED)
    # the smallest singular values carry eps * cond(O) ~ 1e-6 relative rounding
    np.testing.assert_allclose(weighted.singular_values, si.singular_values / 9.0, rtol=1e-6)
    assert weighted.condition_number == pytest.approx(si.condition_number, rel=1e-5)
    assert weighted.ranking == si.ranking


def test_nondimensional_gramian_is_the_si_one_in_crtbp_units(earth_moon, paper_states):
    """``N_nd = S N_si S / L^2`` with ``S = diag(L, L, L, V, V, V)`` (frames.CanonicalUnits)."""
    units = earth_moon.units
    arc = _arc(earth_moon, units.state_to_si(paper_states), np.arange(0.0, 43200.0 + 1, 600.0))
    S = np.tile(units.state_scale, 2)
    expected = gramian(arc, Normalisation.SI) * np.outer(S, S) / units.length_m**2
    np.testing.assert_allclose(gramian(arc, Normalisation.NONDIMENSIONAL), expected, rtol=1e-12)


def test_a_window_spanning_the_arc_is_the_whole_arc_gramian(earth_moon, paper_states):
    t_s = np.arange(0.0, 86400.0 + 1.0, 600.0)
    arc = _arc(earth_moon, earth_moon.units.state_to_si(paper_states), t_s)
    local = local_observability(arc, window_s=86400.0, step_s=3600.0)
    whole = observability_metrics(arc)
    assert local.t_start_s.tolist() == [0.0]
    assert local.n_measurements.tolist() == [whole.n_measurements]
    np.testing.assert_allclose(local.singular_values[0], whole.singular_values, rtol=1e-9)


def test_local_gramian_is_referred_to_the_window_start(earth_moon, paper_states):
    """A window starting at t_i has ``Phi(t_k, t_i)``: the same as a new arc started at t_i."""
    units = earth_moon.units
    t_s = np.arange(0.0, 2 * 86400.0 + 1.0, 600.0)
    x0 = units.state_to_si(paper_states)
    arc = _arc(earth_moon, x0, t_s)
    local = local_observability(arc, window_s=86400.0, step_s=86400.0)
    assert local.t_start_s.tolist() == [0.0, 86400.0]
    i = int(np.searchsorted(t_s, 86400.0))
    restarted = _arc(earth_moon, arc.states[:, i], t_s[i:] - t_s[i])
    np.testing.assert_allclose(
        local.singular_values[1], observability_metrics(restarted).singular_values, rtol=1e-6
    )


def test_window_longer_than_the_arc_is_refused(earth_moon, paper_states):
    arc = _arc(earth_moon, earth_moon.units.state_to_si(paper_states), np.arange(0, 3601, 600.0))
    with pytest.raises(ValueError, match="longer than the arc"):
        local_observability(arc, window_s=7200.0, step_s=600.0)


def test_unavailable_measurements_are_left_out(earth_moon, paper_states):
    t_s = np.arange(0.0, 43200.0 + 1.0, 600.0)
    arc = _arc(earth_moon, earth_moon.units.state_to_si(paper_states), t_s)
    available = arc.available.copy()
    available[::2] = False
    thinned = dataclasses.replace(arc, available=available)
    assert observability_metrics(thinned).n_measurements == int(available.sum())
    O = observability_matrix(thinned)
    np.testing.assert_allclose(O, observability_matrix(arc)[1::2], rtol=0, atol=0)
