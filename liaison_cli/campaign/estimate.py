"""`liaison estimate`: one filter run on given tracking data (a CCSDS TDM from elsewhere).

The data go through the campaign's own filter (estimation/batch_filter.py, one run) with the
campaign's layout (campaign/inputs.py ``prepare_shared``: the scenario's observables, the
estimated and considered parameters, the a-priori covariance, process noise): only the grid,
the measurements and their sigmas come from the data, and the a-priori estimate from the
scenario's initial states or given (scenario/tracking_reader.py reads TDM and OPM files into
:class:`TrackingData` and a-priori arrays: this room reads no file). Residual editing
(``FilterModel.residual_edit_sigma``) rejects a measurement whose pre-fit residual is beyond
``k`` sigmas of its innovation; ``k`` is ``filter.residual_edit_sigma`` of the scenario,
:data:`DEFAULT_EDIT_SIGMA` when it gives none. docs/design/estimation-import.md.

Times are TDB seconds past the scenario epoch (``CampaignSetup.epoch``); states SI in the
dynamics' frame (the CRTBP's rotating frame, or the ephemeris model's GCRF); CCSDS files are
EME2000, mapped by :func:`state_frame` (dynamics/state_frame.py: ``eme2000_to_crtbp`` /
``crtbp_to_eme2000`` at the scenario epoch, or the IERS frame bias).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from liaison_cli.campaign.inputs import prepare_shared, truth_states
from liaison_cli.campaign.monte_carlo import filter_model, filter_problem
from liaison_cli.campaign.setup import CampaignSetup
from liaison_cli.dynamics.state_frame import StateFrame
from liaison_cli.errors import InputError
from liaison_cli.estimation import batch_filter
from liaison_cli.estimation.parameters import ParameterKind, ParameterRole, parameter_partials
from liaison_cli.estimation.problem import FilterOutputs
from liaison_cli.estimation.status import RunStatus
from liaison_cli.frames import Frame
from liaison_cli.measurements.simulate import true_observables

#: Residual editing threshold of ``liaison estimate`` when the scenario gives none, sigmas of
#: the innovation: a Gaussian residual is beyond it once in 1.7 million (two-sided), so clean
#: data lose nothing measurable while a gross outlier (tens of sigmas) is always caught.
DEFAULT_EDIT_SIGMA = 5.0
_AXES = ("x", "y", "z", "vx", "vy", "vz")


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackingData:
    """Scalar measurements of the scenario's observables, in any order.

    Attributes
    ----------
    t_s : np.ndarray
        ``(N,)`` TDB seconds past the scenario epoch, all > 0 (0 is the a-priori epoch).
    observable : np.ndarray
        ``(N,)`` int64 index into ``CampaignSetup.observables``.
    value, sigma : np.ndarray
        ``(N,)`` measured values and their 1-sigma (m or m/s, the observable's unit).
    """

    t_s: np.ndarray
    observable: np.ndarray
    value: np.ndarray
    sigma: np.ndarray


@dataclass(frozen=True, slots=True, kw_only=True)
class EstimateResult:
    """One filter run on tracking data. ``K`` measurement epochs, ``m`` observables, ``n``
    states (6 per spacecraft, then the estimated parameters).

    ``estimates``, ``sigmas`` ``(K+1, n)`` after each epoch's updates (SI, in the dynamics'
    frame: the CRTBP's rotating frame or the ephemeris model's GCRF); ``errors`` the same
    minus the truth, None without one; ``prefit`` the innovations, ``postfit`` the
    measurement minus its model at the epoch's updated estimate, ``nis`` the prefit's
    normalised squares, ``edited`` the measurements residual editing rejected (``(K, m)``,
    NaN/False where none).
    """

    spacecraft: tuple[str, ...]
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    observable_names: tuple[str, ...]
    observable_units: tuple[str, ...]
    t_s: np.ndarray
    measurement_t_s: np.ndarray
    estimates: np.ndarray
    sigmas: np.ndarray
    errors: np.ndarray | None
    truth_states: np.ndarray | None  # (n_sc, K+1, 6)
    measurements: np.ndarray
    measurement_sigma: np.ndarray
    prefit: np.ndarray
    postfit: np.ndarray
    nis: np.ndarray
    edited: np.ndarray
    edit_sigma: float
    status: int
    fail_epoch: int
    frame: Frame

    @property
    def ok(self) -> bool:
        return self.status == int(RunStatus.OK)

    def spacecraft_summary(self) -> dict[str, dict[str, float | None]]:
        """Per spacecraft at the last epoch: 3-D position and velocity 1-sigma and, with a
        truth, errors (m, m/s); the keys of ``liaison estimate --json``."""
        out = {}
        for s, name in enumerate(self.spacecraft):
            pos, vel = slice(6 * s, 6 * s + 3), slice(6 * s + 3, 6 * s + 6)
            row = {
                "position_sigma_final_m": _norm(self.sigmas[-1, pos]),
                "velocity_sigma_final_m_s": _norm(self.sigmas[-1, vel]),
                "position_error_final_m": None,
                "velocity_error_final_m_s": None,
            }
            if self.errors is not None:
                row["position_error_final_m"] = _norm(self.errors[-1, pos])
                row["velocity_error_final_m_s"] = _norm(self.errors[-1, vel])
            out[name] = row
        return out

    def residual_summary(self) -> dict[str, float | int]:
        """``used`` and ``rejected`` measurement counts and ``rms``: the RMS of the used
        post-fit residuals divided by their measurement sigma (one number over observables of
        different units; 1 for a filter whose noise model is right, a little less post-fit)."""
        used = np.isfinite(self.nis)
        normalised = self.postfit[used] / self.measurement_sigma[used]
        rms = float(np.sqrt(np.mean(normalised**2))) if normalised.size else float("nan")
        return {"used": int(used.sum()), "rejected": int(self.edited.sum()), "rms": rms}

    def observable_summary(self) -> list[dict[str, float | int | str]]:
        """Per observable: used and rejected counts, pre- and post-fit RMS (its unit)."""
        rows = []
        for j, name in enumerate(self.observable_names):
            used = np.isfinite(self.nis[:, j])
            rows.append(
                {
                    "observable": name,
                    "unit": self.observable_units[j],
                    "used": int(used.sum()),
                    "rejected": int(self.edited[:, j].sum()),
                    "prefit_rms": _rms(self.prefit[used, j]),
                    "postfit_rms": _rms(self.postfit[used, j]),
                }
            )
        return rows


def _norm(v: np.ndarray) -> float:
    return float(np.sqrt(np.sum(np.asarray(v) ** 2)))


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v**2))) if v.size else float("nan")


def state_frame(setup: CampaignSetup) -> StateFrame:
    """The mapping between the filter's frame and EME2000 (the frame of OPMs and OEMs) at the
    scenario epoch: ``crtbp_to_eme2000`` for the CRTBP, the frame bias for the ephemeris
    model (dynamics/state_frame.py, the one mapping of `liaison export` too).

    Raises
    ------
    FrameMappingError
        An InputError: without a calendar epoch (a CRTBP scenario without ``epoch_utc``).
    """
    return StateFrame.of_dynamics(
        setup.filter_dynamics, setup.epoch, where=f"scenario '{setup.name}'"
    )


# ---------------------------------------------------------------------------------------------
# The filter run
# ---------------------------------------------------------------------------------------------


def estimate(
    setup: CampaignSetup,
    data: TrackingData,
    *,
    x0_dyn: np.ndarray | None = None,
    P0_dyn: np.ndarray | None = None,
    edit_sigma: float | None = None,
    with_truth: bool = True,
) -> EstimateResult:
    """Run the campaign's filter once on ``data``.

    Parameters
    ----------
    x0_dyn, P0_dyn
        ``(6 n_sc,)`` a-priori states and ``(6 n_sc, 6 n_sc)`` their covariance (SI, the
        dynamics' frame); default the scenario's initial states and ``filter:`` sigmas.
    edit_sigma
        Residual editing threshold (sigmas); default the scenario's
        ``filter.residual_edit_sigma``, else :data:`DEFAULT_EDIT_SIGMA`.
    with_truth
        The scenario's trajectories (its initial states propagated) are the truth: errors
        are reported against them. False: they are only the kernel's reference (no errors).
    """
    n_sc = len(setup.spacecraft)
    n_dyn = 6 * n_sc
    m = len(setup.observables)
    shared = prepare_shared(setup, seed=0)  # the campaign's layout, a-priori P, parameters
    # the data's epochs and the scenario's grid: the fixed-step propagation between epochs
    # is then as fine as the campaign's whatever gaps the data have (and a TDM of a campaign
    # run is filtered on that campaign's grid, epoch for epoch)
    t_meas = np.union1d(_grid_apart_from(shared.t_meas, data.t_s), data.t_s)
    inverse = np.searchsorted(t_meas, data.t_s)
    K = t_meas.size
    t_all = np.concatenate([[0.0], t_meas])
    y = np.full((1, K, m), np.nan)
    sigma = np.full((K, m), np.nan)
    y[0, inverse, data.observable] = data.value
    sigma[inverse, data.observable] = data.sigma
    truth = truth_states(setup, t_all)
    x0 = np.zeros((1, shared.n_states))
    x0[0, :n_dyn] = truth[:, 0].reshape(-1) if x0_dyn is None else x0_dyn
    estimated = [p for p in shared.parameters if p.role is ParameterRole.ESTIMATED]
    x0[0, n_dyn:] = [p.a_priori_value for p in estimated]  # 0, or a Cr's model value
    P0 = shared.P0.copy()
    if P0_dyn is not None:
        P0[:n_dyn, :n_dyn] = P0_dyn
    n_est = shared.n_states - n_dyn
    inputs = dataclasses.replace(
        shared, t_all=t_all, t_meas=t_meas, truth=truth, y=y, sigma=sigma, x0=x0, P0=P0,
        true_params=np.array(  # only a Cr has a known true value here (the scenario's)
            [[p.true_value if p.kind is ParameterKind.REFLECTIVITY else 0.0 for p in estimated]]
        ).reshape(1, n_est),
        true_bias=np.zeros((1, m)),
    )  # fmt: skip
    k_edit = edit_sigma if edit_sigma is not None else setup.filter.residual_edit_sigma
    k_edit = DEFAULT_EDIT_SIGMA if k_edit is None else float(k_edit)
    if not 0.0 < k_edit < setup.filter.residual_limit_sigma:
        raise InputError(
            f"residual editing at {k_edit!r} sigmas: expected a positive number below "
            f"filter.residual_limit_sigma ({setup.filter.residual_limit_sigma:g})"
        )
    model = dataclasses.replace(filter_model(setup, inputs), residual_edit_sigma=k_edit)
    problem = filter_problem(inputs)
    out = FilterOutputs.allocate(problem)
    batch_filter.run_filter(model, problem, out)
    errors = out.errors[0]
    estimates = errors.copy()
    estimates[:, :n_dyn] += truth.transpose(1, 0, 2).reshape(K + 1, n_dyn)
    postfit = y[0] - _modelled(setup, shared, estimates[1:], t_meas)
    return EstimateResult(
        spacecraft=tuple(setup.spacecraft),
        state_names=tuple(f"{sc}.{ax}" for sc in setup.spacecraft for ax in _AXES)
        + shared.param_names,
        state_units=tuple(u for _ in setup.spacecraft for u in ("m",) * 3 + ("m/s",) * 3)
        + shared.param_units,
        observable_names=tuple(o.name for o in setup.observables),
        observable_units=tuple(o.unit for o in setup.observables),
        t_s=t_all,
        measurement_t_s=t_meas,
        estimates=estimates,
        sigmas=out.sigmas[0],
        errors=errors if with_truth else None,
        truth_states=truth if with_truth else None,
        measurements=y[0],
        measurement_sigma=sigma,
        prefit=out.residuals[0],
        postfit=np.where(np.isfinite(out.residuals[0]), postfit, np.nan),
        nis=out.nis[0],
        edited=out.edited()[0],
        edit_sigma=k_edit,
        status=int(out.status[0]),
        fail_epoch=int(out.fail_epoch[0]),
        frame=setup.filter_dynamics.frame,
    )


def _grid_apart_from(grid: np.ndarray, t_s: np.ndarray, tolerance_s: float = 1e-6):
    """The epochs of ``grid`` further than ``tolerance_s`` from every data epoch (a UTC
    record converted to TDB lands ~1e-11 s off the grid epoch it was made at)."""
    data = np.unique(t_s)
    i = np.clip(np.searchsorted(data, grid), 1, data.size - 1) if data.size > 1 else 0
    near = np.minimum(np.abs(grid - data[i - 1 if data.size > 1 else 0]), np.abs(grid - data[i]))
    return grid[near > tolerance_s]


def _modelled(setup: CampaignSetup, shared, estimates: np.ndarray, t_meas: np.ndarray):
    """``(K, m)`` the observables modelled at ``estimates`` ``(K, n)``: the one measurement
    kernel on the spacecraft states, plus the estimated parameters' terms and the considered
    ones' a-priori values (``b0``)."""
    n_sc = len(setup.spacecraft)
    n_dyn = 6 * n_sc
    states = estimates[:, :n_dyn].reshape(-1, n_sc, 6).transpose(1, 0, 2)
    h = true_observables(
        [o.spec for o in setup.observables],
        states,
        frame_rate_rad_s=setup.filter_dynamics.frame_rate_rad_s,
    )
    m = len(setup.observables)
    estimated = [p for p in shared.parameters if p.role is ParameterRole.ESTIMATED]
    considered = [p for p in shared.parameters if p.role is ParameterRole.CONSIDERED]
    if estimated:
        h = h + np.einsum(
            "kmp,kp->km", parameter_partials(estimated, m, t_meas), estimates[:, n_dyn:]
        )
    if considered:
        h = h + parameter_partials(considered, m, t_meas) @ shared.b0
    return h


def estimated_trajectory_eme2000(setup: CampaignSetup, result: EstimateResult) -> np.ndarray:
    """``(n_sc, K+1, 6)`` the estimated states in EME2000 about the Earth (m, m/s), by
    :func:`state_frame` at each epoch."""
    frame = state_frame(setup)
    n_sc = len(setup.spacecraft)
    states = result.estimates[:, : 6 * n_sc].reshape(-1, n_sc, 6)
    return np.stack([frame.to_eme2000(states[:, s], result.t_s) for s in range(n_sc)])


__all__ = [
    "DEFAULT_EDIT_SIGMA",
    "EstimateResult",
    "TrackingData",
    "estimate",
    "estimated_trajectory_eme2000",
    "state_frame",
]
