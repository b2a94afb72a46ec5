"""What the `liaison estimate` tests share: run 0 of a campaign as the estimates the filter
should give back, and the scenario's a-priori covariance."""

from __future__ import annotations

import numpy as np


def run0_estimates(campaign) -> np.ndarray:
    """``(K+1, n)`` run 0's estimates: its errors plus the truth (states and parameters)."""
    n_sc = campaign.truth_states.shape[0]
    truth = campaign.truth_states.transpose(1, 0, 2).reshape(-1, 6 * n_sc)
    est = campaign.errors[0].copy()
    est[:, : 6 * n_sc] += truth
    est[:, 6 * n_sc :] += campaign.true_parameters[0, : est.shape[1] - 6 * n_sc]
    return est


def campaign_P0(setup) -> np.ndarray:
    """The scenario's a-priori covariance of the spacecraft states (``filter:`` sigmas)."""
    fs = setup.filter
    sd = np.tile([fs.position_sigma_m] * 3 + [fs.velocity_sigma_m_s] * 3, len(setup.spacecraft))
    return np.diag(sd**2)
