"""Calendar epochs: exact round trips, calendar arithmetic against Python's datetime (an
independent implementation of the proleptic Gregorian calendar), and malformed strings."""

from __future__ import annotations

import datetime as dt
from fractions import Fraction

import numpy as np
import pytest
from ccsds_messages import epoch_texts
from hypothesis import example, given
from hypothesis import strategies as st

from liaison_cli.ccsds.epochs import Epochs, EpochSyntaxError


def _exact_seconds(text: str, reference: str) -> Fraction:
    """Seconds between two epoch strings, by datetime (whole seconds) and Fractions."""

    def split(t: str):
        whole, _, fraction = t.partition(".")
        return dt.datetime.fromisoformat(whole), Fraction(int(fraction or 0), 10 ** len(fraction))

    (a, fa), (b, fb) = split(text), split(reference)
    return Fraction(int((a - b).total_seconds())) + fa - fb


@given(st.lists(epoch_texts(), min_size=1, max_size=8))
def test_parse_then_format_gives_the_same_digits(texts):
    assert Epochs.parse(texts, "TDB").format() == texts


@given(st.lists(epoch_texts(), min_size=1, max_size=8), epoch_texts())
def test_seconds_since_matches_datetime_and_fractions(texts, reference):
    got = Epochs.parse(texts, "TT").seconds_since(Epochs.parse_one(reference, "TT"))
    exact = np.array([float(_exact_seconds(t, reference)) for t in texts])
    # whole seconds subtracted as integers, the fraction in attoseconds: one rounding or two
    assert np.all(np.abs(got - exact) <= 2 * np.spacing(np.abs(exact) + 1.0))


@given(epoch_texts(), st.lists(st.floats(-1e8, 1e8, allow_nan=False), min_size=1, max_size=5))
def test_offset_by_matches_datetime_to_the_printed_digits(reference, seconds):
    ref = Epochs.parse_one(reference, "TAI")
    got = ref.offset_by(seconds, decimals=6)
    # the offset epochs, read back, are the reference plus the seconds to half a microsecond
    # (plus the float resolution of the seconds themselves)
    back = got.seconds_since(ref)
    assert np.all(np.abs(back - np.array(seconds)) <= 0.5e-6 + 4 * np.spacing(np.abs(seconds)))
    assert Epochs.parse(got.format(), "TAI").equals(got)


def _units_after_midnight(epochs: Epochs, day: int, decimals: int) -> np.ndarray:
    """``(n,)`` exact integer count of ``10**-decimals`` s from midnight of ``day``."""
    whole = (epochs.day - day) * 86400 + epochs.second
    return whole * 10**decimals + epochs.attosecond // 10 ** (18 - decimals)


@given(
    epoch_texts(),
    st.integers(0, 9),
    st.lists(st.integers(1, 10**6), min_size=1, max_size=6),
)
@example("1900-01-01T00:00:00.0005", 0, [10, 10])  # 1 ms and 2 ms at 4 digits
def test_offset_by_whole_units_from_a_reference_on_the_grid_adds_them_exactly(
    reference, extra_digits, steps
):
    ref = Epochs.parse_one(reference, "TDB")
    decimals = min(12, int(ref.decimals[0]) + extra_digits)  # the reference is on the grid
    units = np.cumsum(steps)
    got = ref.offset_by(units / 10.0**decimals, decimals=decimals)
    start = _units_after_midnight(ref, int(ref.day[0]), decimals)
    assert np.array_equal(_units_after_midnight(got, int(ref.day[0]), decimals) - start, units)
    assert got.first_not_increasing() is None


@given(
    epoch_texts(),
    st.integers(0, 12),
    st.lists(st.integers(2, 10**6), min_size=2, max_size=6),
)
@example("1900-01-01T00:00:00.0005", 3, [1, 2])  # 1.5 and 3.5 ms: .002 and .004
def test_offset_by_keeps_seconds_more_than_a_unit_apart_in_strict_order(reference, decimals, steps):
    # any reference, e.g. with more digits than printed: each epoch within half a unit of
    # its sum, so consecutive ones are their step apart to one unit, never merged
    ref = Epochs.parse_one(reference, "TT")
    got = ref.offset_by(np.cumsum(steps) / 10.0**decimals, decimals=decimals)
    apart = np.diff(_units_after_midnight(got, int(ref.day[0]), decimals))
    assert np.all(np.abs(apart - np.array(steps[1:])) <= 1)
    assert got.first_not_increasing() is None


def test_day_of_year_form_is_the_same_epoch_as_the_calendar_form():
    doy = Epochs.parse(["2024-109T21:00:00.5", "2024-366T00:00:00", "2023-001T00:00:00"], "UTC")
    cal = Epochs.parse(
        ["2024-04-18T21:00:00.5", "2024-12-31T00:00:00", "2023-01-01T00:00:00"], "UTC"
    )
    assert doy.equals(cal)


def test_a_utc_leap_second_round_trips_and_is_refused_in_calendar_seconds():
    epochs = Epochs.parse(["2016-12-31T23:59:60.250"], "UTC")
    assert epochs.format() == ["2016-12-31T23:59:60.250"]
    year, month, day, hour, minute, second = epochs.calendar_fields()
    assert (year[0], month[0], day[0], hour[0], minute[0]) == (2016, 12, 31, 23, 59)
    assert second[0] == 60.25  # what erfa.dtf2d takes for the 61st second
    with pytest.raises(ValueError, match="leap second"):
        epochs.seconds_since(Epochs.parse_one("2016-12-31T00:00:00", "UTC"))
    with pytest.raises(EpochSyntaxError, match="60 only at 23:59 in UTC"):
        Epochs.parse(["2016-12-31T23:59:60"], "TDB")


@given(st.lists(epoch_texts(), min_size=1, max_size=5))
def test_calendar_fields_and_from_calendar_are_inverse(texts):
    epochs = Epochs.parse(texts, "UTC")
    year, month, day, hour, minute, second = epochs.calendar_fields()
    decimals = int(epochs.decimals.max())
    whole = np.floor(second).astype(np.int64)
    fraction = epochs.attosecond // 10 ** (18 - decimals)
    again = Epochs.from_calendar(
        "UTC",
        year,
        month,
        day,
        np.stack([hour, minute, whole, fraction], axis=1),
        decimals=decimals,
    )
    assert np.array_equal(again.seconds_since(epochs[0]), epochs.seconds_since(epochs[0]))


def test_from_datetime_is_the_utc_calendar_of_an_aware_datetime():
    moment = dt.datetime(2024, 4, 18, 23, 0, 0, 250000, tzinfo=dt.timezone(dt.timedelta(hours=2)))
    assert Epochs.from_datetime(moment, decimals=3).text() == "2024-04-18T21:00:00.250"
    with pytest.raises(ValueError, match="aware"):
        Epochs.from_datetime(dt.datetime(2024, 1, 1))


def test_first_not_increasing_finds_a_repeat_and_a_step_back():
    epochs = Epochs.parse(
        ["2024-01-01T00:00:00.1", "2024-01-01T00:00:00.2", "2024-01-01T00:00:00.200"], "TDB"
    )
    assert epochs.first_not_increasing() == 2  # .2 == .200: a repeated epoch
    assert (
        Epochs.parse(["2024-01-02T00:00:00", "2024-01-01T23:59:59.9"], "TDB").first_not_increasing()
        == 1
    )


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("2023-02-29T00:00:00", "no such day"),
        ("2024-13-01T00:00:00", "month"),
        ("2024-04-18T24:00:00", "hour"),
        ("2024-04-18T21:60:00", "minute"),
        ("2024-367T00:00:00", "day of year"),
        ("2024-04-18 21:00:00", "expected YYYY-MM-DD"),
        ("18/04/2024", "expected YYYY-MM-DD"),
        ("2024-04-18T21:00:00." + "1" * 19, "fractional digits"),
    ],
)
def test_malformed_epochs_say_why(text, reason):
    with pytest.raises(EpochSyntaxError, match=reason) as caught:
        Epochs.parse(["2024-04-18T21:00:00", text], "UTC")
    assert caught.value.index == 1


def test_unsupported_time_system_names_those_supported():
    with pytest.raises(ValueError, match="UTC, TAI, TT, TDB"):
        Epochs.parse_one("2024-04-18T21:00:00", "GPS")
