"""Small valid messages and hypothesis strategies shared by the CCSDS tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from liaison_cli.ccsds import Epochs, Header, Oem, OemCovariance, OemSegment, Opm, Tdm, TdmSegment
from liaison_cli.ccsds.kvn import printed_half_unit

CREATED = Epochs.parse_one("2026-12-18T00:00:00", "UTC")
#: The paper's epoch (issue 12: 18 April 2024 21:00:00 UTC).
PAPER_EPOCH = "2024-04-18T21:00:00"


def header(**changes) -> Header:
    return Header(creation_date=CREATED, originator="LIAISON", **changes)


def sample_oem(time_system: str = "UTC", n: int = 4, *, covariance: bool = True) -> Oem:
    rng = np.random.default_rng(7)
    epochs = Epochs.parse_one(PAPER_EPOCH, time_system).offset_by(np.arange(n) * 60.0, decimals=3)
    states = rng.normal(size=(n, 6)) * [3.8e8, 3.8e8, 3.8e8, 1e3, 1e3, 1e3]
    cov = None
    if covariance:
        a = rng.normal(size=(2, 6, 6)) * [1e3, 1e3, 1e3, 1e-2, 1e-2, 1e-2]
        cov = OemCovariance(epochs=epochs[:2], matrices_si=a @ a.transpose(0, 2, 1))
    segment = OemSegment(
        object_name="LUMIO",
        object_id="LUMIO",
        center_name="EARTH",
        ref_frame="EME2000",
        epochs=epochs,
        states_si=states,
        interpolation="LAGRANGE",
        interpolation_degree=7,
        comments=("truth of run 0",),
        covariance=cov,
    )
    return Oem(header=header(comments=("made by the tests",)), segments=(segment,))


def sample_tdm(n: int = 5) -> Tdm:
    rng = np.random.default_rng(8)
    epochs = Epochs.parse_one(PAPER_EPOCH, "UTC").offset_by(np.arange(n) * 60.0, decimals=3)
    segment = TdmSegment(
        participants=("LUMIO", "LPF"),
        time_system="UTC",
        range_epochs=epochs,
        range_m=7e7 + rng.normal(size=n) * 1e3,
        range_sigma_m=1.0,
        range_rate_epochs=epochs,
        range_rate_m_s=rng.normal(size=n) * 100.0,
        range_rate_sigma_m_s=1e-3,
        comments=("link LUMIO-LPF",),
    )
    return Tdm(header=header(message_id="RUN-0"), segments=(segment,))


def sample_opm() -> Opm:
    rng = np.random.default_rng(9)
    a = rng.normal(size=(6, 6)) * [1e3, 1e3, 1e3, 1e-2, 1e-2, 1e-2]
    return Opm(
        header=header(),
        object_name="LPF",
        object_id="LPF",
        center_name="MOON",
        ref_frame="ICRF",
        epoch=Epochs.parse_one(PAPER_EPOCH + ".000", "TDB"),
        state_si=rng.normal(size=6) * [2e6, 2e6, 2e6, 1e3, 1e3, 1e3],
        covariance_si=a @ a.T,
        mass_kg=280.0,
        solar_rad_area_m2=3.0,
        solar_rad_coeff=1.8,
        drag_area_m2=3.0,
        drag_coeff=2.2,
        comments=("initial estimate of run 0",),
    )


def assert_within_printed(read_si, original_si, km_per_unit: float) -> None:
    """``read_si`` equals ``original_si`` to the digits written: half a unit in the last of
    16 significant digits of the value in the file's unit (``value / km_per_unit``), plus the
    two roundings of the unit conversions."""
    read_si = np.asarray(read_si, dtype=float)
    original_si = np.asarray(original_si, dtype=float)
    file_values = original_si / km_per_unit
    half = np.vectorize(printed_half_unit)(file_values) * km_per_unit
    bound = half + 4 * np.spacing(np.abs(original_si))
    assert np.all(np.abs(read_si - original_si) <= bound), np.max(
        np.abs(read_si - original_si) - bound
    )


# --- hypothesis ---------------------------------------------------------------------------

# Tiny magnitudes (< 1e-200) become 0: their km values would be subnormal, with fewer digits
# than 16, and no state or covariance of liaison is that small.
positions = st.floats(-2e9, 2e9, allow_nan=False, allow_subnormal=False).map(
    lambda v: 0.0 if abs(v) < 1e-200 else v
)
velocities = st.floats(-5e4, 5e4, allow_nan=False, allow_subnormal=False).map(
    lambda v: 0.0 if abs(v) < 1e-200 else v
)


@st.composite
def epoch_texts(draw, *, leap: bool = False) -> str:
    """A random valid CCSDS calendar epoch string, 1900..2100, 0..12 fractional digits."""
    year = draw(st.integers(1900, 2100))
    month = draw(st.integers(1, 12))
    leap_year = year % 4 == 0 and (year % 100 != 0 or year % 400 == 0)
    days = [31, 29 if leap_year else 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31][month - 1]
    day = draw(st.integers(1, days))
    hour, minute, second = (
        draw(st.integers(0, 23)),
        draw(st.integers(0, 59)),
        draw(st.integers(0, 59)),
    )
    decimals = draw(st.integers(0, 12))
    text = f"{year:04d}-{month:02d}-{day:02d}T{hour:02d}:{minute:02d}:{second:02d}"
    if decimals:
        text += "." + "".join(
            draw(st.lists(st.sampled_from("0123456789"), min_size=decimals, max_size=decimals))
        )
    return text


@st.composite
def increasing_offsets(draw, max_size: int = 6) -> np.ndarray:
    """Strictly increasing seconds, whole milliseconds apart (1 ms .. 1e6 s steps); epochs
    made from them with :func:`offset_epochs`."""
    steps = draw(st.lists(st.integers(1, 10**9), min_size=1, max_size=max_size))
    return np.cumsum(np.array(steps, dtype=np.int64)).astype(float) / 1000.0


#: One OEM state line's values, m and m/s.
state_rows = st.tuples(positions, positions, positions, velocities, velocities, velocities)


@st.composite
def sampled_series(draw, values, max_size: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """``(offsets, values)``: :func:`increasing_offsets` and one draw of ``values`` per offset,
    as a float array (``(n,)``, or ``(n, k)`` for tuples). Drawn together, not through
    ``st.data()``, so that a test can state an example of them with ``@example``."""
    offsets = draw(increasing_offsets(max_size))
    rows = draw(st.lists(values, min_size=offsets.size, max_size=offsets.size))
    return offsets, np.array(rows, dtype=float)


def offset_epochs(reference: str, time_system: str, offsets: np.ndarray) -> Epochs:
    """The epochs ``offsets`` (:func:`increasing_offsets`) after ``reference``, printed with
    three decimals or the reference's own digits if it has more (up to its 12).

    Printed with fewer digits than the reference, the epochs would be the sums rounded to the
    nearest millisecond (``Epochs.offset_by``'s contract), and sums one millisecond apart from
    a reference off the millisecond grid round alike (``...00.0005`` plus 0.001 and 0.002 s:
    both ``...00.002``), which no OEM or TDM may carry. With the reference on the grid the
    sums are the reference plus whole milliseconds, exact at 3 decimals; at up to 12 their
    float resolution (< 1e-9 s for offsets < 6e6 s) is far below the 1 ms steps."""
    ref = Epochs.parse_one(reference, time_system)
    return ref.offset_by(offsets, decimals=max(3, int(ref.decimals[0])))
