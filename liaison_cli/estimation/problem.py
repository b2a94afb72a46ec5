"""The filter's typed problem: the model it assumes, a campaign's data, the outputs it writes
(estimation/batch_filter.py ``run_filter`` takes the three and unpacks them into its numba
kernel in one place).

Shapes: ``R`` runs, ``K`` measurement epochs (after the a-priori epoch), ``m`` observables,
``n_sc`` spacecraft, ``n = 6 n_sc + p`` estimated states (``p`` estimated parameters), ``q``
considered parameters. Units SI (m, m/s, s), parameters in their own units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from liaison_cli.errors import InputError
from liaison_cli.estimation.process_noise import ProcessNoiseForm


@dataclass(frozen=True, slots=True, kw_only=True)
class FilterModel:
    """The dynamics and measurement model the filter assumes.

    Attributes
    ----------
    model_id : int
        The dynamics model of ``dynamics.propagate`` (e.g. ``CRTBP_MODEL_ID``).
    kernel_params : np.ndarray
        Its parameters (``CrtbpSystem.kernel_params``), in its canonical units: ``(p,)`` the
        same for every spacecraft, or ``(n_sc, p)`` one row per spacecraft (e.g. a
        spacecraft's own SRP coefficient); numpy broadcasting gives every (run, spacecraft)
        trajectory its row (:meth:`trajectory_params`), the kernel's ``(lanes, p)`` blocks.
    length_unit_m, time_unit_s : float
        The model's canonical length (m) and time (s) units: states are propagated
        nondimensionally and converted back with them.
    frame_rate_rad_s : float
        The rotation rate of the states' frame about +z, rad/s (``Dynamics.frame_rate_rad_s``;
        the Earth-Moon rotating frame: ``1 / time_unit_s``; an inertial frame: 0), which the
        light-time range needs.
    substeps : int
        Fixed DOP853 steps per interval of the measurement grid (>= 1).
    process_noise_form : ProcessNoiseForm
    process_noise : np.ndarray
        ``(n_sc,)`` its value per spacecraft: ``sigma`` (m/s^2, ``PAPER``) or ``q`` (m^2/s^3,
        ``CONTINUOUS``); zeros: none.
    residual_limit_sigma : float
        A pre-fit residual beyond this many sigmas of its innovation flags the run diverged.
    residual_edit_sigma : float
        Residual editing: a pre-fit residual beyond this many sigmas of its innovation (and
        within ``residual_limit_sigma``) is rejected, the measurement not used and the run
        going on; its residual is kept and its NIS is NaN (FilterOutputs). ``inf`` (the
        default): no editing.
    dynamic_parameter_index : int
        The index in each ``kernel_params`` row of the model's dynamic parameter (the
        ephemeris' Cr: ``Dynamics.parameters["reflectivity"].index``) that a spacecraft's
        estimated or considered Cr sets (FilterProblem.dynamic_estimated_index); -1 (the
        default): the model has none.
    """

    model_id: int
    kernel_params: np.ndarray
    length_unit_m: float
    time_unit_s: float
    frame_rate_rad_s: float
    substeps: int
    process_noise_form: ProcessNoiseForm
    process_noise: np.ndarray
    residual_limit_sigma: float
    residual_edit_sigma: float = float("inf")
    dynamic_parameter_index: int = -1

    def __post_init__(self) -> None:
        if not (self.length_unit_m > 0.0 and self.time_unit_s > 0.0):
            raise InputError(
                "the model's length and time units must be positive (m, s), got "
                f"{self.length_unit_m!r} m and {self.time_unit_s!r} s"
            )
        if not np.isfinite(self.frame_rate_rad_s):
            raise InputError(
                f"frame_rate_rad_s must be a finite number (rad/s), got {self.frame_rate_rad_s!r}"
            )
        params = np.asarray(self.kernel_params)
        if params.ndim not in (1, 2) or params.shape[-1] < 1 or not np.all(np.isfinite(params)):
            raise InputError(
                "kernel_params must be (p,) or (n_spacecraft, p) finite values with p >= 1, "
                f"got {self.kernel_params!r}"
            )
        if isinstance(self.substeps, bool) or int(self.substeps) != self.substeps:
            raise InputError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        if self.substeps < 1:
            raise InputError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        if not isinstance(self.process_noise_form, ProcessNoiseForm):
            raise InputError(
                f"process_noise_form must be a ProcessNoiseForm, got {self.process_noise_form!r}"
            )
        q = np.asarray(self.process_noise)
        if q.ndim != 1 or not np.all(np.isfinite(q)) or np.any(q < 0.0):
            raise InputError(
                "process_noise must be (n_spacecraft,) finite values >= 0 "
                f"({self.process_noise_form.value_unit}), got {self.process_noise!r}"
            )
        if not self.residual_limit_sigma > 0.0:
            raise InputError(
                f"residual_limit_sigma must be positive, got {self.residual_limit_sigma!r}"
            )
        if not self.residual_edit_sigma > 0.0:
            raise InputError(
                f"residual_edit_sigma must be positive (inf: no editing), got "
                f"{self.residual_edit_sigma!r}"
            )

    def check(self, problem: FilterProblem) -> None:
        """Raise :class:`InputError` unless the model fits ``problem`` (one process noise
        value per spacecraft)."""
        n_sc = problem.truth.shape[0]
        params = np.shape(self.kernel_params)
        if len(params) == 2 and params[0] != n_sc:
            raise InputError(
                f"kernel_params has shape {params}, expected (p,) or ({n_sc}, p): one row per "
                "spacecraft"
            )
        uses = np.any(problem.dynamic_estimated_index >= 0) or np.any(
            problem.dynamic_considered_index >= 0
        )
        if uses and not 0 <= self.dynamic_parameter_index < params[-1]:
            raise InputError(
                "the problem estimates or considers a dynamic parameter (Cr) but the filter's "
                f"model has none (dynamic_parameter_index {self.dynamic_parameter_index}, "
                f"{params[-1]} kernel parameters)"
            )
        if np.shape(self.process_noise) != (n_sc,):
            raise InputError(
                f"process_noise has shape {np.shape(self.process_noise)}, expected ({n_sc},): "
                "one value per spacecraft"
            )

    def trajectory_params(self, n_runs: int, n_spacecraft: int) -> np.ndarray:
        """Return ``(n_runs, n_spacecraft, p)`` float64: the kernel parameters of every (run,
        spacecraft) trajectory (``kernel_params`` broadcast; C-contiguous)."""
        params = np.asarray(self.kernel_params, dtype=np.float64)
        shape = (n_runs, n_spacecraft, params.shape[-1])
        return np.ascontiguousarray(np.broadcast_to(params, shape))


@dataclass(frozen=True, slots=True, kw_only=True)
class FilterProblem:
    """A campaign's data, as the filter kernel takes it: ``R`` runs, ``K`` measurement epochs,
    ``m`` observables, ``n_sc`` spacecraft, ``n = 6 n_sc + p`` estimated states, ``q``
    considered parameters.

    Attributes
    ----------
    t_s : np.ndarray
        ``(K+1,)`` epochs, s; ``t_s[0]`` is the a-priori epoch, the measurements are at
        ``t_s[1:]``.
    measurements : np.ndarray
        ``(R, K, m)`` per run, in the units of each observable (m, m/s); NaN: none.
    measurement_sigma : np.ndarray
        ``(K, m)`` their 1-sigma noise, same units.
    initiator, transponder : np.ndarray
        ``(m,)`` int64: the spacecraft (index into ``truth``) at each end of each observable's
        link: the one that starts a two-way measurement and the one that turns it around.
    observable_kind : np.ndarray
        ``(m,)`` int64: ``batch_filter.OBS_RANGE``, ``OBS_RANGE_RATE`` or
        ``OBS_RANGE_LIGHT_TIME`` (measurements/kernels.py codes; checked by ``run_filter``).
    estimated_index, estimated_coef : np.ndarray
        ``(m, E)`` int64 state index of each estimated-parameter term of each observable (-1:
        none) and ``(m, E, 2)`` its partial ``coef[..., 0] + coef[..., 1] (t - t_s[0])`` (1 and
        1/s times the observable's unit per parameter unit; estimation/parameters.py
        ``term_tables`` / ``parameter_terms``).
    considered_index, considered_coef : np.ndarray
        ``(m, E')`` int64 index into the consider vector (-1: none) and ``(m, E', 2)``, alike.
    x0 : np.ndarray
        ``(R, n)`` a-priori estimates, SI (m, m/s, the parameters' units).
    P0, C0, B, b0 : np.ndarray
        ``(n, n)`` a-priori covariance, ``(n, q)`` state-consider cross-covariance, ``(q, q)``
        consider covariance and ``(q,)`` consider a-priori values.
    truth : np.ndarray
        ``(n_sc, K+1, 6)`` true states at ``t_s`` (m, m/s), for the errors.
    true_parameters : np.ndarray
        ``(R, p)`` true values of the estimated parameters, for their errors.
    dynamic_estimated_index, dynamic_considered_index : np.ndarray
        ``(n_sc,)`` int64: the state index of each spacecraft's estimated dynamic parameter
        (its Cr, FilterModel.dynamic_parameter_index; in ``[6 n_sc, n)``), or the index into
        the consider vector of its considered one (``b0`` its value); -1: none (None, the
        default: none for any spacecraft). A spacecraft has at most one of the two; its
        propagation uses the current estimate (or ``b0``), and the time update carries the
        parameter's STM column (estimation/time_update.py).
    """

    t_s: np.ndarray
    measurements: np.ndarray
    measurement_sigma: np.ndarray
    initiator: np.ndarray
    transponder: np.ndarray
    observable_kind: np.ndarray
    estimated_index: np.ndarray
    estimated_coef: np.ndarray
    considered_index: np.ndarray
    considered_coef: np.ndarray
    x0: np.ndarray
    P0: np.ndarray
    C0: np.ndarray
    B: np.ndarray
    b0: np.ndarray
    truth: np.ndarray
    true_parameters: np.ndarray
    dynamic_estimated_index: np.ndarray | None = None
    dynamic_considered_index: np.ndarray | None = None

    def __post_init__(self) -> None:
        n_sc = self.truth.shape[0] if np.ndim(self.truth) == 3 else 0
        for name in ("dynamic_estimated_index", "dynamic_considered_index"):
            given = getattr(self, name)
            value = np.full(n_sc, -1, dtype=np.int64) if given is None else np.asarray(given)
            object.__setattr__(self, name, value.astype(np.int64, copy=False))
        K = np.shape(self.t_s)[0] - 1 if np.ndim(self.t_s) == 1 else -1
        R, n, m, q = self.n_runs, self.n_states, self.n_observables, self.n_considered
        E, Ec = np.shape(self.estimated_index)[-1:], np.shape(self.considered_index)[-1:]
        expected = {
            "t_s": (K + 1,),
            "truth": (n_sc, K + 1, 6),
            "measurements": (R, K, m),
            "measurement_sigma": (K, m),
            "initiator": (m,),
            "transponder": (m,),
            "observable_kind": (m,),
            "estimated_index": (m, *E),
            "estimated_coef": (m, *E, 2),
            "considered_index": (m, *Ec),
            "considered_coef": (m, *Ec, 2),
            "x0": (R, n),
            "P0": (n, n),
            "C0": (n, q),
            "B": (q, q),
            "b0": (q,),
            "true_parameters": (R, n - 6 * n_sc),
            "dynamic_estimated_index": (n_sc,),
            "dynamic_considered_index": (n_sc,),
        }
        if K < 0 or n_sc < 1 or n < 6 * n_sc or len(E) != 1 or len(Ec) != 1:
            raise InputError(
                "a filter problem needs t_s (K+1,), truth (n_spacecraft >= 1, K+1, 6), x0 (R, n "
                "= 6 n_spacecraft + p) and (m, E) parameter tables; got t_s "
                f"{np.shape(self.t_s)}, truth {np.shape(self.truth)}, x0 {np.shape(self.x0)}, "
                f"tables {np.shape(self.estimated_index)} and {np.shape(self.considered_index)}"
            )
        for name, shape in expected.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise InputError(
                    f"filter problem: {name} has shape {got}, expected {shape} with R={R} "
                    f"runs, K={K} epochs, m={m} observables, n={n} states, q={q} considered"
                )
        for name in ("initiator", "transponder"):
            ends = np.asarray(getattr(self, name))
            if ends.size and (ends.min() < 0 or ends.max() >= n_sc):
                raise InputError(
                    f"filter problem: {name} indexes {n_sc} spacecraft, got {ends.tolist()}"
                )
        both = (self.dynamic_estimated_index >= 0) & (self.dynamic_considered_index >= 0)
        if np.any(both):
            raise InputError(
                "filter problem: a spacecraft's dynamic parameter is either estimated or "
                f"considered, spacecraft {np.flatnonzero(both).tolist()} have both"
            )
        for name, lo, hi in (
            ("estimated_index", 6 * n_sc, n),
            ("considered_index", 0, q),
            ("dynamic_estimated_index", 6 * n_sc, n),
            ("dynamic_considered_index", 0, q),
        ):
            idx = np.asarray(getattr(self, name))
            used = idx[idx >= 0]
            if np.any(idx < -1) or np.any((used < lo) | (used >= hi)):
                raise InputError(
                    f"filter problem: {name} entries must be -1 (none) or in [{lo}, {hi}), "
                    f"got {idx.tolist()}"
                )

    @property
    def n_runs(self) -> int:
        """``R``."""
        return int(np.shape(self.measurements)[0])

    @property
    def n_states(self) -> int:
        """``n``: the spacecraft states and the estimated parameters."""
        return int(np.shape(self.x0)[-1])

    @property
    def n_observables(self) -> int:
        """``m``."""
        return int(np.shape(self.observable_kind)[0])

    @property
    def n_considered(self) -> int:
        """``q``."""
        return int(np.shape(self.B)[0])

    def runs(self, start: int, stop: int) -> FilterProblem:
        """Return the problem of runs ``start .. stop - 1`` (views of the per-run arrays)."""
        return FilterProblem(
            **{name: getattr(self, name) for name in _SHARED_FIELDS},
            measurements=self.measurements[start:stop],
            x0=self.x0[start:stop],
            true_parameters=self.true_parameters[start:stop],
        )


_SHARED_FIELDS = tuple(
    name
    for name in FilterProblem.__dataclass_fields__
    if name not in ("measurements", "x0", "true_parameters")
)


@dataclass(frozen=True, slots=True, kw_only=True)
class FilterOutputs:
    """The filter's outputs, preallocated and written in place by :func:`run_filter`; a failed
    run's are NaN from its failing epoch on (shapes as :class:`FilterProblem`).

    Attributes
    ----------
    errors, sigmas : np.ndarray
        ``(R, K+1, n)`` estimate minus truth and ``sqrt(diag P)`` after each epoch's updates
        (SI: m, m/s, the parameters' units).
    residuals, nis : np.ndarray
        ``(R, K, m)`` pre-fit residuals (units of each observable) and their normalised squares
        ``nu^2 / S``; NaN where no measurement. A measurement rejected by residual editing
        (FilterModel.residual_edit_sigma) has its residual and a NaN NIS (:meth:`edited`).
    nees : np.ndarray
        ``(R, K+1)`` normalised estimation error squared over all ``n`` estimated states (NaN
        where P is indefinite by rounding).
    status : np.ndarray
        ``(R,)`` int8 :class:`~liaison_cli.estimation.status.RunStatus` codes.
    fail_epoch : np.ndarray
        ``(R,)`` int64: the epoch where a run failed (-1 if none).
    """

    errors: np.ndarray
    sigmas: np.ndarray
    residuals: np.ndarray
    nis: np.ndarray
    nees: np.ndarray
    status: np.ndarray
    fail_epoch: np.ndarray

    @classmethod
    def allocate(cls, problem: FilterProblem) -> FilterOutputs:
        """Return uninitialised outputs of the shapes of ``problem``."""
        shape = np.shape(problem.t_s)[0], problem.n_states, problem.n_observables
        return cls.empty(problem.n_runs, *shape)

    @classmethod
    def empty(cls, R: int, K1: int, n: int, m: int) -> FilterOutputs:
        """Return uninitialised outputs of ``R`` runs over ``K1 = K + 1`` epochs, ``n`` states
        and ``m`` observables."""
        return cls(
            errors=np.empty((R, K1, n)),
            sigmas=np.empty((R, K1, n)),
            residuals=np.empty((R, K1 - 1, m)),
            nis=np.empty((R, K1 - 1, m)),
            nees=np.empty((R, K1)),
            status=np.empty(R, dtype=np.int8),
            fail_epoch=np.empty(R, dtype=np.int64),
        )

    def check(self, problem: FilterProblem) -> None:
        """Raise :class:`InputError` unless the outputs have the shapes of ``problem`` and the
        kernel's dtypes (float64, int8 status, int64 fail_epoch)."""
        R, K1 = problem.n_runs, problem.t_s.shape[0]
        n, m = problem.n_states, problem.n_observables
        expected = {
            "errors": ((R, K1, n), np.float64),
            "sigmas": ((R, K1, n), np.float64),
            "residuals": ((R, K1 - 1, m), np.float64),
            "nis": ((R, K1 - 1, m), np.float64),
            "nees": ((R, K1), np.float64),
            "status": ((R,), np.int8),
            "fail_epoch": ((R,), np.int64),
        }
        for name, (shape, dtype) in expected.items():
            array = getattr(self, name)
            if array.shape != shape or array.dtype != dtype:
                raise InputError(
                    f"filter outputs: {name} is {array.dtype} {array.shape}, expected "
                    f"{np.dtype(dtype)} {shape} (FilterOutputs.allocate(problem) makes them)"
                )

    def edited(self) -> np.ndarray:
        """``(R, K, m)`` bool: the measurements residual editing rejected (a residual, no
        NIS)."""
        return np.isfinite(self.residuals) & np.isnan(self.nis)

    def runs(self, start: int, stop: int) -> FilterOutputs:
        """Return the outputs of runs ``start .. stop - 1`` (views: writes go through)."""
        return FilterOutputs(
            **{name: getattr(self, name)[start:stop] for name in FilterOutputs.__dataclass_fields__}
        )
