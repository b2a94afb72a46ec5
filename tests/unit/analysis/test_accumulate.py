"""Streamed campaign statistics (analysis/accumulate.py): the same numbers, bit for bit, whatever
the chunks of runs, as the full-array definitions they replaced, with memory that does not grow
with the runs.

The oracles below are the full-array formulas of analysis/statistics.py and analysis/crlb.py
as they were before the accumulators (commit 342f864), kept verbatim as the independent
method: numpy's own reductions over whole arrays.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from liaison_cli.analysis import statistics
from liaison_cli.analysis.accumulate import (
    CampaignAccumulator,
    ConsistencyAccumulator,
    EfficiencyAccumulator,
    MeasurementMean,
    RunMean,
    SpacecraftAccumulator,
    sum_of_squares,
    sum_over_components,
)
from liaison_cli.analysis.crlb import filter_efficiency, summarise_efficiency
from liaison_cli.campaign.monte_carlo import (
    campaign_crlb,
    prepare_campaign,
    run_campaign,
    summarise,
)
from liaison_cli.campaign.result import STATUS_OK
from liaison_cli.errors import InputError
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

PAPER = Path(__file__).resolve().parents[3] / "scenarios" / "paper"


# ---------------------------------------------------------------------------------------------
# Oracles: the full-array formulas before the accumulators (commit 342f864), verbatim
# ---------------------------------------------------------------------------------------------


def _nanmean(a, axis=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(a, axis=axis)


def old_rms_over_runs(values):
    return np.sqrt(_nanmean(np.sum(np.asarray(values) ** 2, axis=-1), axis=0))


def old_spacecraft_series(errors, sigmas):
    return {
        "position_rms_m": old_rms_over_runs(errors[..., :3]),
        "velocity_rms_m_s": old_rms_over_runs(errors[..., 3:]),
        "position_sigma_rms_m": old_rms_over_runs(sigmas[..., :3]),
        "velocity_sigma_rms_m_s": old_rms_over_runs(sigmas[..., 3:]),
    }


def old_consistency(t_s, measurement_t_s, nees, nis, n_states, after_s, ok_runs=None):
    """Return (nees_k, nis_k, nees mean, nis mean, undefined fraction, count) as before."""
    ok = np.all(np.isfinite(nees), axis=1) if ok_runs is None else np.asarray(ok_runs, bool)
    n_ok = int(ok.sum())
    with np.errstate(invalid="ignore"):
        nees_k = _nanmean(nees[ok], axis=0) if n_ok else np.full(nees.shape[1], np.nan)
        nis_runs = nis[ok].reshape(n_ok, nis.shape[1], -1) if n_ok else nis[:0]
        count = np.sum(np.isfinite(nis_runs), axis=(0, 2))
        nis_k = np.where(count > 0, np.nansum(nis_runs, axis=(0, 2)) / np.maximum(count, 1), np.nan)
    after, after_m = t_s >= after_s, measurement_t_s >= after_s
    nees_after = nees[ok][:, after]
    undefined = float(np.mean(np.isnan(nees_after))) if nees_after.size else 0.0
    nees_mean = float(_nanmean(nees_k[after])) if after.any() else float("nan")
    nis_mean = float(_nanmean(nis_k[after_m])) if after_m.any() else float("nan")
    return nees_k, nis_k, nees_mean, nis_mean, undefined, count


def old_ratio(errors, bound):
    a = np.mean(np.sum(errors**2, axis=-1), axis=-1)
    a = a[np.isfinite(a)]
    if a.size == 0 or not bound > 0:
        return float("nan"), float("nan")
    mean = float(np.mean(a))
    ratio = np.sqrt(mean) / bound
    se = 0.5 * ratio * float(np.std(a, ddof=1)) / np.sqrt(a.size) / mean if a.size > 1 else np.nan
    return float(ratio), float(se)


def old_efficiency(t_s, errors, position_bound_m, velocity_bound_m_s, after_s):
    after = np.asarray(t_s) >= after_s
    pos_bound = statistics.arc_rms(position_bound_m, after)
    vel_bound = statistics.arc_rms(velocity_bound_m_s, after)
    first = int(np.argmax(after)) if after.any() else after.size
    suffix = bool(np.all(after[first:]))
    e = np.asarray(errors, dtype=float)[:, slice(first, None) if suffix else after]
    return (*old_ratio(e[..., :3], pos_bound), *old_ratio(e[..., 3:], vel_bound))


# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------


def _same(a, b) -> bool:
    """Bit-identical, NaN included (and float fields of dataclasses, recursively)."""
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(
            _same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":  # bit patterns (-0.0 apart from 0.0); any NaN equals any NaN
        nan = np.isnan(a)
        return bool(
            np.array_equal(nan, np.isnan(b))
            and np.array_equal(a[~nan].view(np.int64), b[~nan].view(np.int64))
        )
    return bool(np.array_equal(a, b))


def _chunks(n_runs: int, sizes: list[int]) -> list[tuple[int, int]]:
    """Consecutive ``(lo, hi)`` covering ``n_runs`` with the given sizes (cycled)."""
    out, lo, i = [], 0, 0
    while lo < n_runs:
        hi = min(lo + sizes[i % len(sizes)], n_runs)
        out.append((lo, hi))
        lo, i = hi, i + 1
    return out


def _random_outputs(rng, n_runs, T, n_states, m, *, diverge=True):
    """Filter outputs of a made-up campaign: errors, sigmas, NEES, NIS, ok; with a run that
    fails (NaN from an epoch on, status not ok), an ok run with undefined NEES at some epochs
    and measurements absent (NaN NIS) at random."""
    scale = 10.0 ** rng.uniform(-4, 3, (1, 1, n_states))
    err = rng.standard_normal((n_runs, T, n_states)) * scale
    sig = np.abs(rng.standard_normal((n_runs, T, n_states))) * scale
    nees = rng.chisquare(n_states, (n_runs, T))
    nis = rng.chisquare(1, (n_runs, T - 1, m))
    nis[rng.random(nis.shape) < 0.3] = np.nan
    ok = np.ones(n_runs, bool)
    if diverge and n_runs >= 3:
        bad = int(rng.integers(n_runs))
        k = int(rng.integers(T))
        err[bad, k:] = sig[bad, k:] = nees[bad, k:] = np.nan
        nis[bad, max(k - 1, 0) :] = np.nan
        ok[bad] = False
        undefined = (bad + 1) % n_runs
        nees[undefined, rng.random(T) < 0.2] = np.nan
    return err, sig, nees, nis, ok


# ---------------------------------------------------------------------------------------------
# The numpy property the chunk invariance rests on (verified, not assumed)
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("n_runs", "T"), [(2, 2), (9, 3), (129, 100), (1000, 20161)])
def test_numpy_sums_outer_axis_rows_one_after_the_other(n_runs, T):
    """``np.sum(x, axis=0)`` of a C-contiguous ``(runs, T >= 2)`` array is the sequential
    ``((x0 + x1) + x2) + ...`` that RunMean computes; adding each chunk's ``sum(axis=0)``
    (pairwise within the chunk) is not, which is why the accumulators add rows."""
    rng = np.random.default_rng(n_runs)
    x = rng.chisquare(3, (n_runs, T)) * 10.0 ** rng.uniform(-6, 6, (n_runs, T))
    acc = np.zeros(T)
    for row in x:
        acc += row
    assert _same(np.sum(x, axis=0), acc)
    if n_runs == 1000:
        by_chunk = sum(x[lo : lo + 100].sum(axis=0) for lo in range(0, n_runs, 100))
        assert not _same(np.sum(x, axis=0), by_chunk)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), c=st.integers(1, 20), wide=st.integers(0, 6))
def test_sum_over_components_rounds_as_numpy_sum(seed, c, wide):
    """Column by column below 8 components, numpy's own sum from 8 on: the rounding of
    ``np.sum(v**2, axis=-1)`` either way, also on a block of a wider array."""
    rng = np.random.default_rng(seed)
    full = rng.standard_normal((3, 17, c + wide)) * 10.0 ** rng.uniform(-8, 8, c + wide)
    v = full[..., wide:]
    assert _same(sum_of_squares(v), np.sum(v**2, axis=-1))
    assert _same(sum_over_components(v**2), np.sum(v**2, axis=-1))


# ---------------------------------------------------------------------------------------------
# Equality with the full-array formulas, and chunk invariance, on random arrays
# ---------------------------------------------------------------------------------------------

outputs = st.fixed_dictionaries(
    {
        "seed": st.integers(0, 2**32 - 1),
        "n_runs": st.integers(1, 24),
        "T": st.integers(3, 40),  # K = T - 1 >= 2 (one epoch: see the test after next)
        "n_spacecraft": st.integers(1, 3),
        "n_parameters": st.integers(0, 2),
        "m": st.integers(1, 9),
    }
)


@settings(max_examples=150, deadline=None)
@given(case=outputs, sizes=st.lists(st.integers(1, 7), min_size=1, max_size=6))
def test_streamed_statistics_equal_the_full_array_formulas_whatever_the_chunks(case, sizes):
    rng = np.random.default_rng(case["seed"])
    n_runs, T, n_sc, m = case["n_runs"], case["T"], case["n_spacecraft"], case["m"]
    n = 6 * n_sc + case["n_parameters"]
    err, sig, nees, nis, ok = _random_outputs(rng, n_runs, T, n, m)
    t_s = np.arange(T) * 60.0
    after_s = float(t_s[int(rng.integers(T))])
    acc = CampaignAccumulator(t_s, t_s[1:], after_s=after_s, n_spacecraft=n_sc, n_states=n)
    for lo, hi in _chunks(n_runs, sizes):
        acc.add(err[lo:hi], sig[lo:hi], nees[lo:hi], nis[lo:hi], ok[lo:hi], first_run=lo)
    assert acc.n_runs == n_runs
    bound_p, bound_v = np.linspace(20.0, 1.0, T), np.linspace(1e-2, 1e-4, T)
    for s in range(n_sc):
        block = err[..., 6 * s : 6 * s + 6]
        series = acc.spacecraft[s].series()
        assert _same(series, old_spacecraft_series(block, sig[..., 6 * s : 6 * s + 6]))
        eff = summarise_efficiency(acc.efficiency[s], bound_p, bound_v)
        old = old_efficiency(t_s, block[ok], bound_p, bound_v, after_s)
        got = (eff.position, eff.position_standard_error, eff.velocity)
        assert _same(got + (eff.velocity_standard_error,), old)
    for p, rms in enumerate(acc.parameters):
        j = 6 * n_sc + p
        assert _same(rms.series(), old_rms_over_runs(err[..., j : j + 1]))
    summary, series = statistics.summarise_consistency(acc.consistency)
    nees_k, nis_k, nees_mean, nis_mean, undefined, count = old_consistency(
        t_s, t_s[1:], nees, nis, n, after_s, ok
    )
    assert _same(series["nees_mean"], nees_k) and _same(series["nis_mean"], nis_k)
    assert _same(acc.consistency.nis.count, count.astype(np.int64))
    assert _same(summary.nees_mean, nees_mean) and _same(summary.nis_mean, nis_mean)
    assert _same(summary.nees_undefined_fraction, undefined)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_runs=st.integers(1, 30),
    sizes=st.lists(st.integers(1, 9), min_size=1, max_size=5),
)
def test_every_summary_is_bit_identical_to_the_one_chunk_call(seed, n_runs, sizes):
    """The public full-array functions (one chunk) and a streamed accumulator agree on every
    field of every summary, for chunks down to one run."""
    rng = np.random.default_rng(seed)
    T, m = 30, 3
    err, sig, nees, nis, ok = _random_outputs(rng, n_runs, T, 6, m)
    t_s = np.arange(T) * 3600.0
    after_s, req = 10 * 3600.0, (5.0, 1e-2)
    sc = SpacecraftAccumulator(t_s, after_s)
    cons = ConsistencyAccumulator(t_s, t_s[1:], 6, after_s)
    eff = EfficiencyAccumulator(t_s, after_s)
    for lo, hi in _chunks(n_runs, sizes):
        sc.add(err[lo:hi], sig[lo:hi])
        cons.add(nees[lo:hi], nis[lo:hi], ok[lo:hi])
        eff.add(err[lo:hi], ok[lo:hi])
    assert _same(
        statistics.summarise_spacecraft(sc, req),
        statistics.spacecraft_summary(t_s, err, sig, after_s, req),
    )
    assert _same(
        statistics.summarise_consistency(cons),
        statistics.consistency_summary(t_s, t_s[1:], nees, nis, 6, after_s, ok_runs=ok),
    )
    bounds = np.linspace(10.0, 1.0, T), np.linspace(1e-3, 1e-5, T)
    assert _same(
        summarise_efficiency(eff, *bounds), filter_efficiency(t_s, err[ok], *bounds, after_s)
    )


def test_a_single_epoch_sums_runs_sequentially_within_the_rounding_bound():
    """With one epoch (``T = 1`` RMS, ``K = 1`` NIS) numpy reduced the whole run axis (and the
    measurement axis) as one contiguous vector, pairwise; the accumulators add run after
    run, as for every other length, so that chunks do not matter. Both are within the
    sequential-summation bound ``(n - 1) eps sum`` of the exact sum (math.fsum); measured
    difference between the two: up to 51 ulp at 10,000 runs."""
    rng = np.random.default_rng(5)
    for n_runs in (9, 100, 10_000):
        e = rng.standard_normal((n_runs, 1, 3))
        nis = rng.chisquare(1, (n_runs, 1, 2))
        sq = np.sum(e**2, axis=-1)[:, 0]
        exact_rms = np.sqrt(math.fsum(sq) / n_runs)
        exact_nis = math.fsum(nis.ravel()) / nis.size
        rms = statistics.rms_over_runs(e)[0]
        _, series = statistics.consistency_summary(
            np.zeros(1), np.zeros(1), np.ones((n_runs, 1)), nis, 6, 0.0
        )
        eps = np.finfo(float).eps
        assert abs(rms - exact_rms) <= (n_runs + 2) * eps * exact_rms
        assert abs(series["nis_mean"][0] - exact_nis) <= (nis.size + 1) * eps * exact_nis
        chunked = RunMean((1,))
        for lo, hi in _chunks(n_runs, [1, 3, 100]):
            chunked.add(sq[lo:hi, None])
        assert _same(np.sqrt(chunked.mean())[0], rms)


def test_default_ok_runs_are_those_with_finite_nees():
    rng = np.random.default_rng(7)
    _, _, nees, nis, _ = _random_outputs(rng, 12, 20, 6, 2)
    t_s = np.arange(20.0)
    old = old_consistency(t_s, t_s[1:], nees, nis, 6, 5.0)
    summary, series = statistics.consistency_summary(t_s, t_s[1:], nees, nis, 6, 5.0)
    assert _same(series["nees_mean"], old[0]) and _same(series["nis_mean"], old[1])
    assert _same(summary.nees_undefined_fraction, old[4]) and summary.nees_undefined_fraction == 0


def test_no_ok_run_gives_nan_series_as_before():
    t_s = np.arange(5.0)
    nees = np.full((3, 5), np.nan)
    nis = np.full((3, 4, 2), np.nan)
    summary, series = statistics.consistency_summary(t_s, t_s[1:], nees, nis, 6, 0.0)
    old = old_consistency(t_s, t_s[1:], nees, nis, 6, 0.0)
    assert np.all(np.isnan(series["nees_mean"])) and np.all(np.isnan(series["nis_mean"]))
    assert _same(series["nees_mean"], old[0]) and _same(series["nis_mean"], old[1])
    assert np.isnan(summary.nees_mean) and summary.nees_undefined_fraction == 0.0


def test_long_series_match_the_full_array_formulas():
    """A year at 30 min and 25 runs: rows of 17,521 epochs (numpy's pairwise blocks and
    buffers of 8,192 elements inside one run's reduction)."""
    rng = np.random.default_rng(11)
    err, sig, _, _, ok = _random_outputs(rng, 25, 17_521, 6, 2)
    t_s = np.arange(17_521) * 1800.0
    acc = SpacecraftAccumulator(t_s, 0.0)
    eff = EfficiencyAccumulator(t_s, 6 * 86400.0)
    for lo, hi in _chunks(25, [1, 4, 7]):
        acc.add(err[lo:hi], sig[lo:hi])
        eff.add(err[lo:hi], ok[lo:hi])
    assert _same(acc.series(), old_spacecraft_series(err, sig))
    bound = np.ones(17_521)
    got = summarise_efficiency(eff, bound, bound)
    old = old_efficiency(t_s, err[ok], bound, bound, 6 * 86400.0)
    assert _same((got.position, got.position_standard_error, got.velocity), old[:3])


# ---------------------------------------------------------------------------------------------
# On a real campaign, with constructed diverged runs
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def campaign():
    """Half a day of the paper's bias-estimated case (13 states), 8 runs; run 2 diverges at
    epoch 200 (NaN from there, status not ok), run 5 has undefined NEES at some epochs."""
    text = (PAPER / "bias_estimated.yaml").read_text()
    text = text.replace("duration_s: 1209600.0", "duration_s: 43200.0")
    text = text.replace("runs: 100 ", "runs: 8 ").replace("after_day: 6 ", "after_day: 0.25 ")
    setup = assemble_campaign(load_scenario_text(text))[0]
    result = run_campaign(setup)
    inp = prepare_campaign(setup, n_runs=8, seed=setup.monte_carlo.seed)
    crlb = campaign_crlb(setup, inp)
    err, sig = result.errors.copy(), result.sigmas.copy()
    nees, nis, status = result.nees.copy(), result.nis.copy(), result.status.copy()
    err[2, 200:] = sig[2, 200:] = nees[2, 200:] = np.nan
    nis[2, 199:] = np.nan
    status[2] = STATUS_OK + 1
    nees[5, 400:420] = np.nan  # after after_day (epoch 360)
    return setup, inp, crlb, (err, sig, nis, nees, status)


def _streamed_summary(setup, inp, crlb, arrays, sizes):
    """What run_campaign will do with the accumulator (accumulate.py's module docstring)."""
    err, sig, nis, nees, status = arrays
    acc = CampaignAccumulator(
        inp.t_all,
        inp.t_meas,
        after_s=setup.after_day * 86400.0,
        n_spacecraft=len(setup.spacecraft),
        n_states=err.shape[-1],
    )
    for lo, hi in _chunks(err.shape[0], sizes):
        acc.add(
            err[lo:hi],
            sig[lo:hi],
            nees[lo:hi],
            nis[lo:hi],
            status[lo:hi] == STATUS_OK,
            first_run=lo,
        )
    position_bound, velocity_bound = crlb.spacecraft_bounds(len(setup.spacecraft))
    per_sc, efficiency = {}, {}
    for s, name in enumerate(setup.spacecraft):
        req = None
        if setup.requirement is not None and name in setup.requirement.spacecraft:
            req = (setup.requirement.position_m, setup.requirement.velocity_m_s)
        per_sc[name], _ = statistics.summarise_spacecraft(acc.spacecraft[s], req)
        efficiency[name] = summarise_efficiency(
            acc.efficiency[s], position_bound[s], velocity_bound[s]
        )
    consistency, _ = statistics.summarise_consistency(acc.consistency)
    bias = {
        name: statistics.arc_rms(acc.parameters[p].series(), acc.after)
        for p, name in enumerate(inp.param_names)
    }
    return per_sc, consistency, bias, efficiency


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sizes=st.lists(st.integers(1, 8), min_size=1, max_size=4))
def test_streamed_campaign_summary_is_the_campaigns_summary(campaign, sizes):
    setup, inp, crlb, arrays = campaign
    err, sig, nis, nees, status = arrays
    full = summarise(setup, inp, err, sig, nis, nees, status, crlb=crlb)
    per_sc, consistency, bias, efficiency = _streamed_summary(setup, inp, crlb, arrays, sizes)
    assert _same(per_sc, full.spacecraft)
    assert _same(consistency, full.consistency)
    assert _same(bias, full.bias_error_rms) and set(bias) == {"LUMIO-LPF.range.bias"}
    assert _same(efficiency, full.filter_efficiency)
    assert full.diverged_runs == 1 and full.consistency.nees_undefined_fraction > 0


def test_campaign_summary_equals_the_full_array_formulas_before(campaign):
    setup, inp, crlb, (err, sig, nis, nees, status) = campaign
    full = summarise(setup, inp, err, sig, nis, nees, status, crlb=crlb)
    after_s = setup.after_day * 86400.0
    ok = status == STATUS_OK
    position_bound, velocity_bound = crlb.spacecraft_bounds(len(setup.spacecraft))
    for s, name in enumerate(setup.spacecraft):
        block = slice(6 * s, 6 * s + 6)
        _, series = statistics.spacecraft_summary(
            inp.t_all, err[..., block], sig[..., block], after_s, None
        )
        assert _same(series, old_spacecraft_series(err[..., block], sig[..., block]))
        e = full.filter_efficiency[name]
        old = old_efficiency(
            inp.t_all, err[ok][..., block], position_bound[s], velocity_bound[s], after_s
        )
        assert _same(
            (e.position, e.position_standard_error, e.velocity, e.velocity_standard_error), old
        )
    nees_k, nis_k, nees_mean, nis_mean, undefined, _ = old_consistency(
        inp.t_all, inp.t_meas, nees, nis, err.shape[-1], after_s, ok
    )
    c = full.consistency
    _, series = statistics.consistency_summary(
        inp.t_all, inp.t_meas, nees, nis, err.shape[-1], after_s, ok_runs=ok
    )
    assert _same(series["nees_mean"], nees_k) and _same(series["nis_mean"], nis_k)
    assert _same(
        (c.nees_mean, c.nis_mean, c.nees_undefined_fraction), (nees_mean, nis_mean, undefined)
    )
    after = inp.t_all >= after_s
    old_bias = statistics.arc_rms(old_rms_over_runs(err[..., 12:13]), after)
    assert _same(full.bias_error_rms["LUMIO-LPF.range.bias"], old_bias)


# ---------------------------------------------------------------------------------------------
# Memory, and bad input
# ---------------------------------------------------------------------------------------------


def test_memory_does_not_grow_with_the_runs_beyond_one_float_per_run():
    """Besides each ok run's two mean squared errors per spacecraft (16 B), what the
    accumulator holds is the same for 1 run as for 300."""
    rng = np.random.default_rng(3)
    T, n_sc, n = 50, 2, 13
    t_s = np.arange(T) * 60.0
    fixed = set()
    for n_runs in (1, 10, 300):
        acc = CampaignAccumulator(t_s, t_s[1:], after_s=600.0, n_spacecraft=n_sc, n_states=n)
        err, sig, nees, nis, ok = _random_outputs(rng, n_runs, T, n, 2, diverge=False)
        for lo, hi in _chunks(n_runs, [7]):
            acc.add(err[lo:hi], sig[lo:hi], nees[lo:hi], nis[lo:hi], ok[lo:hi])
        fixed.add(acc.nbytes - 16 * n_sc * int(ok.sum()))
        assert acc.nbytes < 64 * T * (n + 1) + 16 * n_sc * n_runs  # O(epochs x components)
    assert len(fixed) == 1


def test_bad_chunks_are_refused_with_the_expected_shape():
    t_s = np.arange(10.0)
    acc = CampaignAccumulator(t_s, t_s[1:], after_s=0.0, n_spacecraft=1, n_states=6)
    good = (np.zeros((2, 10, 6)), np.ones((2, 10, 6)), np.ones((2, 10)), np.ones((2, 9, 1)))
    with pytest.raises(InputError, match=r"\(runs, 10, 6\)"):
        acc.add(np.zeros((2, 9, 6)), *good[1:], np.ones(2, bool))
    with pytest.raises(InputError, match="bool"):
        acc.add(*good, np.ones(2))
    with pytest.raises(InputError, match=r"\(runs, 10\)"):
        acc.add(good[0], good[1], np.ones((2, 11)), good[3], np.ones(2, bool))
    with pytest.raises(InputError, match=r"\(runs, 9, m\)"):
        acc.add(*good[:3], np.ones((2, 8, 1)), np.ones(2, bool))
    acc.add(*good, np.ones(2, bool), first_run=0)
    with pytest.raises(InputError, match="run order"):
        acc.add(*good, np.ones(2, bool), first_run=4)
    with pytest.raises(InputError, match="n_states"):
        CampaignAccumulator(t_s, t_s[1:], after_s=0.0, n_spacecraft=2, n_states=6)
    with pytest.raises(InputError, match=r"\(3,\)"):
        RunMean((3,)).add(np.zeros((2, 4)))
    with pytest.raises(InputError, match="epochs"):
        SpacecraftAccumulator(np.zeros((0,)), 0.0)
    with pytest.raises(InputError, match="NIS"):
        MeasurementMean(4).add(np.zeros((2, 3, 1)))
