"""The link survey of an assembled scenario: propagate its spacecraft on a grid and give, for each
crosslink, its distance range, occultation gaps, both legs' budgets and every sigma.

`survey_links` returns records of arrays (for a notebook); `survey_record` turns them into
plain JSON-ready data, which ``liaison linkbudget`` prints as tables or JSON.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from liaison_cli.dynamics.fleet import propagate_fleet
from liaison_cli.errors import InputError
from liaison_cli.measurements.link_budget import LegBudget, LinkLeg
from liaison_cli.measurements.link_model import (
    Crosslink,
    LinkEvaluation,
    chip_rate_bias_integration_time_s,
    chip_rate_hz,
    evaluate_link,
)
from liaison_cli.measurements.observables import Observable
from liaison_cli.measurements.visibility import (
    LinkGeometry,
    blocked_intervals_s,
    body_spheres,
    link_geometry,
)
from liaison_cli.scenario.assemble import Simulation

#: Spacing of the survey's propagation grid, s: fine enough that the sampled distance
#: extremes and gap edges, refined between samples (visibility.py), are good to metres and
#: seconds.
SURVEY_STEP_S = 60.0
#: Most epochs of a survey's grid: a longer arc is surveyed at a wider step (a year at 60 s is
#: 525,601 epochs; 100 years would be 53 million).
MAX_SURVEY_POINTS = 1_000_000


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkSurvey:
    """One crosslink over the scenario's arc.

    Attributes
    ----------
    link : Crosslink
        The link.
    geometry : LinkGeometry
        Distance along the arc, its extremes, and the occultation gaps.
    distance_m : float
        Where `at_distance` is evaluated, m: the arc's largest distance (the worst case), or
        the distance asked for.
    distance_given : bool
        True when ``distance_m`` was asked for rather than the worst case.
    at_distance, at_min, at_max : LinkEvaluation
        Budgets and sigmas at ``distance_m`` and at the arc's smallest and largest distance.
    """

    link: Crosslink
    geometry: LinkGeometry
    distance_m: float
    distance_given: bool
    at_distance: LinkEvaluation
    at_min: LinkEvaluation
    at_max: LinkEvaluation


def survey_grid_s(t_end_s: float, step_s: float = SURVEY_STEP_S) -> np.ndarray:
    """Return ``(n_times,)`` times from 0 to ``t_end_s`` inclusive, at most ``step_s`` apart, s."""
    if not (t_end_s > 0.0 and step_s > 0.0):
        raise InputError(f"t_end_s and step_s must be positive, got {t_end_s!r}, {step_s!r}")
    return np.linspace(0.0, t_end_s, int(np.ceil(t_end_s / step_s - 1e-9)) + 1)


def survey_links(
    simulation: Simulation, *, distance_m: float | None = None, step_s: float = SURVEY_STEP_S
) -> tuple[LinkSurvey, ...]:
    """Return the survey of every link of ``simulation`` over ``[0, t_end_s]``.

    Parameters
    ----------
    simulation : Simulation
        The assembled scenario.
    distance_m : float or None
        Distance at which to evaluate budgets and sigmas, m; None for each link's worst case,
        the largest distance of the arc (the paper's Table radioparam approach).
    step_s : float
        Spacing of the propagation grid, s.

    Notes
    -----
    All spacecraft are propagated together through dynamics.propagate in the frame of the
    scenario's dynamics, which also place the occulting bodies along the arc
    (``Dynamics.body_position_m``; fixed in the CRTBP's rotating frame).
    """
    if not simulation.links:
        return ()
    if distance_m is not None and not (np.isfinite(distance_m) and distance_m > 0.0):
        raise InputError(f"distance_m must be a positive distance (m), got {distance_m!r}")
    system = simulation.dynamics
    step_s = max(step_s, simulation.t_end_s / MAX_SURVEY_POINTS)  # the record states the step
    t_s = survey_grid_s(simulation.t_end_s, step_s)
    initial_states_si = system.units.state_to_si(
        np.stack([sc.state_rot_nd for sc in simulation.spacecraft])
    )
    states_si = propagate_fleet(system, initial_states_si, t_s).states  # (n_spacecraft, n_times, 6)
    surveys = []
    for link in simulation.links:
        spheres = body_spheres(system, link.occultation_bodies, t_s)
        r_a_m = states_si[simulation.spacecraft_index(link.initiator), :, :3]
        r_b_m = states_si[simulation.spacecraft_index(link.transponder), :, :3]
        geometry = link_geometry(t_s, r_a_m, r_b_m, spheres)
        extremes = geometry.distance_range
        evaluated_m = extremes.max_m if distance_m is None else float(distance_m)
        surveys.append(
            LinkSurvey(
                link=link,
                geometry=geometry,
                distance_m=evaluated_m,
                distance_given=distance_m is not None,
                at_distance=evaluate_link(link, evaluated_m),
                at_min=evaluate_link(link, extremes.min_m),
                at_max=evaluate_link(link, extremes.max_m),
            )
        )
    return tuple(surveys)


def survey_record(simulation: Simulation, surveys: tuple[LinkSurvey, ...]) -> dict[str, Any]:
    """Return the surveys as plain JSON-ready data (floats, strings, lists), SI units.

    Each link's ``distance_m`` is where its sigmas and ``legs`` are evaluated; ``legs_at_min``
    and ``legs_at_max`` are the budgets at the arc's distance extremes; ``models`` names the
    combination rule of each error model and the values behind it.
    """
    step_s = float(surveys[0].geometry.t_s[1] - surveys[0].geometry.t_s[0]) if surveys else None
    return {
        "duration_s": simulation.t_end_s,
        "grid_step_s": step_s,
        "links": [_link_record(survey) for survey in surveys],
    }


def _link_record(survey: LinkSurvey) -> dict[str, Any]:
    link, extremes = survey.link, survey.geometry.distance_range
    at = survey.at_distance
    gaps_s = blocked_intervals_s(survey.geometry.occultations)
    return {
        "name": link.name,
        "initiator": link.initiator,
        "transponder": link.transponder,
        "measurements": [observable.value for observable in link.measurements],
        "ranging_method": link.ranging_method.value,
        "noise_distance": link.noise_distance.value,
        "noise_from": link.noise_from.value,
        "distance_m": survey.distance_m,
        "distance_source": "given" if survey.distance_given else "worst_case",
        "distance_min_m": extremes.min_m,
        "distance_min_t_s": extremes.t_min_s,
        "distance_max_m": extremes.max_m,
        "distance_max_t_s": extremes.t_max_s,
        "pn_range_sigma_m": float(at.pn_range_sigma_m),
        "time_derived_range_sigma_m": float(at.time_derived_range_sigma_m),
        "range_rate_sigma_m_s": float(at.range_rate_sigma_m_s),
        "chip_rate_bias_m": at.chip_rate_bias_m,
        "sigma_range_m": (
            float(at.sigma_range_m) if Observable.RANGE in link.measurements else None
        ),
        "sigma_range_rate_m_s": (
            float(at.sigma_range_rate_m_s) if Observable.RANGE_RATE in link.measurements else None
        ),
        "sigma_range_given": link.given_sigma_range_m is not None,
        "given_sigma_range_m": link.given_sigma_range_m,
        "given_sigma_range_rate_m_s": link.given_sigma_range_rate_m_s,
        "sigma_range_rate_given": link.given_sigma_range_rate_m_s is not None,
        "bias_range_m": link.bias_range_m,
        "bias_range_rate_m_s": link.bias_range_rate_m_s,
        "occultation_bodies": [body.value for body in link.occultation_bodies],
        "occultation_gaps_s": [list(gap) for gap in gaps_s],
        "occultations": [
            {"body": g.body, "start_s": g.start_s, "stop_s": g.stop_s, "duration_s": g.duration_s}
            for g in survey.geometry.occultations
        ],
        "legs": _legs(link, at),
        "legs_at_min": _legs(link, survey.at_min),
        "legs_at_max": _legs(link, survey.at_max),
        "sigmas_at_min": _sigmas(survey.at_min),
        "sigmas_at_max": _sigmas(survey.at_max),
        "models": _models(link),
    }


def _legs(link: Crosslink, evaluation: LinkEvaluation) -> dict[str, dict[str, float]]:
    """Each leg's budget; empty for a link without budget (given sigmas)."""
    if not link.has_budget:
        return {}
    return {
        "uplink": _leg(link.uplink, evaluation.uplink),
        "downlink": _leg(link.downlink, evaluation.downlink),
    }


def _leg(leg: LinkLeg, budget: LegBudget) -> dict[str, float]:
    return {
        "distance_m": float(budget.distance_m),
        "carrier_hz": leg.carrier_hz,
        "eirp_dbw": float(budget.eirp_dbw),
        "path_loss_db": float(budget.path_loss_db),
        "rx_g_over_t_db_k": leg.rx_g_over_t_db_k,
        "c_n0_dbhz": float(budget.c_n0_dbhz),
        "data_rate_bps": leg.data_rate_bps,
        "eb_n0_db": float(budget.eb_n0_db),
        "required_eb_n0_db": leg.required_eb_n0_db,
        "margin_db": float(budget.margin_db),
    }


def _sigmas(evaluation: LinkEvaluation) -> dict[str, float]:
    return {
        "distance_m": float(evaluation.distance_m),
        "pn_range_sigma_m": float(evaluation.pn_range_sigma_m),
        "time_derived_range_sigma_m": float(evaluation.time_derived_range_sigma_m),
        "range_rate_sigma_m_s": float(evaluation.range_rate_sigma_m_s),
        "chip_rate_bias_m": evaluation.chip_rate_bias_m,
    }


def _models(link: Crosslink) -> dict[str, dict[str, Any]]:
    pn, td, doppler = link.pn_ranging, link.time_derived_ranging, link.doppler
    return {
        "pn": {
            "combination": pn.combination.value,
            "reference_distance_m": pn.reference_distance_m,
            "range_clock_hz": pn.range_clock_hz,
        },
        "time_derived": {
            "combination": td.combination.value,
            "reference_distance_m": td.reference_distance_m,
        },
        "doppler": {
            "combination": doppler.combination.value,
            "reference_distance_m": doppler.reference_distance_m,
            "count_time_s": doppler.count_time_s,
            "downlink_loop_snr_db": doppler.downlink_loop_snr_db,
            "downlink_carrier_hz": doppler.downlink_carrier_hz,
        },
        "chip_rate_bias": {
            "chip_rate_offset_hz": pn.chip_rate_offset_hz,
            "chip_rate_hz": chip_rate_hz(pn),
            "integration_time_s": chip_rate_bias_integration_time_s(pn),
        },
    }
