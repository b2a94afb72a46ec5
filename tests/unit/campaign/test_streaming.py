"""A campaign streams: runs drawn, filtered and accumulated chunk by chunk, handed to a sink and
dropped (issue 11 item 7). The streamed campaign must be the campaign held in memory, bit for
bit, whatever the chunks; its memory must not grow with the runs; its file must be the file
written at once."""

from __future__ import annotations

import dataclasses
import tracemalloc
from pathlib import Path

import h5py
import numpy as np
import pytest

from liaison_cli.campaign.inputs import draw_runs, prepare_campaign, prepare_shared
from liaison_cli.campaign.monte_carlo import run_campaign
from liaison_cli.campaign.result import CampaignLayout, RunChunk
from liaison_cli.results.campaign_file import read_campaign, write_campaign
from liaison_cli.results.campaign_writer import CampaignWriter
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign

BASELINE = Path(__file__).parents[3] / "scenarios" / "paper" / "bias_estimated.yaml"
#: Six hours of the paper's estimated-bias case (13 states, a drawn Gaussian bias each run):
#: 360 epochs, enough for every statistic, quick.
SHORT = (
    BASELINE.read_text()
    .replace("duration_s: 1209600.0", "duration_s: 21600.0")
    .replace("after_day: 6", "after_day: 0.1")
)
_SERIES = ("errors", "sigmas", "nees", "residuals", "nis", "measurement_values")
_SCALARS = ("status", "fail_epoch", "true_bias", "true_parameters")


@pytest.fixture(scope="module")
def setup():
    assert "duration_s: 21600.0" in SHORT and "after_day: 0.1" in SHORT
    return assemble_campaign(load_scenario_text(SHORT))[0]


@pytest.fixture(scope="module")
def held(setup):
    return run_campaign(setup, n_runs=23, seed=11)


class Collector:
    """A RunSink keeping copies of what it is given."""

    def __init__(self):
        self.layout, self.chunks = None, []

    def start(self, layout):
        self.layout = layout

    def add(self, chunk):
        self.chunks.append(
            {name: np.array(getattr(chunk, name)) for name in _SERIES + _SCALARS}
            | {"first_run": chunk.first_run}
        )


def _summaries_equal(a, b) -> bool:
    # NaN (a requirement never met, an undefined fraction) is equal to itself here
    def same(x, y):
        if isinstance(x, dict):
            return x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
        if isinstance(x, (list, tuple)):
            return len(x) == len(y) and all(same(u, v) for u, v in zip(x, y, strict=True))
        if isinstance(x, float) and isinstance(y, float):
            return x == y or (np.isnan(x) and np.isnan(y))
        return x == y

    return same(dataclasses.asdict(a), dataclasses.asdict(b))


def test_a_run_is_drawn_the_same_in_any_chunk(setup):
    whole = prepare_campaign(setup, n_runs=9, seed=4)
    shared = prepare_shared(setup, seed=4)
    part = draw_runs(setup, shared, 5, 8)
    assert part.first_run == 5 and part.n_runs == 3
    for name in ("y", "x0", "true_bias", "true_params", "true_parameters"):
        np.testing.assert_array_equal(getattr(part, name), getattr(whole, name)[5:8])
    # the seed of run i is SeedSequence(seed).spawn(n)[i] whatever n (the campaign's contract)
    spawned = np.random.SeedSequence(4).spawn(9)[6]
    one = draw_runs(setup, shared, 6, 7)
    g_init = np.random.default_rng(spawned.spawn(3)[0])
    sd = setup.monte_carlo.initial_position_error_m
    expected = whole.truth[0, 0, 0] + sd * g_init.standard_normal()
    assert one.x0[0, 0] == expected


@pytest.mark.parametrize("chunk_runs", [1, 5, 23])
def test_a_streamed_campaign_is_the_held_one_bit_for_bit(setup, held, chunk_runs):
    sink = Collector()
    streamed = run_campaign(
        setup, n_runs=23, seed=11, chunk_runs=chunk_runs, sink=sink, keep_runs=False
    )
    assert not streamed.runs_kept and all(getattr(streamed, n) is None for n in _SERIES)
    assert [c["first_run"] for c in sink.chunks] == list(range(0, 23, chunk_runs))
    for name in _SERIES + _SCALARS:
        joined = np.concatenate([c[name] for c in sink.chunks])
        np.testing.assert_array_equal(joined, getattr(held, name), err_msg=name)
    for name in _SCALARS:
        np.testing.assert_array_equal(getattr(streamed, name), getattr(held, name))
    assert _summaries_equal(streamed.summary, held.summary)
    np.testing.assert_array_equal(streamed.crlb_sigmas, held.crlb_sigmas)
    assert _layouts_equal(sink.layout, held)


def _layouts_equal(layout, result) -> bool:
    other = CampaignLayout.of(result)
    return all(
        np.array_equal(getattr(layout, f), getattr(other, f))
        for f in CampaignLayout.__dataclass_fields__
    )


def test_the_rms_series_are_those_of_the_runs(held):
    """rms_series (accumulated run by run) against numpy on the held runs (independent)."""
    for s, name in enumerate(held.spacecraft):
        e = held.errors[:, :, 6 * s : 6 * s + 3]
        expected = np.sqrt(np.nanmean(np.sum(e**2, axis=-1), axis=0))
        np.testing.assert_allclose(held.rms_series[name]["position_rms_m"], expected, rtol=1e-13)
        v = held.sigmas[:, :, 6 * s + 3 : 6 * s + 6]
        expected = np.sqrt(np.nanmean(np.sum(v**2, axis=-1), axis=0))
        np.testing.assert_allclose(
            held.rms_series[name]["velocity_sigma_rms_m_s"], expected, rtol=1e-13
        )


def test_a_streamed_file_is_the_file_written_at_once(setup, held, tmp_path):
    meta = {"scenario_text": SHORT, "resolved_parameters": {}, "software_version": "test"}
    at_once = write_campaign(tmp_path / "at_once.h5", held, **meta, store_every_s=600.0)
    writer = CampaignWriter(tmp_path / "streamed.h5", **meta, store_every_s=600.0)
    with writer:
        streamed = run_campaign(
            setup, n_runs=23, seed=11, chunk_runs=4, sink=writer, keep_runs=False
        )
        writer.finish(dataclasses.replace(streamed, elapsed_s=held.elapsed_s))
    with h5py.File(at_once) as a, h5py.File(tmp_path / "streamed.h5") as b:
        names_a, names_b = [], []
        a.visit(names_a.append)
        b.visit(names_b.append)
        assert names_a == names_b  # the same datasets, in the same order
        for name in names_a:
            if isinstance(a[name], h5py.Dataset) and a[name].dtype.kind != "O":
                assert a[name].chunks == b[name].chunks and a[name].dtype == b[name].dtype
                np.testing.assert_array_equal(a[name][()], b[name][()], err_msg=name)
            assert set(a[name].attrs) == set(b[name].attrs), name
    stored = read_campaign(tmp_path / "streamed.h5").result
    assert stored.n_runs == 23
    assert _summaries_equal(stored.summary, read_campaign(at_once).result.summary)


def test_a_writer_left_or_failing_leaves_no_file(setup, held, tmp_path):
    meta = {"scenario_text": SHORT, "resolved_parameters": {}, "software_version": "test"}
    out = tmp_path / "r.h5"
    with pytest.raises(RuntimeError, match="before finish"), CampaignWriter(out, **meta) as w:
        w.start(CampaignLayout.of(held))
    assert list(tmp_path.iterdir()) == []
    chunk = RunChunk.of(held)
    with pytest.raises(ValueError, match="in run order"), CampaignWriter(out, **meta) as w:
        w.start(CampaignLayout.of(held))
        w.add(dataclasses.replace(chunk, first_run=1))
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="runs written"), CampaignWriter(out, **meta) as w:
        w.start(CampaignLayout.of(held))
        w.finish(held)
    assert list(tmp_path.iterdir()) == []
    bad = dataclasses.replace(chunk, errors=held.errors[:, :-1])
    with pytest.raises(ValueError, match="errors has shape"), CampaignWriter(out, **meta) as w:
        w.start(CampaignLayout.of(held))
        w.add(bad)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("failing_chunk", [1, 5])  # 5: the last of 23 runs in chunks of 4
def test_a_chunk_whose_write_fails_in_the_background_leaves_no_file(
    setup, tmp_path, monkeypatch, failing_chunk
):
    """The writer's thread writes a chunk while the campaign filters the next: its error
    reaches the campaign (at the next chunk or at finish) and no file is left."""
    meta = {"scenario_text": SHORT, "resolved_parameters": {}, "software_version": "test"}
    write_runs = CampaignWriter._write_runs
    calls = []

    def failing(self, runs, stored):
        calls.append(runs.start)
        if len(calls) == failing_chunk + 1:
            raise OSError(28, "No space left on device")
        write_runs(self, runs, stored)

    monkeypatch.setattr(CampaignWriter, "_write_runs", failing)
    out = tmp_path / "r.h5"
    with pytest.raises(OSError, match="No space left"), CampaignWriter(out, **meta) as writer:
        result = run_campaign(setup, n_runs=23, seed=11, chunk_runs=4, sink=writer, keep_runs=False)
        writer.finish(result)
    assert calls == [4 * k for k in range(failing_chunk + 1)]  # nothing written after it
    assert list(tmp_path.iterdir()) == []


def test_a_streamed_campaign_does_not_grow_with_its_runs(setup):
    """Peak numpy memory (tracemalloc traces numpy's allocations) of 8 and of 64 runs in
    chunks of 8: the same chunk buffers, plus a few bytes per run."""

    def peak(n_runs: int) -> int:
        run_campaign(setup, n_runs=8, seed=1, chunk_runs=8, keep_runs=False)  # warm caches
        tracemalloc.start()
        try:
            run_campaign(setup, n_runs=n_runs, seed=1, chunk_runs=8, keep_runs=False)
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    small, large = peak(8), peak(64)
    held_run_bytes = 8 * 361 * (2 * 13 + 1) + 3 * 8 * 360  # errors, sigmas, NEES, y, resid, NIS
    assert large < small + 10 * held_run_bytes  # far less than 56 more runs held (56 x that)
    assert large < 1.25 * small
