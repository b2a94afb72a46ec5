"""Every message liaison writes reads back as the same data, to the printed precision
(16 significant digits in km and km/s; epochs exactly), for random states, epochs and
covariances."""

from __future__ import annotations

import numpy as np
import pytest
from ccsds_messages import (
    CREATED,
    assert_within_printed,
    epoch_texts,
    header,
    offset_epochs,
    positions,
    sample_oem,
    sample_opm,
    sample_tdm,
    sampled_series,
    state_rows,
    velocities,
)
from hypothesis import example, given, settings
from hypothesis import strategies as st

from liaison_cli.ccsds import (
    Epochs,
    Oem,
    OemCovariance,
    OemSegment,
    Opm,
    Tdm,
    TdmSegment,
    parse_oem,
    parse_opm,
    parse_tdm,
    read_oem,
    write_oem,
    write_opm,
    write_tdm,
)
from liaison_cli.ccsds.epochs import SUPPORTED_TIME_SYSTEMS

time_systems = st.sampled_from(SUPPORTED_TIME_SYSTEMS)
_KM = 1000.0
#: Found by hypothesis: a reference with a digit past the millisecond and offsets 1 ms apart,
#: which epochs printed to the millisecond merged (0.0015 and 0.0025 s both ...00.002).
_SUB_MS_REFERENCE = "1900-01-01T00:00:00.0005"
_ONE_MS_APART = np.array([0.001, 0.002])


def _covariances(rng: np.random.Generator, m: int) -> np.ndarray:
    a = rng.normal(size=(m, 6, 6)) * [1e4, 1e4, 1e4, 1e-1, 1e-1, 1e-1]
    return a @ a.transpose(0, 2, 1)


@settings(max_examples=60, deadline=None)
@given(
    reference=epoch_texts(),
    time_system=time_systems,
    series=sampled_series(state_rows),
    with_covariance=st.booleans(),
)
@example(
    reference=_SUB_MS_REFERENCE,
    time_system="UTC",
    series=(_ONE_MS_APART, np.array([[3.8e8, -1.0, 0.0, 1.0e3, 0.5, -2.0e-3]] * 2)),
    with_covariance=False,
)
def test_oem_round_trip(reference, time_system, series, with_covariance):
    offsets, states = series
    n = offsets.size
    epochs = offset_epochs(reference, time_system, offsets)
    covariance = None
    if with_covariance:
        rng = np.random.default_rng(n)
        covariance = OemCovariance(
            epochs=epochs[:1],
            matrices_si=_covariances(rng, 1),
            ref_frames=("GCRF",),
            comments=(("at the first epoch",),),
        )
    segment = OemSegment(
        object_name="LUMIO",
        object_id="2024-000A",
        center_name="MOON",
        ref_frame="ICRF",
        epochs=epochs,
        states_si=states,
        comments=("a comment",),
        data_comments=("data",),
        covariance=covariance,
    )
    oem = Oem(header=header(), segments=(segment, segment))
    back = parse_oem(write_oem(oem))
    assert len(back.segments) == 2
    got = back.segments[1]
    assert got.epochs.equals(epochs)
    assert got.start_time.equals(epochs[0]) and got.stop_time.equals(epochs[-1])
    assert (got.object_name, got.object_id, got.center_name, got.ref_frame) == (
        "LUMIO",
        "2024-000A",
        "MOON",
        "ICRF",
    )
    assert got.comments == ("a comment",) and got.data_comments == ("data",)
    assert_within_printed(got.states_si[:, :3], states[:, :3], _KM)
    assert_within_printed(got.states_si[:, 3:], states[:, 3:], _KM)
    if with_covariance:
        assert got.covariance.ref_frames == ("GCRF",)
        assert got.covariance.comments == (("at the first epoch",),)
        assert_within_printed(got.covariance.matrices_si, covariance.matrices_si, _KM**2)
        assert np.array_equal(
            got.covariance.matrices_si, got.covariance.matrices_si.transpose(0, 2, 1)
        )
    assert back.header.creation_date.equals(CREATED)


@settings(max_examples=60, deadline=None)
@given(
    reference=epoch_texts(),
    time_system=time_systems,
    range_series=sampled_series(st.floats(1.0, 1e9)),
    rate_series=sampled_series(velocities),
    path=st.sampled_from(["1,2,1", "2,1,2", "1,2", "2,1"]),
)
@example(
    reference=_SUB_MS_REFERENCE,
    time_system="UTC",
    range_series=(_ONE_MS_APART, np.array([7.0e7, 7.0e7 + 1.0])),
    rate_series=(_ONE_MS_APART, np.array([-1.0e2, 1.0e2])),
    path="1,2,1",
)
def test_tdm_round_trip(reference, time_system, range_series, rate_series, path):
    (range_offsets, ranges), (rate_offsets, rates) = range_series, rate_series
    segment = TdmSegment(
        participants=("LPF", "LUMIO"),
        time_system=time_system,
        path=path,
        range_epochs=offset_epochs(reference, time_system, range_offsets),
        range_m=ranges,
        range_sigma_m=2.5,
        range_rate_epochs=offset_epochs(reference, time_system, rate_offsets),
        range_rate_m_s=rates,
        range_rate_sigma_m_s=1.5e-4,
        comments=("liaison",),
        data_comments=("simulated",),
        extra_metadata=(("TRACK_ID", "RUN_0"), ("DATA_QUALITY", "VALIDATED")),
    )
    back = parse_tdm(write_tdm(Tdm(header=header(message_id="42"), segments=(segment,))))
    got = back.segments[0]
    assert back.header.message_id == "42"
    assert (got.participants, got.path, got.time_system) == (("LPF", "LUMIO"), path, time_system)
    assert got.initiator == segment.initiator and got.is_two_way == (len(path) == 5)
    assert got.range_epochs.equals(segment.range_epochs)
    assert got.range_rate_epochs.equals(segment.range_rate_epochs)
    assert_within_printed(got.range_m, ranges, _KM)
    assert_within_printed(got.range_rate_m_s, rates, _KM)
    assert_within_printed(got.range_sigma_m, 2.5, _KM)
    assert_within_printed(got.range_rate_sigma_m_s, 1.5e-4, _KM)
    assert got.comments == ("liaison",) and got.data_comments == ("simulated",)
    assert got.extra_metadata == segment.extra_metadata
    if time_system == "UTC":
        assert got.start_time is not None and got.stop_time is not None
    else:
        assert got.start_time is None  # START/STOP_TIME are UTC by the standard: not guessed


@settings(max_examples=60, deadline=None)
@given(
    reference=epoch_texts(),
    time_system=time_systems,
    state=st.tuples(positions, positions, positions, velocities, velocities, velocities),
    seed=st.integers(0, 2**32 - 1),
)
def test_opm_round_trip(reference, time_system, state, seed):
    cov = _covariances(np.random.default_rng(seed), 1)[0]
    opm = Opm(
        header=header(),
        object_name="LPF",
        object_id="LPF",
        center_name="EARTH",
        ref_frame="EME2000",
        epoch=Epochs.parse_one(reference, time_system),
        state_si=np.array(state),
        covariance_si=cov,
        cov_ref_frame="EME2000",
        mass_kg=22.0,
        solar_rad_area_m2=0.41,
        solar_rad_coeff=1.08,
        drag_area_m2=0.41,
        drag_coeff=2.2,
        covariance_comments=("filter a priori",),
    )
    got = parse_opm(write_opm(opm))
    assert got.epoch.equals(opm.epoch)
    assert_within_printed(got.state_si, opm.state_si, _KM)
    assert_within_printed(got.covariance_si, cov, _KM**2)
    assert (got.mass_kg, got.drag_coeff, got.solar_rad_area_m2) == (22.0, 2.2, 0.41)
    assert got.cov_ref_frame == "EME2000" and got.covariance_comments == ("filter a priori",)


def test_the_samples_round_trip_and_read_from_a_file(tmp_path):
    oem = sample_oem()
    path = tmp_path / "truth.oem"
    path.write_text(write_oem(oem))
    got = read_oem(path)
    assert_within_printed(got.segments[0].states_si, oem.segments[0].states_si, _KM)
    assert got.segments[0].interpolation == "LAGRANGE" and got.segments[0].interpolation_degree == 7
    assert parse_tdm(write_tdm(sample_tdm())).segments[0].range_sigma_m == 1.0
    assert parse_opm(write_opm(sample_opm())).solar_rad_coeff == 1.8


def test_writing_is_deterministic_and_16_digits_a_number():
    text = write_oem(sample_oem())
    assert text == write_oem(sample_oem())
    state_line = next(
        line for line in text.splitlines() if line.startswith("2024-04-18T21:00:00.000")
    )
    mantissas = [field.split("e")[0].lstrip("+-") for field in state_line.split()[1:]]
    # KVN allows at most 16 digits in a mantissa (TDM 503.0-B-2 4.3.5, ODM 7.5.6)
    assert all(len(m.replace(".", "")) == 16 for m in mantissas)


def test_an_opm_without_spacecraft_parameters_or_with_all_of_them():
    base = sample_opm()
    bare = Opm(
        header=base.header,
        object_name="LPF",
        object_id="LPF",
        center_name="MOON",
        ref_frame="ICRF",
        epoch=base.epoch,
        state_si=base.state_si,
    )
    assert "MASS" not in write_opm(bare) and parse_opm(write_opm(bare)).covariance_si is None
    partial = Opm(
        header=base.header,
        object_name="LPF",
        object_id="LPF",
        center_name="MOON",
        ref_frame="ICRF",
        epoch=base.epoch,
        state_si=base.state_si,
        mass_kg=280.0,
    )
    with pytest.raises(ValueError, match="all five spacecraft parameters"):
        write_opm(partial)


def test_a_message_in_another_writers_style_reads():
    """What other producers do and the standard allows: CRLF line ends, day-of-year epochs
    with 'Z', lower-case text values, tabs and runs of blanks, accelerations, blank lines."""
    text = "\r\n".join(
        [
            "CCSDS_OEM_VERS = 2.0",
            "   COMMENT   written elsewhere",
            "CREATION_DATE = 2024-110T00:00:00Z",
            "ORIGINATOR\t=\tGSFC",
            "",
            "META_START",
            "OBJECT_NAME = lunar pathfinder",
            "OBJECT_ID = 2024-000A",
            "CENTER_NAME = Moon",
            "REF_FRAME = icrf",
            "TIME_SYSTEM = tdb",
            "START_TIME = 2024-109T21:00:00",
            "STOP_TIME = 2024-109T21:01:00.000Z",
            "META_STOP",
            "2024-109T21:00:00   1000.0  2000.0 3000.0\t0.1 0.2 0.3  1e-6 2e-6 3e-6",
            "",
            "2024-04-18T21:01:00.000   1000.1  2000.2 3000.3 0.1 0.2 0.3  1E-06 +2.0E-06 3e-6",
            "",
        ]
    )
    oem = parse_oem(text)
    (segment,) = oem.segments
    assert (segment.center_name, segment.ref_frame, segment.time_system) == ("MOON", "ICRF", "TDB")
    assert segment.object_name == "lunar pathfinder"
    assert oem.header.comments == ("  written elsewhere",)  # white space is significant
    assert segment.epochs.format() == ["2024-04-18T21:00:00", "2024-04-18T21:01:00.000"]
    assert np.array_equal(segment.states_si[1], [1000100.0, 2000200.0, 3000300.0, 100, 200, 300])
    assert np.allclose(segment.accelerations_si[0], [1e-3, 2e-3, 3e-3], rtol=1e-15, atol=0)
