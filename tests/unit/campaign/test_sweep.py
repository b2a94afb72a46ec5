"""Sweep expansion (product, zip, names, seeds) and the case runner (campaign/sweep.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from liaison_cli.campaign.sweep import (
    CaseTask,
    SweepAxis,
    case_seed,
    expand_sweep,
    name_hash,
    run_cases,
)
from liaison_cli.scenario.sweep_reader import load_sweep, prepare_case

REPO = Path(__file__).resolve().parents[3]


def axis(key_path, values, labels=None):
    labels = labels or [f"{key_path.rsplit('.', 1)[-1]}={v}" for v in values]
    return SweepAxis(key_path=key_path, values=tuple(values), labels=tuple(labels))


STRATEGY = axis("bias.strategy", ["neglected", "estimated", "considered"])
CADENCE = axis("links[0].cadence_s", [60, 600])


def test_product_has_every_combination_last_axis_fastest():
    cases = expand_sweep([STRATEGY, CADENCE], mode="product", sweep_seed=1)
    assert [c.name for c in cases] == [
        "strategy=neglected,cadence_s=60",
        "strategy=neglected,cadence_s=600",
        "strategy=estimated,cadence_s=60",
        "strategy=estimated,cadence_s=600",
        "strategy=considered,cadence_s=60",
        "strategy=considered,cadence_s=600",
    ]
    assert cases[3].overrides == (("bias.strategy", "estimated"), ("links[0].cadence_s", 600))
    assert cases[3].value_indices == (1, 1)
    assert [c.index for c in cases] == list(range(6))


def test_zip_pairs_the_ith_values_and_needs_equal_lengths():
    method = axis("links[0].ranging.method", ["pn", "time_derived", "pn"])
    cases = expand_sweep([STRATEGY, method], mode="zip", sweep_seed=1)
    assert [c.overrides for c in cases][1] == (
        ("bias.strategy", "estimated"),
        ("links[0].ranging.method", "time_derived"),
    )
    with pytest.raises(ValueError, match="same number of values"):
        expand_sweep([STRATEGY, CADENCE], mode="zip", sweep_seed=1)


def test_explicit_names_must_match_the_cases_and_be_unique():
    cases = expand_sweep([CADENCE], mode="product", sweep_seed=1, names=["fast", "slow"])
    assert [c.name for c in cases] == ["fast", "slow"]
    with pytest.raises(ValueError, match="names has 3 entries"):
        expand_sweep([CADENCE], mode="product", sweep_seed=1, names=["a", "b", "c"])
    with pytest.raises(ValueError, match="both named 'a'"):
        expand_sweep([CADENCE], mode="product", sweep_seed=1, names=["a", "a"])


def test_seed_depends_only_on_the_sweep_seed_and_the_name():
    """A case reruns alone: its seed is the same whatever the other cases, their order or the
    sweep's mode; the values are pinned so that a change of the derivation is noticed."""
    assert name_hash("range-only") == 7919521022795238888
    assert case_seed(20221213, "range-only") == 3105357992712185760
    assert case_seed(0, "a") == 458884731407692536
    full = expand_sweep([STRATEGY, CADENCE], mode="product", sweep_seed=7)
    alone = expand_sweep(
        [axis("bias.strategy", ["estimated"]), axis("links[0].cadence_s", [600])],
        mode="zip",
        sweep_seed=7,
    )
    assert alone[0].name == full[3].name and alone[0].seed == full[3].seed
    seeds = [c.seed for c in full]
    assert len(set(seeds)) == len(seeds) and all(0 <= s < 2**63 for s in seeds)
    assert expand_sweep([CADENCE], mode="product", sweep_seed=8)[0].seed != full[0].seed


def test_common_seeds_give_every_case_the_sweep_seed():
    cases = expand_sweep([STRATEGY], mode="product", sweep_seed=42, seeds="common")
    assert {c.seed for c in cases} == {42}


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_case_is_reported_and_the_others_finish(tmp_path, workers):
    """The second case's payload is not a valid scenario: it fails in its worker, the others
    finish, and (with workers) the numbers do not depend on the process or thread count."""
    sweep = _tiny_sweep(tmp_path)
    names = [c.name for c in sweep.cases]
    tasks = [CaseTask(name=n, payload=(sweep.case_texts[n], n), n_runs=2) for n in names]
    tasks.insert(1, CaseTask(name="broken", payload=("name: [unclosed", "broken"), n_runs=2))
    seen, progress = [], []
    outcomes = run_cases(
        tasks,
        prepare_case,
        workers=workers,
        on_outcome=lambda o: seen.append(o.name),
        on_progress=lambda name, done, total: progress.append((name, done, total)),
    )
    by_name = {o.name: o for o in outcomes}
    assert sorted(seen) == sorted(["broken", *names])
    assert not by_name["broken"].ok and by_name["broken"].error.startswith("ScenarioError")
    assert all(by_name[n].ok for n in names)
    assert (names[0], 2, 2) in progress  # runs reported from the worker
    reference = run_cases(tasks[:1], prepare_case, workers=1)[0].result
    np.testing.assert_array_equal(by_name[names[0]].result.errors, reference.errors)


def test_a_worker_that_dies_fails_its_case_and_the_pool_restarts(tmp_path):
    """The first case SIGKILLs its worker (forked on Linux): that case is reported as died,
    the pool is restarted (spawned) and the other cases finish with the numbers of a
    one-process sweep."""
    from sweep_helpers import prepare_or_die

    sweep = _tiny_sweep(tmp_path)
    names = [c.name for c in sweep.cases]
    tasks = [CaseTask(name="die", payload=(sweep.case_texts[names[0]], "die"), n_runs=2)]
    tasks += [CaseTask(name=n, payload=(sweep.case_texts[n], n), n_runs=2) for n in names]
    tasks.append(CaseTask(name="again", payload=(sweep.case_texts[names[0]], "x"), n_runs=2))
    outcomes = {o.name: o for o in run_cases(tasks, prepare_or_die, workers=2)}
    assert not outcomes["die"].ok and outcomes["die"].error.startswith("WorkerDied")
    assert all(outcomes[n].ok for n in [*names, "again"])
    reference = run_cases(tasks[1:2], prepare_case, workers=1)[0].result
    np.testing.assert_array_equal(outcomes[names[0]].result.errors, reference.errors)
    np.testing.assert_array_equal(outcomes["again"].result.errors, reference.errors)


def _tiny_sweep(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(
        f"name: tiny\nbase: {REPO / 'scenarios/paper/baseline.yaml'}\nruns: 2\n"
        "set: {duration_s: 3600.0, output.after_day: 0.02}\n"
        "axes:\n  links[0].cadence_s: [60, 120]\n"
    )
    return load_sweep(path)
