"""Sweep expansion (product, zip, names, seeds) and the case runner (campaign/sweep.py); the
executors that run the cases are tested in test_executors.py."""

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
    run_case,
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


def test_run_cases_on_the_default_executor_yields_each_case_as_data(tmp_path):
    """Serial by default: one outcome per task, the campaign itself in it (the caller stores
    it), the same numbers as the case run alone with run_case; a bad payload fails alone."""
    sweep = _tiny_sweep(tmp_path)
    names = [c.name for c in sweep.cases]
    tasks = [CaseTask(name=n, payload=(sweep.case_texts[n], n), n_runs=2) for n in names]
    tasks.insert(1, CaseTask(name="broken", payload=("name: [unclosed", "broken"), n_runs=2))
    started, progress = [], []
    outcomes = list(
        run_cases(
            tasks,
            prepare_case,
            on_start=started.append,
            on_progress=lambda name, done, total: progress.append((name, done, total)),
        )
    )
    assert [o.name for o in outcomes] == started == [t.name for t in tasks]
    by_name = {o.name: o for o in outcomes}
    assert not by_name["broken"].ok and by_name["broken"].error.startswith("ScenarioError")
    assert by_name["broken"].result is None
    assert all(by_name[n].ok and by_name[n].extra["scenario_text"] for n in names)
    assert all((n, 2, 2) in progress for n in names)
    alone = run_case(tasks[0], prepare_case)
    np.testing.assert_array_equal(by_name[names[0]].result.errors, alone.result.errors)


def _tiny_sweep(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(
        f"name: tiny\nbase: {REPO / 'scenarios/paper/baseline.yaml'}\nruns: 2\n"
        "set: {duration_s: 3600.0, output.after_day: 0.02}\n"
        "axes:\n  links[0].cadence_s: [60, 120]\n"
    )
    return load_sweep(path)
