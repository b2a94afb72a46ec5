"""Our messages against an independent CCSDS implementation: ccsds-ndm (GPL-3, test extra
only; liaison_cli never imports it, tests/test_architecture.py checks).

1. ccsds-ndm reads every message we write, with warnings turned into errors, and finds there
   what we wrote: each keyword's value and every number, compared field by field (ccsds-ndm
   drops keywords it does not know silently, so "it parsed" alone would prove little).
2. The object tree it builds satisfies the NDM/XML schema's constraints that its generated
   classes carry: required elements present, string patterns (epochs, PATH) matched.
3. Our readers read the KVN that ccsds-ndm writes from that tree, and get our data back.
"""

from __future__ import annotations

import dataclasses
import enum
import re
import warnings

import numpy as np
import pytest
from ccsds_messages import (
    assert_within_printed,
    epoch_texts,
    offset_epochs,
    sample_oem,
    sample_opm,
    sample_tdm,
    sampled_series,
    state_rows,
)
from ccsds_ndm.mapping import NDMFileFormats
from ccsds_ndm.ndm_io import NdmIo
from hypothesis import example, given, settings
from hypothesis import strategies as st

from liaison_cli.ccsds import (
    SUPPORTED_TIME_SYSTEMS,
    Oem,
    OemSegment,
    Tdm,
    TdmSegment,
    parse_oem,
    parse_opm,
    parse_tdm,
    write_oem,
    write_opm,
    write_tdm,
)
from liaison_cli.ccsds.kvn import format_number

_KM = 1000.0


def _ndm_read(text: str):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return NdmIo().from_string(text)


def _schema_problems(node, path: str = "") -> list[str]:
    """Required elements missing and patterns not matched in an xsdata object tree."""
    problems = []
    if isinstance(node, list):
        for i, item in enumerate(node):
            problems += _schema_problems(item, f"{path}[{i}]")
        return problems
    if not dataclasses.is_dataclass(node):
        return problems
    for f in dataclasses.fields(node):
        value = getattr(node, f.name)
        meta = f.metadata
        where = f"{path}.{meta.get('name', f.name)}"
        if meta.get("required") and value is None:
            problems.append(f"{where}: required, missing")
        pattern = meta.get("pattern")
        if pattern and value is not None and not re.fullmatch(pattern, str(value)):
            problems.append(f"{where}: {value!r} does not match {pattern}")
        if value is not None and not isinstance(value, (str, int, float, enum.Enum)):
            problems += _schema_problems(value, where)
    return problems


def _value(quantity) -> float:
    return quantity.value if hasattr(quantity, "value") else float(quantity)


def test_ccsds_ndm_reads_our_oem_field_by_field():
    oem = sample_oem()
    text = write_oem(oem)
    tree = _ndm_read(text)
    assert type(tree).__name__ == "Oem" and tree.version == "2.0"
    assert _schema_problems(tree) == []
    assert (tree.header.originator, tree.header.comment) == ("LIAISON", ["made by the tests"])
    ours = oem.segments[0]
    (segment,) = tree.body.segment
    meta = segment.metadata
    assert (
        meta.object_name,
        meta.object_id,
        meta.center_name,
        meta.ref_frame,
        meta.time_system,
    ) == ("LUMIO", "LUMIO", "EARTH", "EME2000", "UTC")
    assert (meta.start_time, meta.stop_time) == (ours.start_time.text(), ours.stop_time.text())
    assert (meta.interpolation, meta.interpolation_degree) == ("LAGRANGE", 7)
    assert meta.comment == ["truth of run 0"]
    rows = segment.data.state_vector
    assert [row.epoch for row in rows] == ours.epochs.format()
    theirs = np.array(
        [
            [_value(getattr(row, k)) for k in ("x", "y", "z", "x_dot", "y_dot", "z_dot")]
            for row in rows
        ]
    )
    # the same numbers as the text holds: what we printed, parsed by another implementation
    printed = np.vectorize(lambda v: float(format_number(v)))(ours.states_si / _KM)
    assert np.array_equal(theirs, printed)
    assert len(segment.data.covariance_matrix) == 2
    block = segment.data.covariance_matrix[1]
    assert block.epoch == ours.covariance.epochs.format()[1]
    expected = ours.covariance.matrices_si[1] / _KM**2
    axes = ["x", "y", "z", "x_dot", "y_dot", "z_dot"]
    for i in range(6):
        for j in range(i + 1):
            got = _value(getattr(block, f"c{axes[i]}_{axes[j]}"))
            assert got == float(format_number(expected[i, j]))


def test_ccsds_ndm_reads_our_tdm_field_by_field():
    tdm = sample_tdm()
    tree = _ndm_read(write_tdm(tdm))
    assert type(tree).__name__ == "Tdm" and tree.version == "2.0"
    assert _schema_problems(tree) == []
    assert tree.header.message_id == "RUN-0"
    ours = tdm.segments[0]
    (segment,) = tree.body.segment
    meta = segment.metadata
    assert (meta.participant_1, meta.participant_2, meta.path) == ("LUMIO", "LPF", "1,2,1")
    assert (meta.mode.value, meta.timetag_ref.value, meta.range_units.value) == (
        "SEQUENTIAL",
        "RECEIVE",
        "km",
    )
    assert meta.time_system == "UTC" and meta.data_types == "RANGE,DOPPLER_INSTANTANEOUS"
    assert "RANGE 1-sigma: 1.000000000000000e-03 km" in meta.comment
    observations = segment.data.observation
    ranges = [(o.epoch, o.range) for o in observations if o.range is not None]
    rates = [
        (o.epoch, o.doppler_instantaneous)
        for o in observations
        if o.doppler_instantaneous is not None
    ]
    assert [e for e, _ in ranges] == ours.range_epochs.format()
    assert [e for e, _ in rates] == ours.range_rate_epochs.format()
    assert [v for _, v in ranges] == [float(format_number(v)) for v in ours.range_m / _KM]
    assert [v for _, v in rates] == [float(format_number(v)) for v in ours.range_rate_m_s / _KM]


def test_ccsds_ndm_reads_our_opm_field_by_field():
    opm = sample_opm()
    tree = _ndm_read(write_opm(opm))
    assert type(tree).__name__ == "Opm" and tree.version == "2.0"
    assert _schema_problems(tree) == []
    data = tree.body.segment.data
    assert tree.body.segment.metadata.time_system == "TDB"
    assert data.state_vector.epoch == opm.epoch.text()
    state = [
        data.state_vector.x,
        data.state_vector.y,
        data.state_vector.z,
        data.state_vector.x_dot,
        data.state_vector.y_dot,
        data.state_vector.z_dot,
    ]
    assert [s.units.value for s in state] == ["km"] * 3 + ["km/s"] * 3
    assert [s.value for s in state] == [float(format_number(v)) for v in opm.state_si / _KM]
    assert _value(data.spacecraft_parameters.mass) == 280.0
    assert data.spacecraft_parameters.solar_rad_coeff == 1.8
    cov = data.covariance_matrix
    assert cov.cx_x.units.value == "km**2" and cov.cz_dot_z_dot.units.value == "km**2/s**2"
    assert cov.cy_dot_x.value == float(format_number(opm.covariance_si[4, 0] / _KM**2))


@pytest.mark.parametrize(
    ("sample", "write", "parse"),
    [
        (sample_oem, write_oem, parse_oem),
        (sample_tdm, write_tdm, parse_tdm),
        (sample_opm, write_opm, parse_opm),
    ],
    ids=["oem", "tdm", "opm"],
)
def test_we_read_what_ccsds_ndm_writes(sample, write, parse):
    ours = sample()
    their_text = NdmIo().to_string(_ndm_read(write(ours)), NDMFileFormats.KVN)
    assert their_text != write(ours)  # another writer: other layout and number format
    back = parse(their_text)
    if hasattr(ours, "segments") and hasattr(ours.segments[0], "states_si"):
        a, b = ours.segments[0], back.segments[0]
        assert b.epochs.equals(a.epochs)
        assert_within_printed(b.states_si, a.states_si, _KM)
        assert_within_printed(b.covariance.matrices_si, a.covariance.matrices_si, _KM**2)
        assert (b.interpolation, b.comments) == (a.interpolation, a.comments)
    elif hasattr(ours, "segments"):
        a, b = ours.segments[0], back.segments[0]
        assert b.range_epochs.equals(a.range_epochs) and b.range_rate_epochs.equals(
            a.range_rate_epochs
        )
        assert_within_printed(b.range_m, a.range_m, _KM)
        assert_within_printed(b.range_rate_m_s, a.range_rate_m_s, _KM)
        assert (b.range_sigma_m, b.participants, b.path) == (
            a.range_sigma_m,
            a.participants,
            a.path,
        )
    else:
        assert back.epoch.equals(ours.epoch)
        assert_within_printed(back.state_si, ours.state_si, _KM)
        assert_within_printed(back.covariance_si, ours.covariance_si, _KM**2)
        assert back.mass_kg == ours.mass_kg


@settings(max_examples=25, deadline=None)
@given(
    reference=epoch_texts(),
    time_system=st.sampled_from(SUPPORTED_TIME_SYSTEMS),
    series=sampled_series(
        st.tuples(state_rows, st.floats(1.0, 1e9)).map(lambda row: (*row[0], row[1])),
        max_size=4,
    ),
)
@example(  # a reference past the millisecond, offsets 1 ms apart (test_round_trip.py)
    reference="1900-01-01T00:00:00.0005",
    time_system="UTC",
    series=(
        np.array([0.001, 0.002]),
        np.array([[3.8e8, -1.0, 0.0, 1.0e3, 0.5, -2.0e-3, 7.0e7]] * 2),
    ),
)
def test_ccsds_ndm_reads_random_oems_and_tdms_as_written(reference, time_system, series):
    offsets, values = series
    states, ranges = values[:, :6], values[:, 6]
    epochs = offset_epochs(reference, time_system, offsets)
    segment = OemSegment(
        object_name="LPF",
        object_id="LPF",
        center_name="MOON",
        ref_frame="GCRF",
        epochs=epochs,
        states_si=states,
    )
    tree = _ndm_read(write_oem(Oem(header=sample_oem().header, segments=(segment,))))
    assert _schema_problems(tree) == []
    rows = tree.body.segment[0].data.state_vector
    assert [row.epoch for row in rows] == epochs.format()
    got = np.array(
        [[_value(getattr(r, k)) for k in ("x", "y", "z", "x_dot", "y_dot", "z_dot")] for r in rows]
    )
    assert np.array_equal(got, np.vectorize(lambda v: float(format_number(v)))(states / _KM))
    link = TdmSegment(
        participants=("A", "B"),
        time_system=time_system,
        range_epochs=epochs,
        range_m=ranges,
        range_sigma_m=0.5,
    )
    tree = _ndm_read(write_tdm(Tdm(header=sample_tdm().header, segments=(link,))))
    assert _schema_problems(tree) == []
    observations = tree.body.segment[0].data.observation
    assert [o.epoch for o in observations] == epochs.format()
    assert [o.range for o in observations] == [float(format_number(v)) for v in ranges / _KM]
