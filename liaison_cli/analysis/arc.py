"""The observation arc: the truth, the step transitions ``Phi(t_k, t_{k-1})`` and the
measurement partials ``H_k`` along it (linearise_along_truth), from which the observability
Gramian (analysis/observability.py), the observation effectiveness (effectiveness.py) and the
posterior CRLB (crlb.py) are computed.

Long arcs (docs/design/long-arcs.md): no STM over the arc is ever inverted; the step transitions
come from propagating each interval from the truth with an identity STM.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from liaison_cli.dynamics.fleet import propagate_fleet
from liaison_cli.dynamics.lanes import fixed_step_transitions
from liaison_cli.dynamics.propagate import Dynamics, propagate
from liaison_cli.errors import InputError
from liaison_cli.frames import CanonicalUnits
from liaison_cli.measurements.observables import Observable, ObservableSpec, predict

#: Component names of one spacecraft's state, in state order.
STATE_COMPONENTS = ("x", "y", "z", "vx", "vy", "vz")


def state_names(spacecraft: Sequence[str]) -> tuple[str, ...]:
    """Return ``("<sc>.x", ..., "<sc>.vz")`` for each spacecraft, in state order."""
    return tuple(f"{sc}.{c}" for sc in spacecraft for c in STATE_COMPONENTS)


@dataclass(frozen=True, slots=True, kw_only=True)
class ObservationArc:
    """The measurement model linearised along the truth: all the Gramian, CRLB and observation
    effectiveness need.

    Attributes
    ----------
    spacecraft : tuple[str, ...]
        Names, in state order (6 states each).
    observable_names : tuple[str, ...]
        ``(m,)`` e.g. ``"LUMIO-LPF.range"``.
    observables : tuple[Observable, ...]
        ``(m,)`` what each observable measures.
    t_s : np.ndarray
        ``(K + 1,)`` s; ``t_s[0]`` is the epoch ``t_0`` of the initial state, ``t_s[1:]`` the
        measurement epochs.
    states : np.ndarray
        ``(n_spacecraft, K + 1, 6)`` truth, m and m/s, in the dynamics frame.
    stms : np.ndarray | None
        ``(n_spacecraft, K + 1, 6, 6)`` ``Phi(t_k, t_0)`` per spacecraft, SI (None when
        linearised with ``cumulative_stms=False``: enough for the CRLB, not the Gramian).
    steps : np.ndarray
        ``(n_spacecraft, K, 6, 6)`` ``Phi(t_k, t_{k-1})`` per spacecraft, SI, each propagated
        over its own interval (:func:`step_transitions_along`), never from ``stms``.
    partials : np.ndarray
        ``(K, m, n)`` ``dh_j / dx(t_k)``, ``n = 6 n_spacecraft`` (per m and per m/s).
    sigma : np.ndarray
        ``(K, m)`` measurement noise 1-sigma, units of each observable.
    available : np.ndarray
        ``(K, m)`` bool, True where observable ``j`` is measured at ``t_k``.
    units : CanonicalUnits
        The dynamics model's units (for :attr:`Normalisation.NONDIMENSIONAL`).
    prior_sigma : np.ndarray
        ``(n,)`` a-priori 1-sigma of each state, m and m/s (for :attr:`Normalisation.A_PRIORI`).
    parameter_steps : np.ndarray | None
        ``(n_spacecraft, K, 6)`` ``d x(t_k) / d Cr`` of each spacecraft over each interval
        from its state at ``t_{k-1}`` (SI per unit Cr; the STM's column of the model's
        ``reflectivity``, :func:`linearise_along_truth` with ``parameters``), or None.
    """

    spacecraft: tuple[str, ...]
    observable_names: tuple[str, ...]
    observables: tuple[Observable, ...]
    t_s: np.ndarray
    states: np.ndarray
    stms: np.ndarray | None
    steps: np.ndarray
    partials: np.ndarray
    sigma: np.ndarray
    available: np.ndarray
    units: CanonicalUnits
    prior_sigma: np.ndarray
    parameter_steps: np.ndarray | None = None

    @property
    def state_names(self) -> tuple[str, ...]:
        return state_names(self.spacecraft)

    @property
    def n_states(self) -> int:
        return 6 * len(self.spacecraft)

    def sensitivities(self) -> np.ndarray:
        """Return ``G_k = H_k Phi(t_k, t_0)``, ``(K, m, n)``: measurements per initial state."""
        if self.stms is None:
            raise InputError(
                "this arc was linearised without its cumulative STMs (cumulative_stms=False), "
                "which the Gramian needs; linearise it with cumulative_stms=True"
            )
        G = np.empty_like(self.partials)
        for s in range(len(self.spacecraft)):
            block = slice(6 * s, 6 * s + 6)
            G[..., block] = np.einsum("kjc,kcd->kjd", self.partials[..., block], self.stms[s, 1:])
        return G

    def step_transitions(self) -> np.ndarray:
        """Return ``Phi(t_k, t_{k-1})`` per spacecraft, ``(n_spacecraft, K, 6, 6)``, SI.

        Each interval propagated from the truth at ``t_{k-1}`` with an identity STM
        (:func:`step_transitions_along`). The former ``Phi(t_k, t_0) Phi(t_{k-1}, t_0)^-1``
        loses ``cond(Phi(t_{k-1}, t_0))`` of the digits, which over a year of halo
        revolutions is all of them (docs/design/long-arcs.md).
        """
        return self.steps


#: Intervals whose lengths agree to this (s) share one propagation of their mean length.
_STEP_LENGTH_TOLERANCE_S = 1e-6
#: Intervals per call of the propagator in :func:`step_transitions_along` (bounds memory).
_STEP_CHUNK = 65_536


def step_transitions_along(
    dynamics: Dynamics, states_si: np.ndarray, t_s: np.ndarray, *, rtol: float = 1e-13
) -> np.ndarray:
    """Return ``Phi(t_k, t_{k-1})`` ``(..., K, 6, 6)``, SI, along trajectories sampled at
    ``t_s``, by propagating each interval from its start state with an identity STM.

    Parameters
    ----------
    dynamics
        The force model; it must be autonomous (the CRTBP is): the step from ``t_{k-1}``
        depends on the interval only through its length, so every interval of one length is
        one batch of the one propagator (dynamics/propagate.py).
    states_si
        ``(..., K + 1, 6)`` states at ``t_s``, m and m/s (the truth).
    t_s
        ``(K + 1,)`` increasing epochs, s.
    rtol
        The propagator's tolerance (its default, applied to state and STM).

    Notes
    -----
    Intervals whose lengths agree to 1e-6 s (a uniform grid's rounding) are propagated over
    their mean length: an error of 1e-6 s changes the step by ``A 1e-6 s``, below 1e-11 of it
    in the Earth-Moon CRTBP. Each interval goes first through the lanes integrator's fixed
    steps (:func:`_converged_fixed_steps`), then, if those do not agree, through the adaptive
    propagator: 1.7-4 us per interval and spacecraft at 60 s (3.5-4.5 s for a year,
    two spacecraft; 4-8 us adaptively; docs/design/long-arcs.md).
    """
    x = np.asarray(states_si, dtype=float)
    t = np.asarray(t_s, dtype=float)
    if x.ndim < 2 or x.shape[-2] != t.size or x.shape[-1] != 6:
        raise InputError(f"states_si must be (..., {t.size}, 6) for {t.size} epochs, got {x.shape}")
    if not getattr(dynamics, "is_autonomous", True):
        return _time_dependent_steps(dynamics, x, t, rtol)[0]
    lead = x.shape[:-2]
    K = t.size - 1
    start = x[..., :-1, :].reshape(-1, K, 6)
    out = np.empty((start.shape[0], K, 6, 6))
    if K == 0:
        return out.reshape(lead + (0, 6, 6))
    dt = np.diff(t)
    if not np.all(dt > 0):
        raise InputError("t_s must be strictly increasing")
    # group equal lengths: sort, then split where consecutive lengths differ by > tolerance
    order = np.argsort(dt, kind="stable")
    cuts = np.flatnonzero(np.diff(dt[order]) > _STEP_LENGTH_TOLERANCE_S) + 1
    for group in np.split(order, cuts):
        length = float(np.mean(dt[group]))
        flat = start[:, group].reshape(-1, 6)
        stm = np.empty((flat.shape[0], 6, 6))
        for lo in range(0, flat.shape[0], _STEP_CHUNK):
            hi = min(lo + _STEP_CHUNK, flat.shape[0])
            fixed = _converged_fixed_steps(dynamics, flat[lo:hi], length, rtol)
            if fixed is None:  # no lanes kernel for this model: all adaptively
                rest = np.arange(lo, hi)
            else:
                stm[lo:hi], pending = fixed
                rest = lo + pending
            if rest.size:
                prop = propagate(
                    dynamics,
                    flat[rest],
                    np.array([0.0, length]),
                    with_stm=True,
                    rtol=rtol,
                    atol=rtol,
                )
                stm[rest] = prop.stms[:, 1]
        out[:, group] = stm.reshape(start.shape[0], group.size, 6, 6)
    return out.reshape(lead + (K, 6, 6))


#: Most fixed steps per interval :func:`_converged_fixed_steps` tries before it leaves the
#: interval to the adaptive propagator: by 8 steps (1 + 2 + 4 + 8 computed) the lanes have
#: spent about what the adaptive propagator spends on an interval (measured: at 600 s and 1 h
#: cadences, where LPF's periselene passes needed 64 fixed steps, trying up to 64 was slower
#: than the adaptive propagator alone).
_MAX_FIXED_STEPS = 8
#: :func:`_converged_fixed_steps` accepts the STMs of ``2n`` steps when they differ from those
#: of ``n`` by at most this many ``rtol`` (relative to the larger of 1 and the STM's largest
#: entry, internal units): the error of the ``2n``-step result is then about 1/255 of that
#: difference (DOP853 is 8th order), below ``rtol / 25``.
_FIXED_STEP_ACCEPT = 10.0


def _converged_fixed_steps(
    dynamics: Dynamics, states_si: np.ndarray, length_s: float, rtol: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """``(stms, pending)``: ``Phi(length_s, 0)`` ``(M, 6, 6)``, SI, of each of ``states_si``
    ``(M, 6)`` from the lanes integrator's fixed DOP853 steps (dynamics/lanes.py), 1, 2, 4, ...
    steps per interval until two step counts agree for that interval
    (:data:`_FIXED_STEP_ACCEPT`), and the indices ``pending`` of the intervals that did not
    agree within :data:`_MAX_FIXED_STEPS` steps or gave a non-finite STM (their rows of
    ``stms`` are not set: the caller propagates them adaptively). None for a model without a
    single parameter row (a fleet's per-spacecraft rows).

    The adaptive propagator takes one or two steps over a 60 s interval in the Earth-Moon
    CRTBP, each with its own workspace and error control; eight lanes side by side share the
    stage sums: the paper baseline's 40,320 intervals in 0.07 s instead of 0.14 s, the same
    STMs to 3.5e-15 of their norm (tests/unit/analysis/test_long_arcs.py)."""
    params = np.asarray(dynamics.kernel_params, dtype=np.float64)
    if params.ndim != 1:
        return None
    units = dynamics.units
    x_nd = units.state_from_si(states_si)
    length_nd = float(units.time_from_si(length_s))
    model_id = int(dynamics.model_id)
    out = np.zeros((x_nd.shape[0], 6, 6))
    pending = np.arange(x_nd.shape[0])
    prev = fixed_step_transitions(model_id, params, x_nd, length_nd, 1)
    n = 1
    while pending.size and 2 * n <= _MAX_FIXED_STEPS:
        cur = fixed_step_transitions(model_id, params, x_nd[pending], length_nd, 2 * n)
        scale = np.maximum(1.0, np.abs(cur).max(axis=(1, 2)))
        with np.errstate(invalid="ignore"):  # NaN rows compare False: not accepted
            agree = np.abs(cur - prev).max(axis=(1, 2)) <= _FIXED_STEP_ACCEPT * rtol * scale
        out[pending[agree]] = cur[agree]
        pending, prev, n = pending[~agree], cur[~agree], 2 * n
    return units.stm_to_si(out), pending


#: Length of the segments a time-dependent model's step transitions are taken from, s
#: (:func:`_time_dependent_steps`).
TIME_DEPENDENT_SEGMENT_S = 21_600.0


def _time_dependent_steps(
    dynamics: Dynamics,
    x: np.ndarray,
    t: np.ndarray,
    rtol: float,
    segment_s: float | None = None,
    parameters: Sequence[str] = (),
) -> tuple[np.ndarray, np.ndarray | None]:
    """Step transitions (and, with ``parameters``, each interval's parameter columns ``(...,
    K, 6, p)``: ``psi(t_k, t_{k-1}) = psi(t_k, s) - Phi(t_k, t_{k-1}) psi(t_{k-1}, s)``, else
    None) of a model that depends on time (the ephemeris), where intervals of
    one length do not share a transition. The arc is cut into segments of ``segment_s``
    (6 h by default); each is propagated once with STMs from its first truth state, and
    ``Phi(t_k, t_{k-1}) = Phi(t_k, s) Phi(t_{k-1}, s)^-1`` inside it (``s`` the segment's
    start). A segment is short enough that ``Phi(., s)`` stays well conditioned (measured
    against one propagation per interval: tests/unit/analysis/test_time_dependent_steps.py);
    one propagation per interval would cost ~2 ms each, 90 s for the paper's 14 days.
    Every spacecraft of a fleet is propagated with its own parameters (dynamics/fleet.py)."""
    K = t.size - 1
    out = np.empty(x.shape[:-2] + (K, 6, 6))
    columns = np.empty(x.shape[:-2] + (K, 6, len(parameters))) if parameters else None
    if K > 0 and not np.all(np.diff(t) > 0):
        raise InputError("t_s must be strictly increasing")
    segment_s = TIME_DEPENDENT_SEGMENT_S if segment_s is None else float(segment_s)
    start = 0
    while start < K:
        stop = int(np.searchsorted(t, t[start] + segment_s, side="right")) - 1
        stop = min(max(stop, start + 1), K)  # epochs start..stop, at least one interval
        prop = propagate_fleet(
            dynamics,
            x[..., start, :],
            t[start : stop + 1],
            with_stm=True,
            parameters=parameters,
            rtol=rtol,
            atol=rtol,
        )
        phi = prop.stms[..., :6]  # (..., n, 6, 6) Phi(t_j, t_start)
        # Phi(t_k, t_{k-1}) = Phi(t_k, s) Phi(t_{k-1}, s)^-1, i.e. solve X Phi_{k-1} = Phi_k
        prev, cur = phi[..., :-1, :, :], phi[..., 1:, :, :]
        step = np.swapaxes(
            np.linalg.solve(np.swapaxes(prev, -1, -2), np.swapaxes(cur, -1, -2)), -1, -2
        )
        out[..., start:stop, :, :] = step
        if columns is not None:
            psi = prop.stms[..., 6:]  # (..., n, 6, p) d x(t_j) / d p from t_start
            columns[..., start:stop, :, :] = psi[..., 1:, :, :] - step @ psi[..., :-1, :, :]
        start = stop
    return out, columns


def linearise_along_truth(
    dynamics: Dynamics,
    initial_states_si: np.ndarray,
    t_s: np.ndarray,
    *,
    spacecraft: Sequence[str],
    observable_names: Sequence[str],
    specs: Sequence[ObservableSpec],
    sigma: np.ndarray,
    available: np.ndarray,
    prior_sigma: np.ndarray,
    cumulative_stms: bool = True,
    parameters: Sequence[str] = (),
) -> ObservationArc:
    """Return the measurement model linearised along the truth (:class:`ObservationArc`).

    Parameters
    ----------
    dynamics
        The force model (dynamics/propagate.py); its STMs come from :func:`propagate`.
    initial_states_si
        ``(n_spacecraft, 6)`` truth at ``t_s[0]``, m and m/s.
    t_s
        ``(K + 1,)`` s: the initial epoch, then the measurement epochs.
    spacecraft, observable_names, specs
        Names, and ``(m,)`` observable specs (ends index ``spacecraft``).
    sigma, available
        ``(K, m)`` noise 1-sigma and availability of each observable at ``t_s[1:]``.
    prior_sigma
        ``(6 n_spacecraft,)`` a-priori 1-sigma of the states, m and m/s.
    cumulative_stms
        Also propagate ``Phi(t_k, t_0)`` (the Gramian needs it; the CRLB and the observation
        effectiveness need only the step transitions). Without it the truth is the
        propagation without STM, exactly the campaign's (campaign.monte_carlo).
    parameters
        ``()`` or ``("reflectivity",)``: also each interval's Cr column
        (``ObservationArc.parameter_steps``; a time-dependent model's, the ephemeris).
    """
    t = np.asarray(t_s, dtype=float)
    prop = propagate_fleet(
        dynamics, np.asarray(initial_states_si, dtype=float), t, with_stm=cumulative_stms
    )
    states, stms = prop.states, prop.stms
    parameter_steps = None
    if parameters:
        if getattr(dynamics, "is_autonomous", True):
            raise InputError(f"the {dynamics.model} model has no parameter columns to linearise")
        steps, columns = _time_dependent_steps(dynamics, states, t, 1e-13, parameters=parameters)
        parameter_steps = columns[..., 0]
    else:
        steps = step_transitions_along(dynamics, states, t)
    n_sc, K, m = states.shape[0], t.size - 1, len(specs)
    if len(spacecraft) != n_sc or len(observable_names) != m:
        raise InputError(
            f"got {n_sc} initial states for {len(spacecraft)} spacecraft names and {m} specs "
            f"for {len(observable_names)} observable names; give one name for each"
        )
    sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (K, m)).copy()
    available = np.broadcast_to(np.asarray(available, dtype=bool), (K, m)).copy()
    partials = np.zeros((K, m, 6 * n_sc))
    frame_rate_rad_s = dynamics.frame_rate_rad_s  # 1 / time_unit for the CRTBP, 0 inertial
    for j, spec in enumerate(specs):
        # the one measurement model (measurements/kernels.py), as the filter linearises it
        p = predict(spec, states[:, 1:], frame_rate_rad_s=frame_rate_rad_s)
        o_i, o_t = 6 * spec.initiator, 6 * spec.transponder  # their state blocks
        partials[:, j, o_i : o_i + 6] += p.partials_initiator
        partials[:, j, o_t : o_t + 6] += p.partials_transponder
    return ObservationArc(
        spacecraft=tuple(spacecraft),
        observable_names=tuple(observable_names),
        observables=tuple(spec.observable for spec in specs),
        t_s=t,
        states=states,
        stms=stms,
        steps=steps,
        partials=partials,
        sigma=sigma,
        available=available,
        units=dynamics.units,
        prior_sigma=np.asarray(prior_sigma, dtype=float).copy(),
        parameter_steps=parameter_steps,
    )
