"""The observability study of a campaign's geometry: Gramian metrics (all observables, and each
alone), local observability over sliding windows, the posterior CRLB with the observation
effectiveness, and the recommended tracking windows for a daily budget.

Everything is computed along the campaign's truth with the one propagator's STMs
(monte_carlo.observation_arc); no Monte Carlo run is needed. docs/design/observability.md
defines each quantity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from liaison_cli.analysis.crlb import CrlbResult, posterior_crlb
from liaison_cli.analysis.effectiveness import (
    ObservationEffectiveness,
    TrackingPlan,
    observation_effectiveness,
    recommend_tracking_windows,
)
from liaison_cli.analysis.observability import (
    LocalObservability,
    Normalisation,
    ObservabilityMetrics,
    local_observability,
    observability_metrics,
)
from liaison_cli.campaign.monte_carlo import (
    CrlbPrior,
    bound_model,
    observation_arc,
    prepare_campaign,
)
from liaison_cli.campaign.result import CampaignWarning, ObservableAvailability
from liaison_cli.campaign.setup import (
    CampaignSetup,
)


@dataclass(frozen=True, slots=True, kw_only=True)
class ObservabilityStudy:
    """What ``liaison observability`` computes; results/observability_file.py writes it as
    ``observability/``.

    Attributes
    ----------
    scenario_name : str
    spacecraft, state_names, state_units, observable_names : tuple[str, ...]
    normalisation : Normalisation
    metrics : ObservabilityMetrics
        The Gramian of every available measurement over the arc (paper eq. "Neqn").
    metrics_by_observable : dict[str, ObservabilityMetrics]
        The same for each observable alone (only when there are several).
    local : LocalObservability
        Sliding-window Gramian metrics.
    crlb : CrlbResult
        Posterior CRLB with continuous tracking (all available measurements).
    crlb_prior : CrlbPrior
        The covariance the bound and the effectiveness start from.
    effectiveness : ObservationEffectiveness
        Observation effectiveness of the continuous-tracking recursion.
    tracking : TrackingPlan | None
        Recommended daily windows, when a tracking budget was given.
    availability : dict[str, ObservableAvailability]
        Per observable, the measurements taken and lost to tracking windows, occultation and
        link closure (campaign.availability.availability_summary).
    warnings : tuple[CampaignWarning, ...]
        Regions left and impacts along the truth (campaign/regions.py).
    """

    scenario_name: str
    spacecraft: tuple[str, ...]
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    observable_names: tuple[str, ...]
    normalisation: Normalisation
    metrics: ObservabilityMetrics
    metrics_by_observable: dict[str, ObservabilityMetrics]
    local: LocalObservability
    crlb: CrlbResult
    crlb_prior: CrlbPrior
    effectiveness: ObservationEffectiveness
    tracking: TrackingPlan | None
    availability: dict[str, ObservableAvailability] = field(default_factory=dict)
    warnings: tuple[CampaignWarning, ...] = ()


def study_observability(
    setup: CampaignSetup,
    *,
    normalisation: Normalisation = Normalisation.NONDIMENSIONAL,
    window_s: float = 86_400.0,
    window_step_s: float = 3_600.0,
    tracking_budget_s: float | None = 14_400.0,
    tracking_step_s: float = 600.0,
    crlb_prior: CrlbPrior = CrlbPrior.FILTER,
) -> ObservabilityStudy:
    """Return the observability study of a campaign (module docstring).

    Parameters
    ----------
    setup
        The campaign (scenario.assemble.assemble_campaign); its truth, measurement schedule,
        noise, a-priori covariance, process noise and bias handling are used.
    normalisation
        Scaling of the Gramian metrics (analysis/observability.py).
    window_s, window_step_s
        Sliding-window length and the spacing of window starts, s.
    tracking_budget_s
        Tracking time per day for the recommended windows, s; None for no plan.
    tracking_step_s
        Spacing of candidate window starts, s.
    crlb_prior
        Start of the bound: the filter's a-priori covariance (default: the effectiveness is
        then that of the filter's own covariance) or the Monte Carlo initial-error one.

    Raises
    ------
    InputError
        When no observable is measured at any epoch (campaign.monte_carlo.prepare_campaign).
    """
    # One run: the truth, sigmas and availability; its simulated noise is not used.
    inputs = prepare_campaign(setup, n_runs=1, seed=setup.monte_carlo.seed)
    arc = observation_arc(setup, inputs)
    metrics = observability_metrics(arc, normalisation)
    by_observable = {}
    if len(arc.observable_names) > 1:
        by_observable = {
            name: observability_metrics(arc, normalisation, observables=[j])
            for j, name in enumerate(arc.observable_names)
        }
    local = local_observability(
        arc, window_s=window_s, step_s=window_step_s, normalisation=normalisation
    )
    model = bound_model(setup, inputs, prior=crlb_prior)
    crlb = posterior_crlb(
        arc,
        initial_covariance=model.initial_covariance,
        process_noise=model.process_noise,
        parameter_partials=model.parameter_partials,
        parameter_names=model.parameter_names,
        parameter_spacecraft=model.parameter_spacecraft,
    )
    tracking = None
    if tracking_budget_s is not None:
        tracking = recommend_tracking_windows(
            arc,
            budget_s=tracking_budget_s,
            initial_covariance=model.initial_covariance,
            process_noise=model.process_noise,
            parameter_partials=model.parameter_partials,
            step_s=tracking_step_s,
            parameter_spacecraft=model.parameter_spacecraft,
        )
    units = tuple(u for _ in setup.spacecraft for u in ("m",) * 3 + ("m/s",) * 3)
    return ObservabilityStudy(
        scenario_name=setup.name,
        spacecraft=tuple(setup.spacecraft),
        state_names=crlb.state_names,
        state_units=units + model.parameter_units,
        observable_names=arc.observable_names,
        normalisation=normalisation,
        metrics=metrics,
        metrics_by_observable=by_observable,
        local=local,
        crlb=crlb,
        crlb_prior=crlb_prior,
        effectiveness=observation_effectiveness(crlb, arc.n_states),
        tracking=tracking,
        availability=dict(inputs.availability),
        warnings=tuple(inputs.warnings),
    )
