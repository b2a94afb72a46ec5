"""Calendar epochs of CCSDS messages, exact to their printed digits, in their own time system.

A CCSDS epoch is text (``2024-04-18T21:00:00.000``, or the day-of-year form ``2024-109T21:00:00``)
in the message's ``TIME_SYSTEM``. :class:`Epochs` keeps a column of them as integers: the day
number, the whole second of the day and the fraction in attoseconds, so that reading and
writing back gives the same digits (no float Julian date on the way). Seconds since a reference
epoch *in the same time system* come out as float64 (:meth:`Epochs.seconds_since`); converting
between time scales (UTC -> TDB) is liaison_cli/time.py's job, fed by
:meth:`Epochs.calendar_fields` (the arguments of ``erfa.dtf2d``) and answered through
:meth:`Epochs.from_calendar` (what ``erfa.d2dtf`` returns). docs/design/ccsds.md, "Epochs".
"""

from __future__ import annotations

import datetime as _datetime
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: Time systems liaison reads and writes (the scales liaison_cli/time.py converts between).
SUPPORTED_TIME_SYSTEMS = ("UTC", "TAI", "TT", "TDB")
#: Most fractional digits of a second an epoch may carry (attosecond resolution, int64).
MAX_DECIMALS = 18
SECONDS_PER_DAY = 86400
_ATTO = 10**18

# YYYY-MM-DDThh:mm:ss[.d->d][Z] or YYYY-DDDThh:mm:ss[.d->d][Z] (TDM 503.0-B-2 4.3.9, ODM 7.5.10)
_EPOCH = re.compile(
    r"(?P<year>\d{4})-(?:(?P<month>\d{2})-(?P<day>\d{2})|(?P<doy>\d{3}))"
    r"T(?P<hour>\d{2}):(?P<minute>\d{2}):(?P<second>\d{2})(?:\.(?P<fraction>\d*))?Z?"
)
#: Positions of the separators in ``YYYY-MM-DDThh:mm:ss``, and of the digits.
_SEPARATORS = {4: ord("-"), 7: ord("-"), 10: ord("T"), 13: ord(":"), 16: ord(":")}
_DIGITS_19 = [i for i in range(19) if i not in _SEPARATORS]


class EpochSyntaxError(ValueError):
    """An epoch string that is not a valid CCSDS epoch; ``index`` is its place in the column."""

    def __init__(self, index: int, text: str, reason: str):
        super().__init__(f"{text!r}: {reason}")
        self.index = index
        self.text = text
        self.reason = reason


def check_time_system(time_system: str) -> str:
    """Return ``time_system`` if liaison supports it, else raise ValueError naming those it does."""
    if time_system not in SUPPORTED_TIME_SYSTEMS:
        raise ValueError(
            f"unsupported time system {time_system!r}: liaison supports "
            f"{', '.join(SUPPORTED_TIME_SYSTEMS)}"
        )
    return time_system


@dataclass(frozen=True, slots=True, eq=False)
class Epochs:
    """A column of calendar epochs in one time system, exact to their printed digits.

    Attributes
    ----------
    time_system : str
        One of :data:`SUPPORTED_TIME_SYSTEMS`.
    day : np.ndarray
        ``(n,)`` int64, days since 1970-01-01 in the proleptic Gregorian calendar.
    second : np.ndarray
        ``(n,)`` int64, whole seconds of the day, 0..86399 (86400 in a UTC leap second).
    attosecond : np.ndarray
        ``(n,)`` int64, the fraction of the second in 1e-18 s.
    decimals : np.ndarray
        ``(n,)`` int64, fractional digits each epoch is printed with (0..18).
    """

    time_system: str
    day: np.ndarray
    second: np.ndarray
    attosecond: np.ndarray
    decimals: np.ndarray

    def __post_init__(self) -> None:
        check_time_system(self.time_system)

    def __len__(self) -> int:
        return int(self.day.shape[0])

    def __getitem__(self, index) -> Epochs:
        """The epochs at ``index`` (an int gives a column of one)."""
        if isinstance(index, (int, np.integer)):
            index = slice(int(index), int(index) + 1 or None)
        return Epochs(
            self.time_system,
            self.day[index],
            self.second[index],
            self.attosecond[index],
            self.decimals[index],
        )

    # -- construction --------------------------------------------------------------------

    @classmethod
    def parse(cls, texts: Sequence[str], time_system: str) -> Epochs:
        """Parse CCSDS epoch strings in ``time_system``.

        Raises
        ------
        EpochSyntaxError
            For the first string that is malformed or names no valid date/time; its ``index``
            says which.
        ValueError
            For an unsupported ``time_system``.
        """
        check_time_system(time_system)
        fields = _parse_fixed(texts)
        if fields is None:
            fields = _parse_general(texts)
        year, month, dom, doy, hour, minute, second, fraction, decimals = fields
        _validate(texts, time_system, year, month, dom, doy, hour, minute, second, decimals)
        day = np.where(
            doy > 0,
            _days_from_civil(year, np.ones_like(year), np.ones_like(year)) + doy - 1,
            _days_from_civil(year, np.maximum(month, 1), np.maximum(dom, 1)),
        )
        seconds = hour * 3600 + minute * 60 + second
        atto = fraction * 10 ** (MAX_DECIMALS - decimals)
        return cls(time_system, day, seconds, atto, decimals)

    @classmethod
    def parse_one(cls, text: str, time_system: str) -> Epochs:
        """Parse one epoch string (a column of one)."""
        return cls.parse([text], time_system)

    @classmethod
    def from_calendar(
        cls,
        time_system: str,
        year,
        month,
        day,
        hms_fraction,
        *,
        decimals: int,
    ) -> Epochs:
        """Epochs from calendar fields, as ``erfa.d2dtf(scale, decimals, d1, d2)`` returns them.

        Parameters
        ----------
        year, month, day : array_like of int
            ``(n,)`` calendar date.
        hms_fraction : array_like of int
            ``(n, 4)`` hour, minute, whole second, and the fraction in units of
            ``10**-decimals`` s (erfa's ``ihmsf``).
        decimals : int
            Fractional digits (0..18).
        """
        if not 0 <= decimals <= MAX_DECIMALS:
            raise ValueError(f"decimals must be in 0..{MAX_DECIMALS}, got {decimals}")
        year, month, day = (
            np.atleast_1d(np.asarray(v, dtype=np.int64)) for v in (year, month, day)
        )
        ihmsf = np.asarray(hms_fraction, dtype=np.int64).reshape(-1, 4)
        texts = [
            _compose(int(y), int(m), int(d), int(h), int(mi), int(s), int(f), decimals)
            for y, m, d, (h, mi, s, f) in zip(year, month, day, ihmsf, strict=True)
        ]
        return cls.parse(texts, time_system)  # one validation path for every epoch

    @classmethod
    def from_datetime(cls, moment: _datetime.datetime, *, decimals: int = 0) -> Epochs:
        """A UTC epoch from an aware ``datetime`` (e.g. a message's CREATION_DATE)."""
        if moment.tzinfo is None:
            raise ValueError("from_datetime needs an aware datetime (e.g. datetime.now(UTC))")
        utc = moment.astimezone(_datetime.UTC)
        fraction = (
            utc.microsecond * 10**decimals // 10**6
            if decimals <= 6
            else (utc.microsecond * 10 ** (decimals - 6))
        )
        return cls.from_calendar(
            "UTC",
            [utc.year],
            [utc.month],
            [utc.day],
            [[utc.hour, utc.minute, utc.second, fraction]],
            decimals=decimals,
        )

    def offset_by(self, seconds, *, decimals: int = 6) -> Epochs:
        """Epochs ``seconds`` after this single epoch, rounded to ``decimals`` digits.

        Calendar arithmetic (86400 s a day): exact elapsed time for TAI, TT and TDB; for UTC it
        counts no leap second, so UTC grids are made through liaison_cli/time.py instead.

        Each epoch is the nearest ``10**-decimals`` s to the reference plus its seconds (to
        float resolution), so increasing seconds give non-decreasing epochs, and strictly
        increasing ones (what an OEM or TDM needs) when consecutive seconds are more than one
        unit of the last digit apart, or exactly whole units apart and the reference has at
        most ``decimals`` digits (then the epochs are the reference plus whole units). A
        reference with more digits puts the sums off the grid: ``...00.0005`` plus 0.001 and
        0.002 s at ``decimals=3`` are 0.0015 and 0.0025 s, both nearest to ``...00.002``.

        Parameters
        ----------
        seconds : array_like
            ``(n,)`` float seconds after ``self`` (which holds one epoch).
        decimals : int
            Fractional digits of the result (0..12: float seconds resolve no better).
        """
        if len(self) != 1:
            raise ValueError("offset_by needs a single reference epoch")
        if not 0 <= decimals <= 12:
            raise ValueError(f"decimals must be in 0..12, got {decimals}")
        seconds = np.atleast_1d(np.asarray(seconds, dtype=np.float64))
        if not np.all(np.isfinite(seconds)):
            raise ValueError("offset_by needs finite seconds")
        whole = np.floor(seconds)
        fraction = (seconds - whole) + self.attosecond[0] / _ATTO  # in [0, 2)
        units = np.rint(fraction * 10.0**decimals).astype(np.int64)
        carry, units = np.divmod(units, 10**decimals)
        total = self.second[0] + whole.astype(np.int64) + carry
        day_carry, second = np.divmod(total, SECONDS_PER_DAY)
        n = seconds.shape[0]
        return Epochs(
            self.time_system,
            self.day[0] + day_carry,
            second,
            units * 10 ** (MAX_DECIMALS - decimals),
            np.full(n, decimals, dtype=np.int64),
        )

    # -- reading out ---------------------------------------------------------------------

    def format(self) -> list[str]:
        """The epochs as CCSDS strings ``YYYY-MM-DDThh:mm:ss[.f]``, each with its digits."""
        year, month, day = _civil_from_days(self.day)
        leap = self.second >= SECONDS_PER_DAY  # 23:59:60 of a UTC leap-second day
        sod = np.where(leap, SECONDS_PER_DAY - 1, self.second)
        hour, rest = np.divmod(sod, 3600)
        minute, second = np.divmod(rest, 60)
        second = second + leap
        fraction = self.attosecond // 10 ** (MAX_DECIMALS - self.decimals)
        return [
            _compose(y, m, d, h, mi, s, f, n)
            for y, m, d, h, mi, s, f, n in zip(
                year.tolist(),
                month.tolist(),
                day.tolist(),
                hour.tolist(),
                minute.tolist(),
                second.tolist(),
                fraction.tolist(),
                self.decimals.tolist(),
                strict=True,
            )
        ]

    def text(self) -> str:
        """The single epoch of a column of one, as a CCSDS string."""
        if len(self) != 1:
            raise ValueError(f"text() needs a single epoch, this column holds {len(self)}")
        return self.format()[0]

    def seconds_since(self, reference: Epochs) -> np.ndarray:
        """Return ``(n,)`` float64 seconds from ``reference`` (one epoch, same time system).

        The whole seconds are subtracted as integers and the fractions in attoseconds, so the
        result is within one rounding of the exact difference. Calendar arithmetic: exact
        elapsed time in TAI, TT and TDB; a UTC difference counts no leap second, so a UTC epoch
        *in* a leap second is refused (convert UTC through liaison_cli/time.py).
        """
        if len(reference) != 1:
            raise ValueError("seconds_since needs a single reference epoch")
        if reference.time_system != self.time_system:
            raise ValueError(
                f"seconds_since needs one time system, got {self.time_system} epochs and a "
                f"{reference.time_system} reference (liaison_cli/time.py converts scales)"
            )
        if np.any(self.second >= SECONDS_PER_DAY) or reference.second[0] >= SECONDS_PER_DAY:
            raise ValueError(
                "a UTC leap second (hh:mm:60) has no calendar-seconds value; convert UTC "
                "through liaison_cli/time.py"
            )
        whole = (self.day - reference.day[0]) * SECONDS_PER_DAY + (
            self.second - reference.second[0]
        )
        fraction = (self.attosecond - reference.attosecond[0]) / _ATTO
        return whole.astype(np.float64) + fraction

    def calendar_fields(self) -> tuple[np.ndarray, ...]:
        """Return ``(year, month, day, hour, minute, second)``: int64 arrays and float64 seconds
        with their fraction, the arguments of ``erfa.dtf2d(time_system, ...)`` (which handles
        the 61-second minute of a UTC leap second)."""
        year, month, day = _civil_from_days(self.day)
        leap = self.second >= SECONDS_PER_DAY
        sod = np.where(leap, SECONDS_PER_DAY - 1, self.second)
        hour, rest = np.divmod(sod, 3600)
        minute, second = np.divmod(rest, 60)
        return year, month, day, hour, minute, (second + leap) + self.attosecond / _ATTO

    def equals(self, other: Epochs) -> bool:
        """True if both columns hold the same epochs, printed with the same digits."""
        return (
            self.time_system == other.time_system
            and len(self) == len(other)
            and bool(
                np.array_equal(self.day, other.day)
                and np.array_equal(self.second, other.second)
                and np.array_equal(self.attosecond, other.attosecond)
                and np.array_equal(self.decimals, other.decimals)
            )
        )

    def first_not_increasing(self) -> int | None:
        """Index of the first epoch not strictly after its predecessor, or None."""
        if len(self) < 2:
            return None
        whole = self.day * SECONDS_PER_DAY + self.second
        dw = np.diff(whole)
        later = (dw > 0) | ((dw == 0) & (np.diff(self.attosecond) > 0))
        bad = np.flatnonzero(~later)
        return int(bad[0]) + 1 if bad.size else None

    def compare(self, other: Epochs) -> np.ndarray:
        """``(n,)`` -1, 0 or 1: each epoch before, at or after the single epoch ``other``."""
        whole = self.day * SECONDS_PER_DAY + self.second
        ref = other.day[0] * SECONDS_PER_DAY + other.second[0]
        return np.where(
            whole != ref,
            np.sign(whole - ref),
            np.sign(self.attosecond - other.attosecond[0]),
        )


def concatenate(columns: Sequence[Epochs]) -> Epochs:
    """One column from several in the same time system."""
    systems = {c.time_system for c in columns}
    if len(systems) != 1:
        raise ValueError(f"cannot join epochs of several time systems: {sorted(systems)}")
    return Epochs(
        systems.pop(),
        *(
            np.concatenate([getattr(c, name) for c in columns])
            for name in ("day", "second", "attosecond", "decimals")
        ),
    )


# ---------------------------------------------------------------------------------------------
# Parsing


def _parse_fixed(texts: Sequence[str]):
    """Fast path: every string ``YYYY-MM-DDThh:mm:ss[.f]`` of one length (what writers emit);
    None when they are not, and the general parser decides."""
    n = len(texts)
    if n == 0:
        return None
    width = len(texts[0])
    if width < 19 or width == 20 or width > 19 + 1 + MAX_DECIMALS:
        return None
    try:
        raw = np.array(texts, dtype=f"S{width + 1}")  # one byte more: a longer string shows
    except UnicodeEncodeError:
        return None
    codes = raw.view(np.uint8).reshape(n, width + 1)
    if np.any(codes[:, width] != 0):
        return None
    codes = codes[:, :width]
    if np.any(codes == 0):  # a shorter string
        return None
    for position, char in _SEPARATORS.items():
        if np.any(codes[:, position] != char):
            return None
    digit_columns = _DIGITS_19 + list(range(20, width))
    if width > 19 and np.any(codes[:, 19] != ord(".")):
        return None
    digits = codes[:, digit_columns].astype(np.int64) - ord("0")
    if np.any((digits < 0) | (digits > 9)):
        return None

    def number(first: int, count: int) -> np.ndarray:
        value = np.zeros(n, dtype=np.int64)
        for k in range(first, first + count):
            value = value * 10 + digits[:, k]
        return value

    decimals = width - 20 if width > 19 else 0
    zeros = np.zeros(n, dtype=np.int64)
    return (
        number(0, 4),
        number(4, 2),
        number(6, 2),
        zeros,
        number(8, 2),
        number(10, 2),
        number(12, 2),
        number(14, decimals) if decimals else zeros,
        np.full(n, decimals, dtype=np.int64),
    )


def _parse_general(texts: Sequence[str]):
    """Any mix of the two CCSDS forms, string by string."""
    rows = []
    for index, text in enumerate(texts):
        match = _EPOCH.fullmatch(text)
        if match is None:
            raise EpochSyntaxError(
                index, text, "expected YYYY-MM-DDThh:mm:ss[.fff] or YYYY-DDDThh:mm:ss[.fff]"
            )
        fraction = match["fraction"] or ""
        if len(fraction) > MAX_DECIMALS:
            raise EpochSyntaxError(
                index, text, f"at most {MAX_DECIMALS} fractional digits of a second"
            )
        rows.append(
            (
                int(match["year"]),
                int(match["month"] or 0),
                int(match["day"] or 0),
                int(match["doy"] or 0),
                int(match["hour"]),
                int(match["minute"]),
                int(match["second"]),
                int(fraction or 0),
                len(fraction),
            )
        )
    columns = np.array(rows, dtype=np.int64).reshape(-1, 9)
    return tuple(columns[:, k] for k in range(9))


def _validate(texts, time_system, year, month, dom, doy, hour, minute, second, decimals) -> None:
    """Raise EpochSyntaxError for the first field out of its range."""
    leap_year = ((year % 4 == 0) & (year % 100 != 0)) | (year % 400 == 0)
    month_length = np.array([0, 31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31])[
        np.clip(month, 0, 12)
    ] + (leap_year & (month == 2))
    is_doy = doy > 0
    leap_second = (second == 60) & (hour == 23) & (minute == 59) & (time_system == "UTC")
    checks = (
        (year < 1, "year before 0001"),
        (~is_doy & ((month < 1) | (month > 12)), "month outside 01..12"),
        (~is_doy & ((dom < 1) | (dom > month_length)), "no such day in that month"),
        (is_doy & (doy > 365 + leap_year), "day of year outside 001..365 (366)"),
        (hour > 23, "hour outside 00..23"),
        (minute > 59, "minute outside 00..59"),
        ((second > 59) & ~leap_second, "second outside 00..59 (60 only at 23:59 in UTC)"),
        (decimals > MAX_DECIMALS, f"more than {MAX_DECIMALS} fractional digits"),
    )
    for bad, reason in checks:
        where = np.flatnonzero(bad)
        if where.size:
            index = int(where[0])
            raise EpochSyntaxError(index, texts[index], reason)


def _compose(y, m, d, h, mi, s, f, decimals) -> str:
    text = f"{y:04d}-{m:02d}-{d:02d}T{h:02d}:{mi:02d}:{s:02d}"
    return f"{text}.{f:0{decimals}d}" if decimals else text


def _days_from_civil(year, month, day):
    """Days since 1970-01-01 of proleptic Gregorian dates (H. Hinnant, "chrono-Compatible
    Low-Level Date Algorithms", days_from_civil), vectorised."""
    y = year - (month <= 2)
    era = np.floor_divide(y, 400)
    yoe = y - era * 400
    mp = (month + 9) % 12
    doy = (153 * mp + 2) // 5 + day - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    return era * 146097 + doe - 719468


def _civil_from_days(days):
    """Inverse of :func:`_days_from_civil` (Hinnant's civil_from_days): (year, month, day)."""
    z = np.asarray(days, dtype=np.int64) + 719468
    era = np.floor_divide(z, 146097)
    doe = z - era * 146097
    yoe = (doe - doe // 1460 + doe // 36524 - doe // 146096) // 365
    doy = doe - (365 * yoe + yoe // 4 - yoe // 100)
    mp = (5 * doy + 2) // 153
    day = doy - (153 * mp + 2) // 5 + 1
    month = np.where(mp < 10, mp + 3, mp - 9)
    year = yoe + era * 400 + (month <= 2)
    return year, month, day


__all__ = [
    "MAX_DECIMALS",
    "SUPPORTED_TIME_SYSTEMS",
    "EpochSyntaxError",
    "Epochs",
    "check_time_system",
    "concatenate",
]
