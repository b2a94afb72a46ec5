"""What a navigation campaign produces: the in-memory twin of a results file.

Axes (ARCHITECTURE.md): run first, then epoch, then component. Units SI throughout; states and
errors are in the dynamics model's frame (the Earth-Moon rotating frame for the CRTBP).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from liaison_cli.analysis.crlb import FilterEfficiency
from liaison_cli.analysis.statistics import ConsistencySummary, SpacecraftSummary

#: Run status codes, ``status`` array values.
STATUS_OK = 0
STATUS_INTEGRATION_FAILED = 1
STATUS_DIVERGED = 2
STATUS_NAMES = {
    STATUS_OK: "ok",
    STATUS_INTEGRATION_FAILED: "integration_failed",
    STATUS_DIVERGED: "diverged",
}


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignSummary:
    """The numbers of the paper's Monte Carlo table, and the consistency and bias checks."""

    after_day: float
    spacecraft: dict[str, SpacecraftSummary]
    mean: SpacecraftSummary
    consistency: ConsistencySummary
    bias_error_rms: dict[str, float] = field(default_factory=dict)  # parameter -> RMS after day
    diverged_runs: int = 0
    #: spacecraft -> RMS error / posterior CRLB after ``after_day`` (analysis/crlb.py); empty
    #: when no bound was computed.
    filter_efficiency: dict[str, FilterEfficiency] = field(default_factory=dict)
    #: the covariance the bound starts from (campaign.monte_carlo.CrlbPrior value), or "".
    crlb_prior: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignResult:
    """Everything a campaign computed; ``results.hdf5`` writes and reads exactly this.

    Attributes
    ----------
    spacecraft : tuple[str, ...]
        Names, in state order.
    state_names : tuple[str, ...]
        ``(n,)`` ``"<spacecraft>.<x|y|z|vx|vy|vz>"`` then estimated parameters by name.
    state_units : tuple[str, ...]
        ``(n,)`` unit of each state.
    observable_names, observable_units : tuple[str, ...]
        ``(m,)`` e.g. ``"LUMIO-LPF.range"``, ``"m"``.
    t_s : np.ndarray
        ``(T,)`` epochs of ``truth_states``, ``errors``, ``sigmas`` and ``nees``, s since the
        scenario epoch; ``t_s[0]`` is the a-priori epoch. In memory after a campaign these are
        all filter epochs (T = K + 1); a results file may store every j-th (``store_every_s``).
    measurement_t_s : np.ndarray
        ``(K,)`` measurement epochs, s: the time axis of ``residuals``, ``nis`` and
        ``measurement_sigma``.
    truth_states : np.ndarray
        ``(n_spacecraft, T, 6)`` reference trajectories, m and m/s.
    errors, sigmas : np.ndarray
        ``(n_runs, T, n)`` estimate minus truth, and the filter's 1-sigma, after each epoch.
    residuals, nis : np.ndarray
        ``(n_runs, K, m)`` pre-fit residuals (units of each observable) and their normalised
        squares; NaN where there was no measurement.
    nees : np.ndarray
        ``(n_runs, T)`` normalised estimation error squared over all ``n`` states.
    measurement_sigma : np.ndarray
        ``(K, m)`` noise 1-sigma used to simulate and to weight each measurement.
    true_bias : np.ndarray
        ``(n_runs, m)`` the constant bias realised in each run's measurements.
    parameter_names, parameter_units, parameter_strategies : tuple[str, ...]
        The measurement-model parameters realised in the measurements (biases, clock offsets
        and drifts; campaign.monte_carlo.model_parameters), their units and how the filter
        treats each (neglected, estimated, considered); empty when there are none.
    true_parameters : np.ndarray
        ``(n_runs, n_parameters)`` their true values in each run.
    status, fail_epoch : np.ndarray
        ``(n_runs,)`` int8 STATUS_* and int index of the failing epoch (-1 if none).
    seed : int
    elapsed_s : float
        Wall time of the campaign, s.
    summary : CampaignSummary
    crlb_sigmas : np.ndarray | None
        ``(T, n)`` posterior Cramér-Rao bound 1-sigma of each estimated state on the ``t_s``
        epochs (analysis/crlb.py; units of ``state_units``), or None when not computed.
    """

    scenario_name: str
    spacecraft: tuple[str, ...]
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    observable_names: tuple[str, ...]
    observable_units: tuple[str, ...]
    bias_strategy: str
    t_s: np.ndarray
    measurement_t_s: np.ndarray
    truth_states: np.ndarray
    errors: np.ndarray
    sigmas: np.ndarray
    residuals: np.ndarray
    nis: np.ndarray
    nees: np.ndarray
    measurement_sigma: np.ndarray
    true_bias: np.ndarray
    status: np.ndarray
    fail_epoch: np.ndarray
    seed: int
    elapsed_s: float
    summary: CampaignSummary
    crlb_sigmas: np.ndarray | None = None
    parameter_names: tuple[str, ...] = ()
    parameter_units: tuple[str, ...] = ()
    parameter_strategies: tuple[str, ...] = ()
    true_parameters: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def n_runs(self) -> int:
        return int(self.errors.shape[0])
