"""Speed benchmarks of liaison, each against a baseline measured in the same run.

Run with ``python benchmarks/run.py`` (add ``--repeats N``). Prints a table of medians and
ratios; nothing here is a test. The machine is noisy, so every figure is a median of several
repeats and every speed-up is a ratio against a baseline timed in the same process.

Benchmarks
----------
propagation
    LUMIO and LPF (paper Table ICTable) with 6x6 STMs over 14 days on an hourly grid: liaison's
    numba propagator, single and as a batch of 100 perturbed copies, against
    ``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-12, plain Python right-hand side),
    the same tolerances for both.
campaign
    The built-in paper baseline (100 runs, 14 days, 60 s cadence, 12 states, range-only PN):
    ``run_campaign`` against a straightforward per-run EKF (benchmarks/reference_ekf.py:
    solve_ivp per measurement interval, numpy updates) on a few runs of the same inputs;
    medians, the per-run ratio, runs per second and the process's peak resident memory. The
    campaign streamed (``keep_runs=False``: as ``liaison run`` runs it, less the writing of its
    results file) and with every run's full-rate series kept in memory (the library's default),
    alternated.
campaign-file
    ``liaison run``'s campaign with its results file: the paper baseline's ``--file-runs`` runs
    (default 320: 20 default chunks of 16) streamed into a ``CampaignWriter`` (the file in a
    temporary directory; the writer converts each chunk and writes it in its own thread while
    the next chunk is filtered) against the same campaign streamed without a file, alternated;
    medians, what the file adds, seconds per 100 runs with the file (the issue's 10,000 runs
    in under 3 minutes need 1.8 s) and the file's size.
ephemeris
    The ephemeris model (DE405 Earth, Moon, Sun point masses and SRP, conical shadow; LUMIO
    and LPF from the paper's states mapped at 2024-04-18T21:00 TDB) against the CRTBP: a 14-day
    propagation with STMs on an hourly grid, single and a batch of 100, same tolerances (both
    integrate in the Earth-Moon canonical units); and the ephemeris evaluation's share of the
    propagation time: a fixed-step propagation (known number of right-hand sides, 12 per
    step) against a numba loop evaluating the Moon and Sun that many times.
ephemeris-campaign
    The paper's HFMres campaign (scenarios/paper/ephemeris.yaml: DE405, SRP, conical shadow,
    time-derived ranging, 100 runs, 14 days, 60 s) against the same campaign in the CRTBP
    (scenarios/paper/time_derived.yaml), ``run_campaign`` of each alternated in this process;
    medians, the ratio (issue 12: <= 2x), the filter's propagation (its lanes integrator on a
    sample of steps with the campaign's rows, scaled) and the Moon + Sun evaluations (once per
    stage per 8 lanes: groups x epochs x 12 stages x substeps, a numba loop of
    ``body_positions`` on a sample, scaled); both one thread, as shares of the campaign's
    thread time (wall time x numba threads).
sweep
    ``liaison sweep`` (a subprocess, as a user runs it) of N cases of the paper baseline
    (14 days, R runs each; the range sigma 1, 1.73, 3, 5.2, ... m, so every case does the same
    work) with ``--workers 1`` (one core) against ``--workers 2`` (this process and a spawned
    worker, one numba thread each), and ``--workers 2`` against ``--workers 1 --threads 2``
    (one case at a time on both cores by numba threads); medians and minima of the wall time
    over alternated repeats (``--sweep-cases N --sweep-runs R``, default 4 and 20).
nees
    The filter kernel's NEES of one group of 4 runs of the paper's 12 states: the run-time-sized
    ``nees_lanes`` against ``nees_group`` (which takes the form with compile-time sizes, the
    same bits), each in a numba loop of many calls, thread CPU time per call, alternated.
ccsds
    Reading a 14-day, 60 s TDM of one link (RANGE and DOPPLER_INSTANTANEOUS: 40,320 records,
    issue 13's "< 1 s") with ``liaison_cli.ccsds.read_tdm``, against the floor of reading the
    same file's text and splitting its lines; ccsds-ndm (the independent parser of the tests,
    if installed) on a one-day TDM, per record; writing that TDM; an OEM of the same span
    (20,160 states) written and read.
dask
    The CI sweep (scenarios/ci/ci_sweep.yaml) as a user runs it, ``liaison sweep
    --scheduler local:2`` (a Dask LocalCluster of two worker processes, started and closed by
    the command) against ``--workers 2`` (the local pool), alternated; medians, and the
    overhead of Dask as a fraction of the local pool's wall time (issue 14: <= 15 %). With
    ``--dask-sweep paper`` the same on the sweep benchmark's 14-day cases instead.
transfer
    What crosses between a sweep's client and a worker per case (docs/design/distributed.md):
    the pickled task (the function and the case's scenario text) and the pickled outcome,
    both the whole campaign (before issue 14) and the packed part file (now); the lane's
    time to pack and the client's time to write the part file either way. ``--transfer-case
    ci`` (a 12-hour CI sweep case) or ``paper`` (the paper baseline: 100 runs, 14 days).
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import os
import resource
import statistics
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from liaison_cli.dynamics.crtbp import CrtbpSystem
from liaison_cli.dynamics.propagate import propagate_nd

LUMIO = np.array([1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0])
LPF = np.array([0.98512134, 0.00147649, 0.00492546, -0.87329730, -1.61190048, 0.0])
TOL = 1e-12


def median_time(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls, s."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def alternated_medians(fns: tuple[Callable[[], object], ...], repeats: int) -> list[float]:
    """Median wall time of each of ``fns`` over ``repeats`` rounds, s: every round calls each
    once, the order reversed every other round so that the machine's load hits all alike, and
    collects garbage after each call so that each starts from the same heap."""
    times: list[list[float]] = [[] for _ in fns]
    for repeat in range(repeats):
        order = list(zip(fns, times, strict=True))
        for fn, own in order if repeat % 2 == 0 else order[::-1]:
            start = time.perf_counter()
            fn()
            own.append(time.perf_counter() - start)
            gc.collect()
    return [statistics.median(own) for own in times]


def scipy_propagation(system: CrtbpSystem, state: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The baseline: solve_ivp on state + STM with a plain Python right-hand side."""
    mu = system.mass_ratio

    def rhs(_t, y):
        x, yy, z, vx, vy, vz = y[:6]
        r1 = ((x + mu) ** 2 + yy**2 + z**2) ** 0.5
        r2 = ((x - 1 + mu) ** 2 + yy**2 + z**2) ** 0.5
        c1, c2 = (1 - mu) / r1**3, mu / r2**3
        acc = [
            2 * vy + x - c1 * (x + mu) - c2 * (x - 1 + mu),
            -2 * vx + yy - (c1 + c2) * yy,
            -(c1 + c2) * z,
        ]
        d1, d2 = (x + mu, yy, z), (x - 1 + mu, yy, z)
        G = [
            [
                3 * c1 / r1**2 * d1[i] * d1[j]
                + 3 * c2 / r2**2 * d2[i] * d2[j]
                - (c1 + c2) * (i == j)
                + (i == j and i < 2)
                for j in range(3)
            ]
            for i in range(3)
        ]
        A = np.zeros((6, 6))
        A[:3, 3:] = np.eye(3)
        A[3:, :3] = G
        A[3, 4], A[4, 3] = 2.0, -2.0
        phi = y[6:].reshape(6, 6)
        return np.concatenate([[vx, vy, vz], acc, (A @ phi).ravel()])

    y0 = np.concatenate([state, np.eye(6).ravel()])
    return solve_ivp(rhs, (t[0], t[-1]), y0, method="DOP853", rtol=TOL, atol=TOL, t_eval=t).y


def bench_propagation(repeats: int) -> list[tuple[str, float, str]]:
    system = CrtbpSystem.earth_moon()
    t = np.linspace(0.0, 14 * 86400.0 / system.units.time_s, 14 * 24 + 1)
    rng = np.random.default_rng(1)
    rows = []
    for name, state in (("LUMIO", LUMIO), ("LPF", LPF)):
        batch = state + rng.normal(0.0, 1e-6, (100, 6))
        propagate_nd(system, batch[:2], t[:3], with_stm=True)  # compile / load the numba cache
        t_scipy = median_time(lambda s=state: scipy_propagation(system, s, t), max(3, repeats // 2))
        t_single = median_time(
            lambda s=state: propagate_nd(system, s, t, with_stm=True, rtol=TOL, atol=TOL), repeats
        )
        t_batch = median_time(
            lambda b=batch: propagate_nd(system, b, t, with_stm=True, rtol=TOL, atol=TOL), repeats
        )
        per_batch = t_batch / batch.shape[0]
        rows += [
            (f"{name}: scipy solve_ivp, one propagation", t_scipy, "1x (baseline)"),
            (f"{name}: liaison, one propagation", t_single, f"{t_scipy / t_single:.0f}x"),
            (
                f"{name}: liaison, batch of 100 (per propagation)",
                per_batch,
                f"{t_scipy / per_batch:.0f}x",
            ),
        ]
    return rows


def _body_evaluation_loop():
    """A numba loop of ``body_positions`` over sample times (the Moon + Sun cost alone)."""
    import numba

    from liaison_cli.dynamics.ephemeris_data import body_positions

    @numba.njit
    def evaluate_bodies(params, base, t):
        total = 0.0
        for i in range(t.shape[0]):
            total += body_positions(params, base, t[i])[0]
        return total

    return evaluate_bodies


def bench_ephemeris(repeats: int) -> list[tuple[str, float, str]]:
    from liaison_cli.dynamics.ephemeris import P_TABLE, EphemerisSystem, SpacecraftSurface
    from liaison_cli.dynamics.propagate import propagate

    evaluate_bodies = _body_evaluation_loop()

    crtbp = CrtbpSystem.earth_moon()
    span = 14 * 86400.0
    t_s = np.linspace(0.0, span, 14 * 24 + 1)
    t_nd = t_s / crtbp.units.time_s
    epoch = (2460418.5, 0.875800759168373)  # 2024-04-18T21:00:00 UTC in TDB (ERFA)
    surfaces = {
        "LUMIO": SpacecraftSurface(reflectivity=1.08, area_m2=0.41, mass_kg=22.0),
        "LPF": SpacecraftSurface(reflectivity=1.8, area_m2=3.0, mass_kg=280.0),
    }
    rng = np.random.default_rng(1)
    rows = []
    for name, state_nd in (("LUMIO", LUMIO), ("LPF", LPF)):
        eph = EphemerisSystem.create(
            "de405",
            epoch_tdb_jd=epoch,
            span_s=(0.0, span),
            solar_radiation_pressure=True,
            shadow="conical",
            spacecraft=surfaces[name],
        )
        # the paper's CRTBP state through the instantaneous Earth-Moon frame at the epoch
        x0 = eph.em_synodic_to_geocentric(state_nd)
        batch_nd = state_nd + rng.normal(0.0, 1e-6, (100, 6))
        batch_si = eph.em_synodic_to_geocentric(batch_nd)
        propagate_nd(crtbp, batch_nd[:2], t_nd[:3], with_stm=True)  # compile / load the cache
        propagate(eph, batch_si[:2], t_s[:3], with_stm=True)
        kw = {"with_stm": True, "rtol": TOL, "atol": TOL}
        t_crtbp = median_time(partial(propagate_nd, crtbp, state_nd, t_nd, **kw), repeats)
        t_eph = median_time(partial(propagate, eph, x0, t_s, **kw), repeats)
        b_crtbp = median_time(partial(propagate_nd, crtbp, batch_nd, t_nd, **kw), repeats)
        b_eph = median_time(partial(propagate, eph, batch_si, t_s, **kw), repeats)
        # the share: a fixed-step propagation does 12 right-hand sides per step
        steps = 8
        t_fixed = median_time(
            partial(propagate, eph, x0, t_s, with_stm=True, steps_per_interval=steps), repeats
        )
        n_rhs = 12 * steps * (t_s.size - 1)
        params = eph.kernel_params
        base = int(params[P_TABLE])
        times = np.linspace(0.0, span, n_rhs)
        evaluate_bodies(params, base, times[:10])
        t_bodies = median_time(partial(evaluate_bodies, params, base, times), repeats)
        rows += [
            (f"{name}: CRTBP, one 14-day propagation", t_crtbp, "1x (baseline)"),
            (
                f"{name}: ephemeris + SRP, one propagation",
                t_eph,
                f"{t_eph / t_crtbp:.2f}x the time",
            ),
            (f"{name}: CRTBP, batch of 100 (per propagation)", b_crtbp / 100, "1x (baseline)"),
            (
                f"{name}: ephemeris + SRP, batch of 100 (per propagation)",
                b_eph / 100,
                f"{b_eph / b_crtbp:.2f}x the time",
            ),
            (f"{name}: ephemeris, fixed {steps} steps/hour ({n_rhs} RHS)", t_fixed, ""),
            (
                f"{name}:   of which Moon + Sun evaluations ({n_rhs})",
                t_bodies,
                f"{100 * t_bodies / t_fixed:.0f}% share",
            ),
        ]
    return rows


def bench_ephemeris_campaign(repeats: int) -> list[tuple[str, float, str]]:
    import numba

    from liaison_cli.campaign.inputs import prepare_shared
    from liaison_cli.campaign.monte_carlo import run_campaign
    from liaison_cli.dynamics.ephemeris import P_TABLE
    from liaison_cli.dynamics.lanes import LANE_SCRATCH_SIZE, LANES, integrate_fixed_lanes
    from liaison_cli.scenario import load_scenario
    from liaison_cli.scenario.assemble import assemble_campaign

    evaluate_bodies = _body_evaluation_loop()
    paper = Path(__file__).resolve().parents[1] / "scenarios" / "paper"
    crtbp, _ = assemble_campaign(load_scenario(paper / "time_derived.yaml"))
    eph, _ = assemble_campaign(load_scenario(paper / "ephemeris.yaml"))
    for setup in (crtbp, eph):
        run_campaign(setup, n_runs=2)  # compile / load the numba cache
    t_crtbp, t_eph = [], []
    for _ in range(repeats):  # alternated, so that the machine's load hits both alike
        for setup, times in ((crtbp, t_crtbp), (eph, t_eph)):
            start = time.perf_counter()
            run_campaign(setup)
            times.append(time.perf_counter() - start)
    med_crtbp, med_eph = statistics.median(t_crtbp), statistics.median(t_eph)
    shared = prepare_shared(eph, seed=0)
    # the filter's lanes evaluate the Moon and Sun once per stage for LANES trajectories with
    # the same table (all of a campaign's): one evaluation per stage per group of lanes
    n_groups = -(-eph.monte_carlo.n_runs * len(eph.spacecraft) // LANES)
    n_rhs = n_groups * shared.t_meas.size * 12 * eph.filter.substeps
    params = eph.truth_dynamics.kernel_params[0]
    base = int(params[P_TABLE])
    sample = np.linspace(0.0, eph.duration_s, 2_000_000)
    evaluate_bodies(params, base, sample[:10])
    t_sample = median_time(partial(evaluate_bodies, params, base, sample), repeats)
    t_bodies = t_sample * n_rhs / sample.size
    # the filter's propagation alone: the lanes integrator over a sample of the arc's steps
    # (8 lanes with the campaign's rows and states, STMs), scaled to the campaign's
    dynamics = eph.filter_dynamics
    rows = np.atleast_2d(dynamics.kernel_params)
    lanes_rows = np.ascontiguousarray(rows[np.arange(LANES) % rows.shape[0]])
    y = np.zeros((42, LANES))
    y[:6] = dynamics.units.state_from_si(shared.truth[np.arange(LANES) % rows.shape[0], 0]).T
    y[6::7] = 1.0
    y0 = np.ascontiguousarray(y.ravel())
    K, S = np.empty((13, 42 * LANES)), np.zeros(LANE_SCRATCH_SIZE)
    n_sample = 2000
    h = eph.duration_s / shared.t_meas.size / dynamics.units.time_s / eph.filter.substeps

    def lanes_sample(n: int) -> None:
        integrate_fixed_lanes(
            dynamics.model_id, lanes_rows, y0.copy(), 0.0, n * h, n, True, False, K, S
        )

    lanes_sample(2)
    n_steps = n_groups * shared.t_meas.size * eph.filter.substeps
    t_lanes = median_time(partial(lanes_sample, n_sample), repeats) * n_steps / n_sample
    # the samples run on one thread, the campaign on numba's threads: shares of its thread time
    thread_s = med_eph * numba.get_num_threads()
    return [
        (f"CRTBP paper campaign, time-derived, {crtbp.monte_carlo.n_runs} runs", med_crtbp,
         "1x (baseline)"),
        (f"ephemeris (HFMres) campaign, {eph.monte_carlo.n_runs} runs", med_eph,
         f"{med_eph / med_crtbp:.2f}x the time"),
        (f"  of which Moon + Sun evaluations ({n_rhs:,}: per stage per {LANES} lanes, scaled)",
         t_bodies,
         f"{100 * t_bodies / thread_s:.0f}% of {numba.get_num_threads()} threads' time"),
        (f"  of which the filter's propagation ({n_steps:,} steps of {LANES} lanes, scaled)",
         t_lanes, f"{100 * t_lanes / thread_s:.0f}% of it; Moon + Sun "
         f"{100 * t_bodies / t_lanes:.0f}% of this"),
    ]  # fmt: skip


def bench_nees(repeats: int, calls: int = 200_000) -> list[tuple[str, float, str]]:
    import numba

    from liaison_cli.estimation import consistency as cs

    @numba.njit
    def loop_generic(P, e, L, d, z, out, calls):
        total = 0.0
        for _ in range(calls):
            cs.nees_lanes(P, e, L, d, z, out)
            total += out[0]
        return total

    @numba.njit
    def loop_fixed(P, e, L, d, z, work, out, calls):
        total = 0.0
        for _ in range(calls):
            cs.nees_group(P, e, L, d, z, work, out)
            total += out[0]
        return total

    n, nl = 12, cs.FIXED_NEES_LANES
    rng = np.random.default_rng(0)
    A = rng.standard_normal((nl, n, n))
    P = A @ np.swapaxes(A, 1, 2) + n * np.eye(n)
    e = rng.standard_normal((nl, n))
    out = np.empty(nl)
    L, d, z = np.empty((n, n, nl)), np.empty((n, nl)), np.empty((n, nl))
    work = np.empty(cs.nees_fixed_work_size(n, nl))
    generic = partial(loop_generic, P, e, L, d, z, out)
    fixed = partial(loop_fixed, P, e, L, d, z, work, out)
    generic(10), fixed(10)  # compile
    times: dict[str, list[float]] = {"generic": [], "fixed": []}
    for _ in range(repeats):
        for name, fn in (("generic", generic), ("fixed", fixed)):
            start = time.thread_time()
            fn(calls)
            times[name].append((time.thread_time() - start) / calls)
    t_generic = statistics.median(times["generic"])
    t_fixed = statistics.median(times["fixed"])
    return [
        (f"nees_lanes, {nl} x {n}x{n}: {t_generic * 1e6:.3f} us a call", t_generic, "1x"),
        (
            f"nees_group (compiled sizes), {nl} x {n}x{n}: {t_fixed * 1e6:.3f} us a call",
            t_fixed,
            f"{t_generic / t_fixed:.2f}x",
        ),
    ]


def bench_campaign(repeats: int, reference_runs: int) -> list[tuple[str, float, str]]:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from reference_ekf import reference_ekf_run

    from liaison_cli.campaign.monte_carlo import (
        prepare_campaign,
        run_campaign,
    )
    from liaison_cli.scenario import load_default_scenario
    from liaison_cli.scenario.assemble import assemble_campaign

    setup, _ = assemble_campaign(load_default_scenario())
    n_runs = setup.monte_carlo.n_runs
    run_campaign(setup, n_runs=2)  # compile / load the numba cache
    # Streamed (keep_runs=False) is the campaign as `liaison run` runs it (without its results
    # file): chunks of runs through one set of buffers, statistics accumulated. Kept (the
    # library's default) also
    # holds every run's full-rate series in memory (450 MB here, fresh pages each call).
    # Alternated (the order swapped every repeat), so that the machine's load hits both alike.
    t_ours, t_kept = alternated_medians(
        (partial(run_campaign, setup, keep_runs=False), partial(run_campaign, setup)), repeats
    )
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    inp = prepare_campaign(setup, n_runs=reference_runs, seed=setup.monte_carlo.seed)
    start = time.perf_counter()
    for run in range(reference_runs):
        reference_ekf_run(setup, inp, run)
    t_ref_per_run = (time.perf_counter() - start) / reference_runs
    per_run = t_ours / n_runs
    return [
        (
            f"reference EKF (solve_ivp + numpy), per run, {reference_runs} runs",
            t_ref_per_run,
            "1x (baseline)",
        ),
        (
            f"liaison run_campaign, {n_runs} runs, streamed as `liaison run` (wall)",
            t_ours,
            f"{n_runs / t_ours:.1f} runs/s",
        ),
        ("  per run", per_run, f"{t_ref_per_run / per_run:.0f}x"),
        (
            f"liaison run_campaign, {n_runs} runs, every run's series kept (wall)",
            t_kept,
            f"{t_ref_per_run * n_runs / t_kept:.0f}x",
        ),
        ("peak resident memory of this process [MiB]", peak_mib, ""),
    ]


def bench_campaign_file(repeats: int, n_runs: int) -> list[tuple[str, float, str]]:
    import tempfile

    import liaison_cli
    from liaison_cli.campaign.monte_carlo import run_campaign
    from liaison_cli.results.campaign_writer import CampaignWriter
    from liaison_cli.scenario import load_default_scenario
    from liaison_cli.scenario.assemble import assemble_campaign

    scenario = load_default_scenario()
    setup, _ = assemble_campaign(scenario)
    run_campaign(setup, n_runs=2, keep_runs=False)  # compile / load the numba cache
    sizes = []
    with tempfile.TemporaryDirectory(prefix="liaison-bench-") as directory:
        path = Path(directory) / "campaign.h5"

        def to_file() -> None:
            writer = CampaignWriter(
                path,
                scenario_text="benchmark",
                resolved_parameters={},
                software_version=liaison_cli.__version__,
            )
            with writer:
                result = run_campaign(setup, n_runs=n_runs, sink=writer, keep_runs=False)
                writer.finish(result)
            sizes.append(path.stat().st_size)

        bare = partial(run_campaign, setup, n_runs=n_runs, keep_runs=False)
        t_bare, t_file = alternated_medians((bare, to_file), repeats)
    return [
        (f"run_campaign, {n_runs} runs, streamed, no file (wall)", t_bare, "1x (baseline)"),
        (
            f"run_campaign, {n_runs} runs, streamed into its results file (wall)",
            t_file,
            f"{t_file / t_bare:.2f}x",
        ),
        ("  with the file, per 100 runs", t_file * 100 / n_runs, "<= 1.8 s for 10,000 in 3 min"),
        ("  results file [MB]", sizes[-1] / 1e6, f"{sizes[-1] / n_runs / 1e3:.0f} kB a run"),
    ]


def bench_sweep(repeats: int, n_cases: int, runs: int) -> list[tuple[str, float, str]]:
    import subprocess
    import tempfile

    repo = Path(__file__).resolve().parents[1]
    sigmas = ", ".join(f"{3.0 ** (i / 2):.3g}" for i in range(n_cases))
    # (label, extra options): --workers 1 is one core, the baseline of the pool's speed-up
    configs = (
        ("--workers 1 (one core)", ["--workers", "1"]),
        ("--workers 2 (two cores, one numba thread each)", ["--workers", "2"]),
        ("--workers 1 --threads 2 (two cores by threads)", ["--workers", "1", "--threads", "2"]),
    )
    times: dict[str, list[float]] = {label: [] for label, _ in configs}
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "bench_sweep.yaml"
        sweep.write_text(
            f"name: bench-sweep\nbase: {repo / 'scenarios/paper/baseline.yaml'}\nruns: {runs}\n"
            f"axes:\n  links[0].sigma.range_m: [{sigmas}]\n"
        )
        for _ in range(repeats):
            for label, options in configs:
                out = Path(tmp) / "out.h5"
                out.unlink(missing_ok=True)
                command = [
                    sys.executable,
                    "-m",
                    "liaison_cli",
                    "sweep",
                    str(sweep),
                    "-o",
                    str(out),
                    *options,
                ]
                env = {**os.environ, "PYTHONPATH": str(repo)}
                start = time.perf_counter()
                subprocess.run(command, env=env, check=True, stdout=subprocess.DEVNULL)
                times[label].append(time.perf_counter() - start)
    base = statistics.median(times[configs[0][0]])
    one_loop, two_loops = _two_process_loops()
    rows = [
        (
            "two CPU-bound processes at once (2 cores = an idle machine)",
            two_loops,
            f"{2.0 * one_loop / two_loops:.2f} cores",
        )
    ]
    for i, (label, _) in enumerate(configs):
        median = statistics.median(times[label])
        ratio = "1x (baseline)" if i == 0 else f"{median / base:.2f}x the time"
        rows.append((f"{n_cases} cases x {runs} runs x 14 days, {label}", median, ratio))
        rows.append((f"  fastest of {repeats}", min(times[label]), ""))
    two = statistics.median(times[configs[1][0]])
    threads = statistics.median(times[configs[2][0]])
    rows.append(("  --workers 2 against --threads 2", two, f"{two / threads:.2f}x the time"))
    return rows


def bench_ccsds(repeats: int) -> list[tuple[str, float, str]]:
    import tempfile

    from liaison_cli.ccsds import (
        Epochs,
        Header,
        Oem,
        OemSegment,
        Tdm,
        TdmSegment,
        read_oem,
        read_tdm,
        write_oem,
        write_tdm,
    )

    def tdm_of(days: float) -> Tdm:
        start = Epochs.parse_one("2024-04-18T21:00:00", "UTC")
        t = np.arange(0.0, days * 86400.0, 60.0)
        epochs = start.offset_by(t, decimals=3)
        rng = np.random.default_rng(13)
        segment = TdmSegment(
            participants=("LUMIO", "LPF"),
            time_system="UTC",
            range_epochs=epochs,
            range_m=7.0e7 + 1.0e6 * np.sin(t / 86400.0) + rng.normal(0.0, 1.0, t.size),
            range_sigma_m=1.0,
            range_rate_epochs=epochs,
            range_rate_m_s=11.6 * np.cos(t / 86400.0) + rng.normal(0.0, 1e-3, t.size),
            range_rate_sigma_m_s=1e-3,
        )
        return Tdm(header=Header(creation_date=start, originator="LIAISON"), segments=(segment,))

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tdm = tdm_of(14.0)
        n_records = len(tdm.segments[0].range_epochs) + len(tdm.segments[0].range_rate_epochs)
        path = Path(tmp) / "link.tdm"
        t_write = median_time(lambda: path.write_text(write_tdm(tdm)), repeats)
        t_floor = median_time(lambda: path.read_text().splitlines(), repeats)
        t_read = median_time(lambda: read_tdm(path), repeats)
        rows += [
            (
                f"read text + split lines, 14-day TDM ({n_records:,} records)",
                t_floor,
                "1x (baseline)",
            ),
            (
                f"liaison read_tdm, 14-day TDM ({n_records:,} records)",
                t_read,
                f"{t_read / t_floor:.1f}x the floor",
            ),
            ("liaison write_tdm, same TDM", t_write, ""),
        ]
        # what `liaison estimate` does with it: read, then map to the scenario's observables
        # with the UTC epochs converted to TDB seconds past the scenario epoch
        # (the baseline scenario with range and range-rate measured, records from t = 60 s)
        from liaison_cli.scenario import load_scenario_text
        from liaison_cli.scenario.assemble import assemble_campaign
        from liaison_cli.scenario.tracking_reader import tracking_from_tdm

        baseline = (Path(__file__).parents[1] / "scenarios/paper/baseline.yaml").read_text()
        both = baseline.replace("measurements: [range]", "measurements: [range, range_rate]")
        setup = assemble_campaign(load_scenario_text(both))[0]
        first = Epochs.parse_one("2024-04-18T21:01:00", "UTC")
        seg = tdm.segments[0]
        shifted = TdmSegment(
            participants=seg.participants,
            time_system="UTC",
            range_epochs=first.offset_by(np.arange(len(seg.range_epochs)) * 60.0, decimals=3),
            range_m=seg.range_m,
            range_sigma_m=seg.range_sigma_m,
            range_rate_epochs=first.offset_by(np.arange(len(seg.range_m)) * 60.0, decimals=3),
            range_rate_m_s=seg.range_rate_m_s,
            range_rate_sigma_m_s=seg.range_rate_sigma_m_s,
        )
        imported = Path(tmp) / "import.tdm"
        imported.write_text(write_tdm(Tdm(header=tdm.header, segments=(shifted,))))
        t_import = median_time(lambda: tracking_from_tdm(setup, read_tdm(imported)), repeats)
        rows.append(
            (
                f"read_tdm + tracking_from_tdm (UTC -> TDB), {n_records:,} records",
                t_import,
                f"{t_import / t_floor:.1f}x the floor",
            )
        )
        try:
            from ccsds_ndm.ndm_io import NdmIo  # GPL-3: the test extra's reference parser
        except ImportError:
            NdmIo = None
        if NdmIo is not None:
            day = Path(tmp) / "day.tdm"
            day.write_text(write_tdm(tdm_of(1.0)))
            n_day = 2 * 1440
            t_ndm = median_time(lambda: NdmIo().from_path(day), max(1, min(repeats, 2))) / n_day
            t_ours = median_time(lambda: read_tdm(day), repeats) / n_day
            rows += [
                ("ccsds-ndm, one-day TDM, per record", t_ndm, "1x (baseline)"),
                ("liaison read_tdm, one-day TDM, per record", t_ours, f"{t_ndm / t_ours:.0f}x"),
            ]
        start = Epochs.parse_one("2024-04-18T21:00:00", "TDB")
        t = np.arange(0.0, 14 * 86400.0, 60.0)
        states = np.random.default_rng(14).normal(size=(t.size, 6)) * 1e5
        oem = Oem(
            header=Header(
                creation_date=Epochs.parse_one("2026-12-18T00:00:00", "UTC"), originator="LIAISON"
            ),
            segments=(
                OemSegment(
                    object_name="LUMIO",
                    object_id="LUMIO",
                    center_name="EARTH",
                    ref_frame="EME2000",
                    epochs=start.offset_by(t, decimals=3),
                    states_si=states,
                ),
            ),
        )
        oem_path = Path(tmp) / "truth.oem"
        t_oem_write = median_time(lambda: oem_path.write_text(write_oem(oem)), repeats)
        t_oem_read = median_time(lambda: read_oem(oem_path), repeats)
        rows += [
            (f"liaison write_oem, 14 days at 60 s ({t.size:,} states)", t_oem_write, ""),
            (f"liaison read_oem, 14 days at 60 s ({t.size:,} states)", t_oem_read, ""),
        ]
    return rows


def _sweep_wall_times(
    sweep: Path, configs: tuple[tuple[str, list[str]], ...], repeats: int, tmp: str
) -> dict[str, list[float]]:
    """Wall times of ``liaison sweep SWEEP`` (a subprocess, fresh output) per config,
    alternated over ``repeats``."""
    import subprocess

    repo = Path(__file__).resolve().parents[1]
    times: dict[str, list[float]] = {label: [] for label, _ in configs}
    for _ in range(repeats):
        for label, options in configs:
            out = Path(tmp) / "out.h5"
            out.unlink(missing_ok=True)
            command = [sys.executable, "-m", "liaison_cli", "sweep", str(sweep), "-o", str(out)]
            env = {**os.environ, "PYTHONPATH": str(repo)}
            start = time.perf_counter()
            subprocess.run(
                [*command, *options],
                env=env,
                check=True,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            times[label].append(time.perf_counter() - start)
    return times


def bench_dask(repeats: int, which: str, n_cases: int, runs: int) -> list[tuple[str, float, str]]:
    import tempfile

    repo = Path(__file__).resolve().parents[1]
    configs = (
        ("--workers 2 (local pool)", ["--workers", "2"]),
        ("--scheduler local:2 (Dask LocalCluster)", ["--scheduler", "local:2"]),
    )
    with tempfile.TemporaryDirectory() as tmp:
        if which == "ci":
            sweep, what = (
                repo / "scenarios" / "ci" / "ci_sweep.yaml",
                "CI sweep (4 x 6 runs x 12 h)",
            )
        else:
            sweep = Path(tmp) / "bench_sweep.yaml"
            sigmas = ", ".join(f"{3.0 ** (i / 2):.3g}" for i in range(n_cases))
            sweep.write_text(
                f"name: bench-sweep\nbase: {repo / 'scenarios/paper/baseline.yaml'}\n"
                f"runs: {runs}\naxes:\n  links[0].sigma.range_m: [{sigmas}]\n"
            )
            what = f"{n_cases} cases x {runs} runs x 14 days"
        load_before = os.getloadavg()[0]
        times = _sweep_wall_times(sweep, configs, repeats, tmp)
    pool, dask = (statistics.median(times[label]) for label, _ in configs)
    fastest = [min(times[label]) for label, _ in configs]
    for label, _ in configs:  # the spread, and how busy the machine was
        print(f"  {label}: " + ", ".join(f"{t:.2f}" for t in times[label]) + " s")
    print(f"  load average (1 min) {load_before:.2f} before, {os.getloadavg()[0]:.2f} after")
    return [
        (f"{what}, {configs[0][0]}", pool, "1x (baseline)"),
        (f"  fastest of {repeats}", fastest[0], ""),
        (f"{what}, {configs[1][0]}", dask, f"{100.0 * (dask / pool - 1.0):+.0f} % overhead"),
        (
            f"  fastest of {repeats}",
            fastest[1],
            f"{100.0 * (fastest[1] / fastest[0] - 1.0):+.0f} %",
        ),
    ]


def bench_transfer(repeats: int, which: str) -> list[tuple[str, float, str]]:
    import pickle
    import tempfile

    import cloudpickle

    from liaison_cli.campaign.dask_executor import _OnWorker, worker_identity
    from liaison_cli.campaign.executors import CaseTask
    from liaison_cli.campaign.sweep import CaseWork, run_case
    from liaison_cli.results.sweep_file import (
        STATUS_OK,
        CaseSource,
        SweepCaseRecord,
        pack_case,
        store_case,
        store_packed_case,
        write_sweep,
    )
    from liaison_cli.scenario.sweep_reader import load_sweep, prepare_case

    repo = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        if which == "ci":
            sweep = load_sweep(repo / "scenarios" / "ci" / "ci_sweep.yaml")
        else:
            path = Path(tmp) / "paper.yaml"
            path.write_text(
                f"name: paper\nbase: {repo / 'scenarios/paper/baseline.yaml'}\n"
                "axes:\n  links[0].cadence_s: [60]\n"
            )
            sweep = load_sweep(path)
        case = sweep.cases[0]
        runs = sweep.case_runs[case.name]
        task = CaseTask(
            name=case.name, payload=(sweep.case_texts[case.name], case.name), n_runs=runs
        )
        runner = _OnWorker(
            CaseWork(prepare_case, pack_case), "liaison-sweep-0", worker_identity(), 1
        )
        task_bytes = len(cloudpickle.dumps((runner, task), protocol=5))
        whole = run_case(task, prepare_case)
        start = time.perf_counter()
        whole_bytes = len(pickle.dumps(whole, protocol=5))
        t_dumps = time.perf_counter() - start
        t_pack, packed = [], None
        for _ in range(repeats):
            start = time.perf_counter()
            packed = pack_case(whole.result, whole.extra)
            t_pack.append(time.perf_counter() - start)
        outcome = dataclasses.replace(whole, result=packed, extra=None)
        packed_bytes = len(pickle.dumps(outcome, protocol=5))
        t_whole, t_packed = [], []
        for i in range(repeats):
            start = time.perf_counter()
            store_case(whole.result, whole.extra, output=str(Path(tmp) / f"w{i}.h5"))
            t_whole.append(time.perf_counter() - start)
            start = time.perf_counter()
            store_packed_case(
                packed, output=str(Path(tmp) / f"p{i}.h5"), fingerprint=packed.fingerprint
            )
            t_packed.append(time.perf_counter() - start)
        part = store_packed_case(
            packed, output=str(Path(tmp) / "m.h5"), fingerprint=packed.fingerprint
        )
        record = SweepCaseRecord(
            name=case.name,
            index=0,
            status=STATUS_OK,
            fingerprint=packed.fingerprint,
            seed=case.seed,
            n_runs=runs,
            overrides=dict(case.overrides),
        )
        t_merge = []
        for i in range(repeats):
            start = time.perf_counter()
            write_sweep(
                Path(tmp) / f"sweep{i}.h5",
                sweep_name=sweep.name,
                sweep_text=sweep.text,
                base_text=sweep.base_text,
                sweep_seed=sweep.seed,
                seeds=sweep.seeds,
                mode=sweep.mode,
                software_version="bench",
                cases=[(record, CaseSource(Path(part)))],
            )
            t_merge.append(time.perf_counter() - start)
    label = f"{which} case ({runs} runs)"
    mb = 1e6
    return [
        (f"{label}: task, client -> worker [MB]", task_bytes / mb, ""),
        (
            f"{label}: whole campaign, worker -> client [MB]",
            whole_bytes / mb,
            f"dumps {t_dumps:.2f} s",
        ),
        (
            f"{label}: packed part file, worker -> client [MB]",
            packed_bytes / mb,
            f"{whole_bytes / packed_bytes:.0f}x smaller",
        ),
        (f"{label}: lane packs the part file [s]", statistics.median(t_pack), ""),
        (
            f"{label}: client writes the part, from the campaign [s]",
            statistics.median(t_whole),
            "1x (baseline)",
        ),
        (
            f"{label}: client writes the part, packed [s]",
            statistics.median(t_packed),
            f"{statistics.median(t_whole) / statistics.median(t_packed):.0f}x faster",
        ),
        (f"{label}: client merges it into the sweep file [s]", statistics.median(t_merge), ""),
        (f"{label}: case wall time in its lane [s]", whole.elapsed_s, ""),
    ]


def _two_process_loops() -> tuple[float, float]:
    """Return the wall times of one CPU-bound process and of two at once, s.

    Two at once take as long as one on 2 free cores; on a shared or throttled machine longer,
    and the sweep's workers cannot do better than that.
    """
    import subprocess

    # each process times its own loop (interpreter start-up excluded)
    code = (
        "import time; t = time.perf_counter(); sum(i * i for i in range(2 * 10**7)); "
        "print(time.perf_counter() - t)"
    )
    loop = [sys.executable, "-c", code]
    ones, twos = [], []
    for _ in range(3):  # medians: the machine is noisy
        ones.append(float(subprocess.run(loop, check=True, capture_output=True, text=True).stdout))
        procs = [subprocess.Popen(loop, stdout=subprocess.PIPE, text=True) for _ in range(2)]
        twos.append(max(float(proc.communicate()[0]) for proc in procs))
    return statistics.median(ones), statistics.median(twos)


def _print(rows: list[tuple[str, float, str]]) -> None:
    width = max(len(r[0]) for r in rows)
    print(f"{'benchmark':<{width}}  {'median [s]':>12}  {'speed-up':>14}")
    for label, seconds, ratio in rows:
        print(f"{label:<{width}}  {seconds:>12.6f}  {ratio:>14}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--repeats",
        type=int,
        default=5,
        help="repeats per timing (median); the sweep takes at most 3 unless --only sweep",
    )
    parser.add_argument(
        "--only",
        choices=(
            "propagation",
            "ephemeris",
            "ephemeris-campaign",
            "campaign",
            "campaign-file",
            "sweep",
            "nees",
            "ccsds",
            "dask",
            "transfer",
        ),
        help="one benchmark",
    )
    parser.add_argument("--dask-sweep", choices=("ci", "paper"), default="ci")
    parser.add_argument("--transfer-case", choices=("ci", "paper"), default="ci")
    parser.add_argument(
        "--reference-runs",
        type=int,
        default=2,
        help="runs of the per-run reference EKF (about a minute each)",
    )
    parser.add_argument(
        "--file-runs", type=int, default=320, help="runs of the campaign-file benchmark"
    )
    parser.add_argument("--sweep-cases", type=int, default=4, help="cases of the sweep benchmark")
    parser.add_argument("--sweep-runs", type=int, default=20, help="runs per sweep case")
    args = parser.parse_args()
    if args.only in (None, "campaign"):
        print(f"paper baseline campaign; liaison: median of {args.repeats} repeats")
        _print(bench_campaign(args.repeats, args.reference_runs))
    if args.only in (None, "campaign-file"):
        repeats = args.repeats if args.only == "campaign-file" else min(args.repeats, 3)
        print(f"paper baseline campaign with its results file; {repeats} alternated repeats")
        _print(bench_campaign_file(repeats, args.file_runs))
    if args.only in (None, "propagation"):
        print(
            f"14-day propagation with STMs, hourly output, rtol = atol = {TOL:g}; "
            f"medians of {args.repeats} repeats (scipy: {max(3, args.repeats // 2)})"
        )
        _print(bench_propagation(args.repeats))
    if args.only in (None, "ephemeris"):
        print(
            f"ephemeris model against the CRTBP: 14 days with STMs, hourly output, rtol = atol = "
            f"{TOL:g} (canonical units for both); medians of {args.repeats} repeats"
        )
        _print(bench_ephemeris(args.repeats))
    if args.only in (None, "ephemeris-campaign"):
        repeats = args.repeats if args.only == "ephemeris-campaign" else min(args.repeats, 3)
        print(f"ephemeris (HFMres) campaign against the CRTBP; {repeats} alternated repeats")
        _print(bench_ephemeris_campaign(repeats))
    if args.only in (None, "sweep"):
        repeats = args.repeats if args.only == "sweep" else min(args.repeats, 3)
        print(f"sweep on a local process pool; {repeats} alternated repeats")
        _print(bench_sweep(repeats, args.sweep_cases, args.sweep_runs))
    if args.only in (None, "nees"):
        print(f"filter NEES of one group, 4 runs; medians of {args.repeats} alternated repeats")
        _print(bench_nees(args.repeats))
    if args.only in (None, "ccsds"):
        print(f"CCSDS messages (KVN); medians of {args.repeats} repeats")
        _print(bench_ccsds(args.repeats))
    if args.only in (None, "dask"):
        print(
            "sweep on a Dask LocalCluster against the local pool; "
            f"{args.repeats} alternated repeats"
        )
        _print(bench_dask(args.repeats, args.dask_sweep, args.sweep_cases, args.sweep_runs))
    if args.only in (None, "transfer"):
        print(
            "bytes and times per case between a sweep's client and its workers; "
            f"median of {args.repeats}"
        )
        _print(bench_transfer(args.repeats, args.transfer_case))


if __name__ == "__main__":
    main()
