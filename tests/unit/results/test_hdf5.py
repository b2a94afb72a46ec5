"""The HDF5 results file: round trip, attributes, stride, atomic write, size, plain-h5py access.

A file-format test: the CampaignResult is built by hand from random arrays of the right
shapes (no physics), with a hand-made CampaignSummary.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from pathlib import Path

import h5py
import numpy as np
import pytest

from liaison_cli.analysis.crlb import FilterEfficiency
from liaison_cli.campaign.result import (
    STATUS_DIVERGED,
    STATUS_INTEGRATION_FAILED,
    STATUS_NAMES,
    STATUS_OK,
    CampaignResult,
    CampaignSummary,
    ConsistencySummary,
    SpacecraftSummary,
)
from liaison_cli.errors import ResultsFileError
from liaison_cli.results import io
from liaison_cli.results.campaign_file import (
    read_campaign,
    read_overview,
    read_summary,
    write_campaign,
)
from liaison_cli.results.dimensions import is_dimension_only
from liaison_cli.results.io import round_significant_bits, stored_epoch_index
from liaison_cli.results.layout import (
    FORMAT_NAME,
    FORMAT_VERSION,
    IN_STATE_FRAME,
    LAYOUT,
    NO_CALENDAR_EPOCH,
    OBSERVABILITY_LAYOUT,
    OBSERVABILITY_OPTIONAL,
    OPTIONAL,
    layout_markdown,
)

DOC = Path(__file__).resolve().parents[3] / "docs" / "design" / "results-file.md"
PER_RUN_SERIES = ("errors", "sigmas", "nees")  # on the t_s axis, stored at the stride
MEASUREMENT_SERIES = ("residuals", "nis")  # full resolution, float32
SCENARIO_TEXT = "# LUMIO + LPF\ncampaign: {n_runs: 4, seed: 20270301}  # ünïcode kept\n"
RESOLVED = {
    "campaign": {"n_runs": 4, "seed": 20270301},
    "links": [{"carrier_hz": np.float64(2.2e9), "is_two_way": True}],
    "initial_sigma_m": np.array([1000.0, 1000.0]),
    "after_day": 2.0,
}


def _spacecraft_summary(rng, *, meets_requirement) -> SpacecraftSummary:
    values = {
        field.name: float(rng.uniform(1e-3, 1e3))
        for field in dataclasses.fields(SpacecraftSummary)
        if field.name not in ("time_to_requirement_s", "meets_requirement")
    }
    return SpacecraftSummary(
        **values,
        time_to_requirement_s=math.nan if meets_requirement is not True else 86400.0 * 3.5,
        meets_requirement=meets_requirement,
    )


def _synthetic_result(
    *,
    n_runs=5,
    n_epochs=241,
    step_s=60.0,
    spacecraft=("LUMIO", "LPF"),
    n_observables=1,
    gap_every=7,
    seed=20270301,
) -> CampaignResult:
    """Return a CampaignResult of random arrays shaped like a campaign's (no physics).

    Sigmas decay smoothly in time and differ little between runs, errors are sigma times a
    standard normal, residuals have a 3 m (or 1 mm/s) sigma and NIS is their square over a
    slightly larger innovation variance: the value distributions of a real campaign, which is
    what the file size depends on.
    """
    rng = np.random.default_rng(seed)
    n_sc = len(spacecraft)
    axes = ("x", "y", "z", "vx", "vy", "vz")
    state_names = tuple(f"{sc}.{ax}" for sc in spacecraft for ax in axes)
    state_units = ("m", "m", "m", "m/s", "m/s", "m/s") * n_sc
    observable_names = tuple(
        f"{spacecraft[0]}-{spacecraft[-1]}.{kind}" for kind in ("range", "range_rate")
    )[:n_observables]
    observable_units = ("m", "m/s")[:n_observables]
    if n_observables == 2:  # an estimated range bias, so that a parameter column exists
        state_names += (f"{observable_names[0]}.bias",)
        state_units += ("m",)
    n = len(state_names)
    T, K, m = n_epochs, n_epochs - 1, n_observables
    t_s = step_s * np.arange(T)
    scale = np.where(np.asarray(state_units) == "m", 100.0, 1e-3)
    sigmas = (
        (1.0 + 20.0 * np.exp(-t_s / 86400.0))[None, :, None]
        * scale
        * (1.0 + 1e-3 * rng.standard_normal((n_runs, 1, n)))
    )
    errors = sigmas * rng.standard_normal((n_runs, T, n))
    noise = np.array([3.0, 1e-3])[:m]
    residuals = noise * rng.standard_normal((n_runs, K, m))
    nis = (residuals / (1.05 * noise)) ** 2
    # a range of 60,000-90,000 km and a range-rate of +-300 m/s varying over a day, plus noise
    day = 2 * np.pi * t_s[1:, None] / 86400.0
    true_values = np.array([7.5e7, 0.0])[:m] + np.array([1.5e7, 300.0])[:m] * np.sin(day)
    values = true_values + noise * rng.standard_normal((n_runs, K, m))
    if gap_every:
        residuals[:, ::gap_every, :] = np.nan  # no measurement (occultation)
        nis[:, ::gap_every, :] = np.nan
        values[:, ::gap_every, :] = np.nan
    status = np.full(n_runs, STATUS_OK, dtype=np.int8)
    fail_epoch = np.full(n_runs, -1, dtype=np.int64)
    if n_runs >= 3:
        status[1], fail_epoch[1] = STATUS_DIVERGED, T // 2
        status[2], fail_epoch[2] = STATUS_INTEGRATION_FAILED, 3
        errors[1, T // 2 :] = np.nan
        sigmas[1, T // 2 :] = np.nan
    consistency = ConsistencySummary(
        nees_mean=11.7,
        nees_bounds=(11.1, 12.9),
        nees_dof=n,
        nis_mean=1.02,
        nis_bounds=(0.93, 1.07),
        nees_inside=True,
        nis_inside=False,
    )
    requirement = (True, False, None)
    summary = CampaignSummary(
        after_day=2.0,
        spacecraft={
            name: _spacecraft_summary(rng, meets_requirement=requirement[i % 3])
            for i, name in enumerate(spacecraft)
        },
        mean=_spacecraft_summary(rng, meets_requirement=None),
        consistency=consistency,
        bias_error_rms={name: 0.25 for name in state_names[6 * n_sc :]},
        diverged_runs=int(np.sum(status != STATUS_OK)),
        filter_efficiency={
            name: FilterEfficiency(
                position=1.0 + 0.01 * i,
                velocity=0.98,
                position_standard_error=0.04,
                velocity_standard_error=0.03,
                position_bound_after_m=1.7,
                velocity_bound_after_m_s=math.nan,  # a NaN survives the trip
            )
            for i, name in enumerate(spacecraft)
        },
        crlb_prior="monte_carlo",
    )
    return CampaignResult(
        scenario_name="lumio_lpf",
        spacecraft=tuple(spacecraft),
        state_names=state_names,
        state_units=state_units,
        observable_names=observable_names,
        observable_units=observable_units,
        bias_strategy="estimated",
        t_s=t_s,
        measurement_t_s=t_s[1:],
        truth_states=rng.standard_normal((n_sc, T, 6)) * np.array([3.8e8] * 3 + [1e3] * 3),
        errors=errors,
        sigmas=sigmas,
        residuals=residuals,
        nis=nis,
        nees=rng.chisquare(n, (n_runs, T)),
        measurement_sigma=np.broadcast_to(noise, (K, m)).copy(),
        true_bias=rng.normal(0.0, 2.0, (n_runs, m)),
        status=status,
        fail_epoch=fail_epoch,
        seed=seed,
        elapsed_s=12.5,
        summary=summary,
        crlb_sigmas=0.9 * (1.0 + 20.0 * np.exp(-t_s / 86400.0))[:, None] * scale,
        parameter_names=("LUMIO-LPF.range.bias", "LUMIO-LPF.clock_drift"),
        parameter_units=("m", "m/s"),
        parameter_strategies=("estimated", "considered"),
        true_parameters=rng.normal(0.0, 1.0, (n_runs, 2)),
        measurement_values=values,
    )


def _write(path, result, **options):
    return write_campaign(
        path,
        result,
        scenario_text=SCENARIO_TEXT,
        resolved_parameters=RESOLVED,
        software_version="0.1.0",
        **options,
    )


def _same(a, b) -> bool:
    """Equality with NaN equal to NaN, through dataclasses, dicts and sequences."""
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(
            _same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return type(a) is type(b) and len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return type(a) is type(b) and a == b


def _assert_result_equal(read: CampaignResult, written: CampaignResult, *, index, bits):
    """Compare every field; per-epoch series at ``index``, per-run series rounded to ``bits``."""
    for field in dataclasses.fields(CampaignResult):
        got, want = getattr(read, field.name), getattr(written, field.name)
        if isinstance(want, np.ndarray):
            if field.name == "crlb_sigmas":  # (time, state), float64
                want = want[index]
            elif field.name in (*PER_RUN_SERIES, "t_s", "truth_states"):
                want = want[:, index] if want.ndim > 1 else want[index]
            if field.name in PER_RUN_SERIES + MEASUREMENT_SERIES and bits is not None:
                want = round_significant_bits(want, bits)
            assert got.shape == want.shape, field.name
            np.testing.assert_array_equal(got, want, err_msg=field.name)
            assert got.dtype == (np.float64 if want.dtype.kind == "f" else want.dtype)
        else:
            assert _same(got, want), field.name


def test_every_epoch_at_full_precision_round_trips_bit_for_bit(tmp_path):
    written = _synthetic_result()
    path = _write(tmp_path / "r.h5", written, store_every_s=None, significant_bits=None)
    stored = read_campaign(path)
    _assert_result_equal(stored.result, written, index=np.arange(len(written.t_s)), bits=None)
    assert _same(stored.result.summary, written.summary)
    assert stored.scenario_text == SCENARIO_TEXT
    assert stored.resolved_parameters == json.loads(json.dumps(RESOLVED, default=io.json_default))
    assert stored.software_version == "0.1.0"
    assert stored.format_version == FORMAT_VERSION
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", stored.created_utc)
    assert stored.store_every_s is None and stored.significant_bits is None
    assert stored.full_covariance is None


def test_every_epoch_in_float32_round_trips_within_float32_precision(tmp_path):
    written = _synthetic_result()
    stored = read_campaign(
        _write(tmp_path / "r.h5", written, store_every_s=None, significant_bits=24)
    )
    index = np.arange(len(written.t_s))
    _assert_result_equal(stored.result, written, index=index, bits=24)
    for name in PER_RUN_SERIES + MEASUREMENT_SERIES:
        np.testing.assert_allclose(
            getattr(stored.result, name), getattr(written, name), rtol=2.0**-24, atol=0.0
        )


def test_default_file_holds_the_stride_and_rounded_per_run_series(tmp_path):
    written = _synthetic_result(n_epochs=2 * 1440 + 1)  # two days at 60 s
    stored = read_campaign(_write(tmp_path / "r.h5", written))
    index = stored_epoch_index(written.t_s, 1800.0)
    np.testing.assert_array_equal(stored.stored_index, index)
    assert stored.store_every_s == 1800.0 and stored.significant_bits == 16
    _assert_result_equal(stored.result, written, index=index, bits=16)
    t_s = stored.result.t_s
    assert t_s[0] == written.t_s[0] and t_s[-1] == written.t_s[-1]
    np.testing.assert_array_equal(np.diff(t_s), 1800.0)
    for name in PER_RUN_SERIES:  # within 2**-16 of the value, relatively
        want = getattr(written, name)[:, index]
        np.testing.assert_allclose(getattr(stored.result, name), want, rtol=2.0**-16, atol=0.0)


@pytest.mark.parametrize(
    ("t_s", "store_every_s", "expected"),
    [
        (60.0 * np.arange(100), 1800.0, [0, 30, 60, 90, 99]),
        (60.0 * np.arange(91), 1800.0, [0, 30, 60, 90]),
        (np.array([5.0, 6.0, 40.0, 41.0, 99.0, 100.0, 101.0, 160.0]), 50.0, [0, 4, 7]),
        (0.1 * np.arange(31), 0.3, list(range(0, 31, 3))),  # bin edges up to rounding
        (np.array([0.0]), 1800.0, [0]),
        (60.0 * np.arange(10), None, list(range(10))),
    ],
)
def test_stride_keeps_the_first_epoch_of_each_interval_and_the_last(t_s, store_every_s, expected):
    assert stored_epoch_index(t_s, store_every_s).tolist() == expected


def _layout_pattern(template: str) -> re.Pattern:
    return re.compile(re.sub(r"\\\{\w+\\\}", "[^/]+", re.escape(template)) + "$")


def _datasets(path) -> dict[str, dict]:
    """Every dataset's attributes by path, but the dimension scales that hold no data."""
    found = {}
    with h5py.File(path, "r") as file:
        file.visititems(
            lambda name, obj: (
                found.__setitem__(name, dict(obj.attrs))
                if isinstance(obj, h5py.Dataset) and not is_dimension_only(obj)
                else None
            )
        )
    return found


def test_every_dataset_is_in_the_layout_and_carries_its_attributes(tmp_path):
    written = _synthetic_result(n_observables=2)
    covariance = np.ones((written.n_runs, len(written.t_s), 13, 13))
    datasets = _datasets(_write(tmp_path / "r.h5", written, full_covariance=covariance))
    patterns = {template: _layout_pattern(template) for template in LAYOUT}
    matched = set()
    for name, attrs in datasets.items():
        templates = [t for t, pattern in patterns.items() if pattern.match(name)]
        assert len(templates) == 1, name
        matched.add(templates[0])
        spec = LAYOUT[templates[0]]
        assert isinstance(attrs["units"], str) and attrs["units"], name
        frame = "em_rotating" if spec.frame == IN_STATE_FRAME else "none"
        assert attrs["axes"] == spec.axes and attrs["frame"] == frame, name
        assert attrs.get("epoch") == (NO_CALENDAR_EPOCH if spec.epoch else None), name
        assert attrs["description"] == spec.description, name
    assert matched == set(LAYOUT)
    for name in ("truth/states", "estimation/errors", "estimation/sigmas", "estimation/covariance"):
        assert datasets[name]["frame"] == "em_rotating", name
    assert datasets["measurements/values"]["column_units"].tolist() == ["m", "m/s"]
    assert datasets["estimation/errors"]["units"] == "see estimation/state_units (m, m/s)"
    assert datasets["measurements/residuals"]["units"] == (
        "see measurements/observable_units (m, m/s)"
    )
    assert datasets["truth/states"]["units"] == "see truth/component_units (m, m/s)"
    assert datasets["summary/bias_error_rms/LUMIO-LPF.range.bias"]["units"] == "m"
    assert datasets["summary/mean/velocity_rms_m_s"]["units"] == "m/s"


def test_plain_h5py_reads_the_numbers_without_liaison(tmp_path):
    written = _synthetic_result()
    path = _write(tmp_path / "r.h5", written)
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == FORMAT_NAME and f.attrs["format_version"] == FORMAT_VERSION
        assert f.attrs["seed"] == written.seed and f.attrs["n_runs"] == written.n_runs
        assert f.attrs["scenario_name"] == "lumio_lpf" and f.attrs["bias_strategy"] == "estimated"
        lumio = f["summary/spacecraft/LUMIO"]
        assert lumio.attrs["name"] == "LUMIO"
        assert (
            lumio["position_rms_after_m"][()]
            == written.summary.spacecraft["LUMIO"].position_rms_after_m
        )
        assert lumio["position_rms_after_m"].attrs["units"] == "m"
        assert lumio["meets_requirement"][()] == 1
        assert f["summary/spacecraft/LPF/meets_requirement"][()] == 0
        assert f["summary/consistency/nees_bounds"][()].tolist() == [11.1, 12.9]
        assert bool(f["summary/consistency/nis_inside"][()]) is False
        assert json.loads(f["summary/json"][()])["consistency"]["nees_dof"] == 12
        assert f["scenario/text"].asstr()[()] == SCENARIO_TEXT
        assert json.loads(f["scenario/resolved"][()])["links"][0]["carrier_hz"] == 2.2e9
        assert f["estimation/state_names"].asstr()[0] == "LUMIO.x"
        status = f["runs/status"]
        assert status.dtype == np.int8
        decode = dict(zip(status.attrs["status_codes"], status.attrs["status_names"], strict=True))
        assert decode == STATUS_NAMES
        assert [decode[code] for code in status[:3]] == ["ok", "diverged", "integration_failed"]
        assert f["measurements/residuals"].dtype == np.float32


def test_overview_agrees_with_the_full_read(tmp_path):
    """read_overview (no per-run arrays) gives the names, seed, runs and summary that
    read_campaign gives."""
    written = _synthetic_result(n_observables=2)
    path = _write(tmp_path / "r.h5", written)
    full, overview = read_campaign(path).result, read_overview(path)
    for name in ("scenario_name", "spacecraft", "state_names", "state_units", "bias_strategy"):
        assert getattr(overview, name) == getattr(full, name), name
    assert (overview.seed, overview.n_runs) == (full.seed, full.n_runs) == (written.seed, 5)
    assert overview.elapsed_s == full.elapsed_s == written.elapsed_s
    assert _same(overview.summary, full.summary)


def test_summary_json_copy_agrees_with_the_datasets(tmp_path):
    written = _synthetic_result()
    path = _write(tmp_path / "r.h5", written)
    with h5py.File(path, "r") as f:
        copy = json.loads(f["summary/json"][()])
    assert json.dumps(copy) == json.dumps(dataclasses.asdict(read_summary(path)))


def test_names_with_slashes_and_huge_seeds_survive(tmp_path):
    written = dataclasses.replace(_synthetic_result(spacecraft=("NRHO/1", "50%")), seed=2**70 + 3)
    stored = read_campaign(_write(tmp_path / "r.h5", written))
    assert list(stored.result.summary.spacecraft) == ["NRHO/1", "50%"]
    assert stored.result.seed == 2**70 + 3
    with h5py.File(tmp_path / "r.h5", "r") as f:
        assert sorted(f["summary/spacecraft"]) == ["50%25", "NRHO%2F1"]


def test_full_covariance_is_stored_at_the_stride(tmp_path):
    written = _synthetic_result(n_epochs=181)
    n = len(written.state_names)
    rng = np.random.default_rng(1)
    root = rng.standard_normal((written.n_runs, len(written.t_s), n, n))
    covariance = root @ np.swapaxes(root, -1, -2)
    stored = read_campaign(_write(tmp_path / "r.h5", written, full_covariance=covariance))
    np.testing.assert_array_equal(stored.full_covariance, covariance[:, stored.stored_index])
    with pytest.raises(ValueError, match="full_covariance has shape"):
        _write(tmp_path / "bad.h5", written, full_covariance=covariance[:, :-1])
    assert not (tmp_path / "bad.h5").exists()


def test_a_failed_write_leaves_nothing_and_keeps_the_previous_file(tmp_path, monkeypatch):
    output = tmp_path / "results.h5"
    output.write_bytes(b"previous results")
    real_write = io.write_dataset
    written_paths = []

    def failing_write(file, item):
        if item.path == "measurements/residuals":
            raise OSError("disk full (simulated)")
        written_paths.append(item.path)
        real_write(file, item)

    monkeypatch.setattr(io, "write_dataset", failing_write)
    with pytest.raises(OSError, match="simulated"):
        _write(output, _synthetic_result())
    assert "estimation/errors" in written_paths  # it failed midway, not before starting
    assert os.listdir(tmp_path) == ["results.h5"]
    assert output.read_bytes() == b"previous results"


def test_bad_input_fails_before_any_file_is_created(tmp_path):
    result = _synthetic_result()
    bad = dataclasses.replace(result, nees=result.nees[:, :-1])
    with pytest.raises(ValueError, match=r"nees has shape \(5, 240\), expected"):
        _write(tmp_path / "r.h5", bad)
    with pytest.raises(ValueError, match="store_every_s must be a positive"):
        _write(tmp_path / "r.h5", result, store_every_s=0.0)
    with pytest.raises(ValueError, match="significant_bits must be"):
        _write(tmp_path / "r.h5", result, significant_bits=25)
    with pytest.raises(TypeError, match="holds a value of type object"):
        write_campaign(
            tmp_path / "r.h5",
            result,
            scenario_text="",
            resolved_parameters={"x": object()},
            software_version="0.1.0",
        )
    assert os.listdir(tmp_path) == []


def test_reader_refuses_foreign_and_newer_files(tmp_path):
    (tmp_path / "notes.txt").write_text("not hdf5")
    with pytest.raises(ResultsFileError, match="is not an HDF5 file"):
        read_campaign(tmp_path / "notes.txt")
    with pytest.raises(ResultsFileError, match="does not exist"):
        read_summary(tmp_path / "missing.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1.0
    with pytest.raises(ResultsFileError, match="not a liaison results file"):
        read_campaign(tmp_path / "other.h5")
    path = _write(tmp_path / "r.h5", _synthetic_result())
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = FORMAT_VERSION + 1
    with pytest.raises(ResultsFileError, match="upgrade liaison"):
        read_campaign(path)
    path = _write(tmp_path / "r.h5", _synthetic_result())
    with h5py.File(path, "a") as f:
        del f["estimation/sigmas"]
    with pytest.raises(ResultsFileError, match="lacks dataset 'estimation/sigmas'"):
        read_campaign(path)


def test_round_significant_bits_bounds_the_relative_error_and_passes_nan_and_inf():
    rng = np.random.default_rng(3)
    values = np.concatenate(
        [rng.standard_normal(10000) * 10.0 ** rng.integers(-30, 30, 10000), [0.0, -0.0]]
    )
    single = values.astype(np.float32).astype(np.float64)
    for bits in (1, 8, 12, 16, 23):
        rounded = round_significant_bits(values, bits).astype(np.float64)
        assert np.all(np.abs(rounded - single) <= 2.0**-bits * np.abs(single))
        mantissa = round_significant_bits(values, bits).view(np.uint32) & 0x7FFFFF
        assert np.all(mantissa & ((1 << (24 - bits)) - 1) == 0)  # dropped bits are zero
    np.testing.assert_array_equal(round_significant_bits(values, 24), values.astype(np.float32))
    special = np.array([np.nan, np.inf, -np.inf, 1.5])
    np.testing.assert_array_equal(round_significant_bits(special, 4), special)
    assert round_significant_bits(np.array([1.0 + 2.0**-12]), 12)[0] == 1.0  # tie to even


def test_paper_sized_campaign_file_size(tmp_path):
    """100 runs, 14 days at 60 s (20161 epochs), 12 states, 1 observable.

    No measurement gaps (NaN compresses to nothing), so this is the largest such file. The
    datasets a format 1 file held take about 13 MB, under 15 MB; the measurement values
    (float64, exact: re-filtering needs every bit) add what gzip leaves of 16 MB of values
    whose low bytes are noise: shuffle groups the bytes of the slowly varying range's sign,
    exponent and leading mantissa, which compress away, so at most 3/4 of the raw size.
    """
    result = _synthetic_result(n_runs=100, n_epochs=20161, gap_every=None)
    path = _write(tmp_path / "paper.h5", result)
    size_mb = path.stat().st_size / 1e6
    with h5py.File(path, "r") as f:
        values = f["measurements/values"]
        values_mb = values.id.get_storage_size() / 1e6
        raw_values_mb = values.size * values.dtype.itemsize / 1e6
        assert values.dtype == np.float64 and values.chunks == (1, 20160, 1)
        residuals = f["measurements/residuals"]
        assert residuals.compression == "gzip" and residuals.shuffle
        assert residuals.chunks == (1, 20160, 1)  # one run per chunk
        assert f["estimation/errors"].shape == (100, 673, 12)  # 14 days every 1800 s, + t_s[0]
    print(
        f"paper-sized results file: {size_mb:.2f} MB, of which measurement values "
        f"{values_mb:.2f} MB ({raw_values_mb:.2f} MB raw)"
    )
    assert size_mb - values_mb <= 15.0
    assert values_mb <= 0.75 * raw_values_mb


def test_design_note_lists_every_dataset_of_the_layout():
    text = DOC.read_text()
    missing = [path for path in LAYOUT if f"`{path}`" not in text]
    assert not missing, f"docs/design/results-file.md lacks {missing}"
    assert all(f"`{path}` (optional)" in text for path in OPTIONAL)
    assert layout_markdown() in text, "paste layout_markdown() into docs/design/results-file.md"


def test_design_note_lists_the_observability_group():
    text = DOC.read_text(encoding="utf-8")
    assert layout_markdown(OBSERVABILITY_LAYOUT, OBSERVABILITY_OPTIONAL) in text, (
        "paste layout_markdown(OBSERVABILITY_LAYOUT, OBSERVABILITY_OPTIONAL) into "
        "docs/design/results-file.md"
    )


def test_reads_files_written_before_the_crlb(tmp_path):
    """A file without the CRLB datasets (an older writer) reads with crlb_sigmas None."""
    written = _synthetic_result()
    old = dataclasses.replace(
        written,
        crlb_sigmas=None,
        summary=dataclasses.replace(written.summary, filter_efficiency={}, crlb_prior=""),
    )
    stored = read_campaign(_write(tmp_path / "old.h5", old))
    assert stored.result.crlb_sigmas is None
    assert stored.result.summary.filter_efficiency == {}
    assert stored.result.summary.crlb_prior == ""


def test_filter_efficiency_round_trips(tmp_path):
    written = _synthetic_result()
    summary = read_summary(_write(tmp_path / "r.h5", written))
    assert _same(summary.filter_efficiency, written.summary.filter_efficiency)
    assert summary.crlb_prior == "monte_carlo"


def test_design_note_plain_h5py_example_runs(tmp_path, monkeypatch, capsys):
    example = re.search(r"```python\n(.*?)```", DOC.read_text(), re.DOTALL).group(1)
    assert len(example.splitlines()) == 5
    _write(tmp_path / "results.h5", _synthetic_result())
    monkeypatch.chdir(tmp_path)
    exec(compile(example, str(DOC), "exec"), {})
    assert "0.1.0 20270301" in capsys.readouterr().out


def test_availability_and_warnings_round_trip(tmp_path):
    """The measurements lost per cause and the warnings of a campaign come back from its file
    (sweep tables, `liaison report` and `sweep --json` read them there)."""
    from liaison_cli.campaign.result import (
        CampaignWarning,
        MeasurementLoss,
        ObservableAvailability,
    )

    written = _synthetic_result()
    name = written.observable_names[0]
    availability = {
        name: ObservableAvailability(
            observable=name,
            cadence_s=60.0,
            scheduled_epochs=240,
            measured_epochs=200,
            occultation=MeasurementLoss(
                epochs=25, lost_s=1500.0, intervals=2, spans_s=((60.0, 600.0), (900.0, 1800.0))
            ),
            link_closure=MeasurementLoss(
                epochs=15, lost_s=900.0, intervals=1, spans_s=((1.0, 9.0),)
            ),
        )
    }
    warning = CampaignWarning(
        spacecraft="LUMIO",
        kind="leaves_region",
        t_s=2_557_440.0,
        day=29.6,
        distance_m=2.33e8,
        limit_m=2.33e8,
        message="LUMIO leaves the neighbourhood of L2 on day 29.6",
    )
    summary = dataclasses.replace(written.summary, availability=availability, warnings=(warning,))
    written = dataclasses.replace(written, summary=summary)
    read = read_summary(_write(tmp_path / "r.h5", written))
    assert read.availability == availability and read.warnings == (warning,)


def test_reads_format_1_files_and_refuses_older_ones_naming_both_versions(tmp_path):
    """A format 1 file: no measurement values, no epoch attributes, no dimension scales."""
    written = _synthetic_result()
    path = _write(tmp_path / "v1.h5", written)
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = 1
        del f["measurements/values"]
        scales = []
        f.visititems(lambda name, obj: scales.append(name) if is_dimension_only(obj) else None)
        for name in scales:
            del f[name]
        f.visititems(
            lambda name, obj: [obj.attrs.__delitem__(a) for a in ("epoch",) if a in obj.attrs]
        )
    stored = read_campaign(path)
    assert stored.format_version == 1 and stored.result.measurement_values is None
    assert stored.state_reference.frame.value == "em_rotating"
    assert stored.state_reference.epoch == NO_CALENDAR_EPOCH
    np.testing.assert_array_equal(stored.result.true_bias, written.true_bias)
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = 0
    with pytest.raises(ResultsFileError, match=r"format version 0, this liaison reads versions 1"):
        read_campaign(path)
