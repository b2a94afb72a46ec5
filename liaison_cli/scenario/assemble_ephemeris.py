"""Scenario -> the ephemeris model and its initial states (docs/design/ephemeris.md,
"Scenarios"). Kept apart from assemble.py, which it serves: building the model reads the
ephemeris (a missing or non-SPK ``.bsp``, an epoch outside the coverage: each a located
issue), and the states are resolved in its Earth-centred inertial frame (GCRF axes).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from liaison_cli.campaign.setup import BiasStrategy
from liaison_cli.dynamics.ephemeris import EphemerisSystem, SpacecraftSurface
from liaison_cli.dynamics.model import Dynamics
from liaison_cli.errors import EphemerisError, LiaisonError, ScenarioError
from liaison_cli.frames import Primary, keplerian_to_cartesian
from liaison_cli.scenario.model import (
    CartesianState,
    HaloState,
    InitialState,
    KeplerianState,
    OemTrajectory,
    RotatingState,
    Scenario,
)
from liaison_cli.scenario.oem_truth import initial_state_si

#: Patch points per halo revolution when a ``halo`` state is corrected into a quasi-halo.
QUASI_HALO_PATCHES_PER_REVOLUTION = 8


def epoch_key(scenario: Scenario) -> str:
    """The key the scenario's epoch was given at."""
    return "epoch_tdb" if scenario.epoch_tdb is not None else "epoch_utc"


def ephemeris_source(scenario: Scenario) -> str:
    """``de405`` / ``de421``, or the SPK path resolved against the scenario's folder."""
    name = scenario.dynamics.ephemeris
    if not name.lower().endswith(".bsp"):
        return name
    path = Path(name).expanduser()
    if not path.is_absolute() and scenario.source_path is not None:
        path = Path(scenario.source_path).parent / path
    return str(path)


def build_ephemeris(scenario: Scenario) -> EphemerisSystem:
    """Return the scenario's ephemeris model over ``[0, duration_s]``, one SRP surface per
    spacecraft (``EphemerisSystem.for_fleet``).

    Raises
    ------
    ScenarioError
        At ``dynamics.ephemeris`` for a kernel that is missing, not an SPK, or lacks a body;
        at the epoch's key for an arc outside the ephemeris' coverage (the message names it).
    """
    settings = scenario.dynamics
    surfaces = tuple(
        None
        if sc.surface is None
        else SpacecraftSurface(
            reflectivity=sc.surface.reflectivity,
            area_m2=sc.surface.srp_area_m2,
            mass_kg=sc.surface.mass_kg,
        )
        for sc in scenario.spacecraft
    )
    try:
        system = EphemerisSystem.create(
            ephemeris_source(scenario),
            epoch_tdb_jd=scenario.epoch.tdb_jd,
            span_s=(0.0, scenario.duration_s),
            solar_radiation_pressure=settings.solar_radiation_pressure,
            shadow=settings.shadow,
            spacecraft=surfaces[0],
            gm_overrides_m3_s2=dict(settings.gm_overrides_m3_s2),
        )
    except EphemerisError as exc:
        text = str(exc)
        if "coverage" in text:
            key, expected = epoch_key(scenario), "an arc inside the ephemeris' coverage"
        else:
            key, expected = "dynamics.ephemeris", "a readable JPL ephemeris (an SPK .bsp kernel)"
        raise ScenarioError([scenario.issue(key, expected, text)]) from exc
    return system.for_fleet(surfaces)


def filter_dynamics(scenario: Scenario, truth: Dynamics) -> Dynamics | None:
    """The filter's model: None (the truth's) without ``filter.dynamics``; else the truth's
    ephemeris model with it applied: SRP switched, another shadow, every Cr scaled by
    ``reflectivity_scale`` (docs/design/ephemeris.md, "The filter's model").

    Raises
    ------
    ScenarioError
        At ``filter.dynamics`` for a model other than the ephemeris.
    """
    given = dict(scenario.campaign.filter.dynamics_overrides)
    if not given:
        return None
    if not isinstance(truth, EphemerisSystem):
        raise ScenarioError(
            [
                scenario.issue(
                    "filter.dynamics",
                    "filter.dynamics with dynamics.model: ephemeris (the keys change its SRP)",
                    f"dynamics.model: {truth.model}",
                )
            ]
        )
    if not given.keys() - _CR_KEYS:  # only how Cr is treated: the truth's model
        return None
    fleet = truth.fleet
    if "reflectivity_scale" in given:
        k = float(given["reflectivity_scale"])
        fleet = tuple(
            None if s is None else dataclasses.replace(s, reflectivity=k * s.reflectivity)
            for s in fleet
        )
    srp = given.get("solar_radiation_pressure", truth.solar_radiation_pressure)
    if srp and any(s is None for s in fleet):
        raise ScenarioError(
            [
                scenario.issue(
                    "filter.dynamics.solar_radiation_pressure",
                    "every spacecraft's mass_kg, srp_area_m2 and reflectivity (the filter's "
                    "model has SRP)",
                    "a spacecraft without them",
                )
            ]
        )
    return dataclasses.replace(
        truth, solar_radiation_pressure=srp, shadow=given.get("shadow", truth.shadow), fleet=fleet
    )


_CR_KEYS = {"reflectivity_strategy", "sigma_reflectivity"}
#: ``filter.dynamics.sigma_reflectivity`` by default (not from the paper: our choice, about a
#: tenth of a typical Cr; docs/design/filters.md, "Dynamic parameters").
DEFAULT_SIGMA_REFLECTIVITY = 0.1


def reflectivity_settings(scenario: Scenario) -> dict[str, Any]:
    """``FilterSettings``' ``reflectivity_strategy`` and ``reflectivity_sigma`` from
    ``filter.dynamics`` (neglected, 0.1 by default).

    Raises
    ------
    ScenarioError
        At ``filter.dynamics.reflectivity_strategy`` for an estimated or considered Cr without
        the ephemeris model, with the filter's SRP off, or with a spacecraft's truth from an
        OEM.
    """
    given = dict(scenario.campaign.filter.dynamics_overrides)
    strategy = BiasStrategy(given.get("reflectivity_strategy", "neglected"))
    truth_srp = getattr(scenario.dynamics, "solar_radiation_pressure", False)
    srp = given.get("solar_radiation_pressure", truth_srp)
    if strategy is not BiasStrategy.NEGLECTED and not (
        scenario.dynamics.model == "ephemeris" and srp
    ):
        got = (
            f"dynamics.model: {scenario.dynamics.model}"
            if scenario.dynamics.model != "ephemeris"
            else "solar_radiation_pressure: false in the filter's model"
        )
        key = "filter.dynamics.reflectivity_strategy"
        expected = "a filter model with solar radiation pressure (Cr acts only through it)"
        raise ScenarioError([scenario.issue(key, expected, got)])
    given_truth = [
        sc.name for sc in scenario.spacecraft if isinstance(sc.initial_state, OemTrajectory)
    ]
    if strategy is not BiasStrategy.NEGLECTED and given_truth:
        raise ScenarioError(
            [
                scenario.issue(
                    "filter.dynamics.reflectivity_strategy",
                    "spacecraft whose truth liaison propagates (a Cr parameter's error needs "
                    "the true Cr, which an OEM truth does not give)",
                    f"an OEM truth for {', '.join(given_truth)}",
                )
            ]
        )
    return {
        "reflectivity_strategy": strategy,
        "reflectivity_sigma": float(given.get("sigma_reflectivity", DEFAULT_SIGMA_REFLECTIVITY)),
    }


def model_record(system: Dynamics) -> dict[str, Any]:
    """The model's constants for ``resolved_parameters`` (the CRTBP's mass ratio; the
    ephemeris' name, epoch, GMs, SRP and shadow)."""
    if not isinstance(system, EphemerisSystem):
        return {"mass_ratio": system.mass_ratio}
    return {
        "ephemeris": system.ephemeris_name,
        "epoch_tdb_jd": list(system.epoch_tdb_jd),
        "gm_earth_m3_s2": system.gm_earth_m3_s2,
        "gm_moon_m3_s2": system.gm_moon_m3_s2,
        "gm_sun_m3_s2": system.gm_sun_m3_s2,
        "solar_radiation_pressure": system.solar_radiation_pressure,
        "shadow": system.shadow,
        "frame_axes": "GCRF (the JPL ephemeris' ICRF axes)",
        "spacecraft_surfaces": [
            None
            if s is None
            else {"reflectivity": s.reflectivity, "srp_area_m2": s.area_m2, "mass_kg": s.mass_kg}
            for s in system.fleet
        ],
    }


def resolve_ephemeris_state(
    source: InitialState,
    system: EphemerisSystem,
    scenario: Scenario,
    path: str,
    halos: dict,
    index: int,
) -> np.ndarray:
    """Return the ``(6,)`` geocentric state (m, m/s, GCRF axes) at the epoch of an initial
    state: Cartesian or Kepler elements about the Earth or the ephemeris' Moon (elements in
    the ephemeris' axes: the paper's LPF table), a rotating state mapped through the
    instantaneous Earth-Moon frame at the epoch, or a halo corrected into a quasi-halo over
    the scenario's arc (dynamics/quasi_halo.py; tens of seconds: a scenario may carry the
    corrected state as ``cartesian`` instead), or an OEM trajectory's state at t = 0 (its
    EME2000 state rotated by the frame bias)."""
    moon = system.body_states_m(np.array([0.0]))[0, 0]
    match source:
        case CartesianState():
            state = np.array(source.state_si, dtype=float)
            return state + (moon if source.central_body is Primary.MOON else 0.0)
        case KeplerianState():
            state = keplerian_to_cartesian(source.elements, source.gm_m3_s2)
            return state + (moon if source.central_body is Primary.MOON else 0.0)
        case RotatingState():
            return system.em_synodic_to_geocentric(np.array(source.state_rot_nd, dtype=float))
        case HaloState():
            key = (source, index if system.solar_radiation_pressure else -1)
            if key not in halos:
                halos[key] = _quasi_halo(source, system.for_spacecraft(index), scenario, path)
            return halos[key].copy()
        case OemTrajectory():  # `trajectory:`: the OEM at t = 0 in GCRF (scenario/oem_truth.py)
            key = path.replace("initial_state", "trajectory")
            return initial_state_si(source, system, scenario, key)
    raise TypeError(f"unknown initial state {source!r}")  # pragma: no cover


def _quasi_halo(
    source: HaloState, system: EphemerisSystem, scenario: Scenario, path: str
) -> np.ndarray:
    """The CRTBP halo (Earth-Moon, the paper's constants) mapped to the epoch and corrected by
    multiple shooting over the scenario's arc; its first patch state."""
    from liaison_cli.dynamics.crtbp import CrtbpSystem
    from liaison_cli.dynamics.halo import design_halo
    from liaison_cli.dynamics.quasi_halo import correct_quasi_halo, quasi_halo_guess

    crtbp = CrtbpSystem.earth_moon()
    z = None if source.z_amplitude_m is None else source.z_amplitude_m / crtbp.units.length_m
    try:
        halo = design_halo(
            crtbp, point=source.point, family=source.family, jacobi=source.jacobi, z_amplitude_nd=z
        )
        t, guess = quasi_halo_guess(
            system,
            crtbp,
            halo,
            days=scenario.duration_s / 86400.0,
            patches_per_revolution=QUASI_HALO_PATCHES_PER_REVOLUTION,
        )
        return correct_quasi_halo(system, t, guess).states_m[0]
    except LiaisonError as exc:
        key = "jacobi" if source.jacobi is not None else "z_amplitude_m"
        expected = f"a {source.point} {source.family} halo the quasi-halo corrector reaches"
        raise ScenarioError([scenario.issue(f"{path}.{key}", expected, str(exc))]) from exc
