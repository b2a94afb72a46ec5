"""Orbit Ephemeris Messages (OEM 2.0, CCSDS 502.0-B-2/-3 section 5), KVN: write and read.

A segment per spacecraft arc: metadata (object, centre, frame, time system, span,
interpolation), state lines ``epoch x y z vx vy vz`` in km and km/s (16 significant digits, the
most KVN allows: 0.1 um at lunar distance), optionally accelerations and a covariance section
(lower triangle, km**2, km**2/s, km**2/s**2). Inside liaison everything is SI: states in m and
m/s, covariances in m**2, m**2/s, m**2/s**2. docs/design/ccsds.md, "OEM".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from liaison_cli.ccsds.epochs import Epochs
from liaison_cli.ccsds.kvn import (
    SUPPORTED_CENTERS,
    SUPPORTED_REF_FRAMES,
    Header,
    Line,
    Source,
    check_choice,
    check_comment,
    check_finite,
    check_text,
    check_time_system_value,
    format_number,
    inconsistencies_located,
    parse_numbers,
    read_header,
    read_message,
    write_header,
)

#: The version liaison writes, and those it reads (3.0: CCSDS 502.0-B-3, with MESSAGE_ID).
OEM_VERSION = "2.0"
READ_VERSIONS = ("1.0", "2.0", "3.0")
INTERPOLATIONS = ("HERMITE", "LAGRANGE", "LINEAR")
_KM = 1000.0
#: Metadata keywords in the order of ODM table 5-3; value: mandatory.
METADATA_KEYWORDS = {
    "OBJECT_NAME": True,
    "OBJECT_ID": True,
    "CENTER_NAME": True,
    "REF_FRAME": True,
    "REF_FRAME_EPOCH": False,
    "TIME_SYSTEM": True,
    "START_TIME": True,
    "USEABLE_START_TIME": False,
    "USEABLE_STOP_TIME": False,
    "STOP_TIME": True,
    "INTERPOLATION": False,
    "INTERPOLATION_DEGREE": False,
}
_EPOCH_KEYWORDS = ("START_TIME", "USEABLE_START_TIME", "USEABLE_STOP_TIME", "STOP_TIME")


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class OemCovariance:
    """The covariance section of a segment: one 6x6 matrix per epoch.

    Attributes
    ----------
    epochs : Epochs
        ``(m,)`` epochs of the matrices, in the segment's time system.
    matrices_si : np.ndarray
        ``(m, 6, 6)`` symmetric covariances of ``[r (m), v (m/s)]``: m**2, m**2/s, m**2/s**2.
    ref_frames : tuple of (str | None)
        COV_REF_FRAME of each matrix; None: the segment's REF_FRAME.
    comments : tuple of tuple of str
        COMMENT lines of each matrix.
    """

    epochs: Epochs
    matrices_si: np.ndarray
    ref_frames: tuple[str | None, ...] = ()
    comments: tuple[tuple[str, ...], ...] = ()

    def __post_init__(self) -> None:
        m = len(self.epochs)
        matrices = check_finite("OemCovariance.matrices_si", self.matrices_si, (6, 6))
        if matrices.shape[0] != m:
            raise ValueError(f"{m} covariance epochs but {matrices.shape[0]} matrices")
        object.__setattr__(self, "matrices_si", matrices)
        if not self.ref_frames:
            object.__setattr__(self, "ref_frames", (None,) * m)
        if not self.comments:
            object.__setattr__(self, "comments", ((),) * m)
        if len(self.ref_frames) != m or len(self.comments) != m:
            raise ValueError("OemCovariance needs one ref_frame and one comment tuple a matrix")


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class OemSegment:
    """One OEM segment: a spacecraft's states over an arc, SI inside.

    Attributes
    ----------
    object_name, object_id : str
        The spacecraft (OBJECT_ID: e.g. the international designator, or the name again).
    center_name : str
        Origin of the states: one of :data:`~liaison_cli.ccsds.kvn.SUPPORTED_CENTERS`.
    ref_frame : str
        Axes: one of :data:`~liaison_cli.ccsds.kvn.SUPPORTED_REF_FRAMES`.
    epochs : Epochs
        ``(n,)`` strictly increasing epochs; their time system is the segment's TIME_SYSTEM.
    states_si : np.ndarray
        ``(n, 6)`` ``[x, y, z (m), vx, vy, vz (m/s)]``.
    accelerations_si : np.ndarray | None
        ``(n, 3)`` m/s**2, optional.
    start_time, stop_time : Epochs | None
        The span the segment covers (default: the first and last epoch).
    useable_start_time, useable_stop_time : Epochs | None
        Optional useable span inside it.
    interpolation : str | None
        HERMITE, LAGRANGE or LINEAR; ``interpolation_degree`` must come with it.
    comments : tuple of str
        Metadata COMMENT lines.
    data_comments : tuple of str
        COMMENT lines at the start of the ephemeris data.
    covariance : OemCovariance | None
        Optional covariance section.
    state_lines : tuple of int
        The file's line number of each state line (empty for a segment made in code), so
        that a later check of the states can name the line.
    """

    object_name: str
    object_id: str
    center_name: str
    ref_frame: str
    epochs: Epochs
    states_si: np.ndarray
    accelerations_si: np.ndarray | None = None
    start_time: Epochs | None = None
    stop_time: Epochs | None = None
    useable_start_time: Epochs | None = None
    useable_stop_time: Epochs | None = None
    interpolation: str | None = None
    interpolation_degree: int | None = None
    comments: tuple[str, ...] = ()
    data_comments: tuple[str, ...] = ()
    covariance: OemCovariance | None = None
    state_lines: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        for keyword, value in (("OBJECT_NAME", self.object_name), ("OBJECT_ID", self.object_id)):
            check_text(keyword, value)
        if self.center_name not in SUPPORTED_CENTERS:
            raise ValueError(
                f"CENTER_NAME must be one of {SUPPORTED_CENTERS}, got {self.center_name!r}"
            )
        if self.ref_frame not in SUPPORTED_REF_FRAMES:
            raise ValueError(
                f"REF_FRAME must be one of {SUPPORTED_REF_FRAMES}, got {self.ref_frame!r}"
            )
        n = len(self.epochs)
        if n == 0:
            raise ValueError("an OEM segment needs at least one state")
        states = check_finite("OemSegment.states_si", self.states_si, (6,))
        if states.shape[0] != n:
            raise ValueError(f"{n} epochs but {states.shape[0]} states")
        object.__setattr__(self, "states_si", states)
        if self.accelerations_si is not None:
            acc = check_finite("OemSegment.accelerations_si", self.accelerations_si, (3,))
            if acc.shape[0] != n:
                raise ValueError(f"{n} epochs but {acc.shape[0]} accelerations")
            object.__setattr__(self, "accelerations_si", acc)
        bad = self.epochs.first_not_increasing()
        if bad is not None:
            raise ValueError(f"OEM epochs must increase strictly; epoch {bad} does not")
        if self.start_time is None:
            object.__setattr__(self, "start_time", self.epochs[0])
        if self.stop_time is None:
            object.__setattr__(self, "stop_time", self.epochs[-1])
        for name in ("start_time", "stop_time", "useable_start_time", "useable_stop_time"):
            value = getattr(self, name)
            if value is not None and (
                len(value) != 1 or value.time_system != self.epochs.time_system
            ):
                raise ValueError(f"{name} must be one epoch in {self.epochs.time_system}")
        if (self.interpolation is None) != (self.interpolation_degree is None):
            raise ValueError("interpolation and interpolation_degree go together")
        if self.interpolation is not None and self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {INTERPOLATIONS}")
        for comment in (*self.comments, *self.data_comments):
            check_comment(comment)
        if self.covariance is not None and (
            self.covariance.epochs.time_system != self.epochs.time_system
        ):
            raise ValueError("covariance epochs must be in the segment's time system")

    @property
    def time_system(self) -> str:
        return self.epochs.time_system


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Oem:
    """An Orbit Ephemeris Message: a header and one or more segments."""

    header: Header
    segments: tuple[OemSegment, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if not self.segments:
            raise ValueError("an OEM needs at least one segment")
        if self.header.message_id is not None:
            raise ValueError("OEM 2.0 has no MESSAGE_ID (a 3.0 keyword)")


# ---------------------------------------------------------------------------------------------
# Writing


def write_oem(oem: Oem) -> str:
    """Return the KVN text of ``oem`` (OEM 2.0). Writing it to a file is the caller's part."""
    out: list[str] = []
    write_header(out, "OEM", OEM_VERSION, oem.header)
    for segment in oem.segments:
        _write_segment(out, segment)
    return "\n".join(out) + "\n"


def _write_segment(out: list[str], segment: OemSegment) -> None:
    out.append("META_START")
    out.extend(_comment_lines(segment.comments))
    out.append(f"OBJECT_NAME = {segment.object_name}")
    out.append(f"OBJECT_ID = {segment.object_id}")
    out.append(f"CENTER_NAME = {segment.center_name}")
    out.append(f"REF_FRAME = {segment.ref_frame}")
    out.append(f"TIME_SYSTEM = {segment.time_system}")
    out.append(f"START_TIME = {segment.start_time.text()}")
    if segment.useable_start_time is not None:
        out.append(f"USEABLE_START_TIME = {segment.useable_start_time.text()}")
    if segment.useable_stop_time is not None:
        out.append(f"USEABLE_STOP_TIME = {segment.useable_stop_time.text()}")
    out.append(f"STOP_TIME = {segment.stop_time.text()}")
    if segment.interpolation is not None:
        out.append(f"INTERPOLATION = {segment.interpolation}")
        out.append(f"INTERPOLATION_DEGREE = {segment.interpolation_degree}")
    out.append("META_STOP")
    out.append("")
    out.extend(_comment_lines(segment.data_comments))
    values = segment.states_si / _KM
    if segment.accelerations_si is not None:
        values = np.concatenate([values, segment.accelerations_si / _KM], axis=1)
    for epoch, row in zip(segment.epochs.format(), values.tolist(), strict=True):
        out.append(f"{epoch} " + " ".join(format_number(v) for v in row))
    out.append("")
    if segment.covariance is not None:
        _write_covariance(out, segment.covariance)


def _write_covariance(out: list[str], covariance: OemCovariance) -> None:
    out.append("COVARIANCE_START")
    matrices = covariance.matrices_si / _KM**2
    for epoch, matrix, frame, comments in zip(
        covariance.epochs.format(),
        matrices,
        covariance.ref_frames,
        covariance.comments,
        strict=True,
    ):
        out.extend(_comment_lines(comments))
        out.append(f"EPOCH = {epoch}")
        if frame is not None:
            out.append(f"COV_REF_FRAME = {frame}")
        for i in range(6):
            out.append(" ".join(format_number(matrix[i, j]) for j in range(i + 1)))
    out.append("COVARIANCE_STOP")
    out.append("")


def _comment_lines(comments) -> list[str]:
    return [f"COMMENT {c}" if c else "COMMENT" for c in comments]


# ---------------------------------------------------------------------------------------------
# Reading


def read_oem(path) -> Oem:
    """Read an OEM KVN file; every problem is a CcsdsError naming the file, line and keyword."""
    text, source = read_message(path)
    return parse_oem(text, source=source)


def parse_oem(text: str, *, source: Source | None = None) -> Oem:
    """Parse OEM KVN text (``source`` names it in errors)."""
    with inconsistencies_located(source or Source(None)):
        return _parse_oem(text, source=source)


def _parse_oem(text: str, *, source: Source | None) -> Oem:
    source = source or Source(None)
    lines = source.lines(text)
    header, _version, index = read_header(
        source, lines, "OEM", READ_VERSIONS, message_id_versions=("3.0",)
    )
    segments = []
    while index < len(lines):
        segment, index = _read_segment(source, lines, index)
        segments.append(segment)
    if not segments:
        raise source.error(
            lines[-1].number, "META_START", "at least one segment after the header", "none"
        )
    header = Header(
        creation_date=header.creation_date,
        originator=header.originator,
        comments=header.comments,
    )  # MESSAGE_ID of a 3.0 file is not carried into the 2.0 model
    return Oem(header=header, segments=tuple(segments))


def _read_segment(source: Source, lines: list[Line], index: int) -> tuple[OemSegment, int]:
    start = lines[index]
    if start.text != "META_START":
        raise source.error(
            start.number, "META_START", "a segment starting with META_START", repr(start.text[:80])
        )
    index += 1
    comments: list[str] = []
    found: dict[str, Line] = {}
    while True:
        if index >= len(lines):
            raise source.error(
                start.number, "META_STOP", "META_STOP closing this META_START", "end of file"
            )
        line = lines[index]
        index += 1
        if line.text == "META_STOP":
            break
        if line.keyword == "COMMENT":
            if found:
                raise source.error(
                    line.number,
                    "COMMENT",
                    "metadata comments before the first keyword",
                    "a late COMMENT",
                )
            comments.append(line.value)
        elif line.keyword in METADATA_KEYWORDS:
            if line.keyword in found:
                raise source.error(
                    line.number, line.keyword, "each metadata keyword once", "a repeat"
                )
            found[line.keyword] = line
        elif line.keyword:
            raise source.unknown(line.number, line.keyword, METADATA_KEYWORDS, "OEM metadata")
        else:
            raise source.error(
                line.number, "META_STOP", "a metadata line or META_STOP", repr(line.text[:80])
            )
    stop_line = lines[index - 1].number
    for keyword, mandatory in METADATA_KEYWORDS.items():
        if mandatory and keyword not in found:
            raise source.error(stop_line, keyword, "the mandatory OEM metadata keyword", "missing")
    if "REF_FRAME_EPOCH" in found:
        line = found["REF_FRAME_EPOCH"]
        raise source.error(
            line.number,
            "REF_FRAME_EPOCH",
            "no frame epoch (liaison's frames have none)",
            line.value,
        )
    time_system = check_time_system_value(source, found["TIME_SYSTEM"])
    ref_frame = check_choice(source, found["REF_FRAME"], SUPPORTED_REF_FRAMES, "a reference frame")
    center = check_choice(source, found["CENTER_NAME"], SUPPORTED_CENTERS, "a centre")
    times = {
        key: source.epochs([found[key].number], key, [found[key].value], time_system)
        for key in _EPOCH_KEYWORDS
        if key in found
    }
    interpolation, degree = _read_interpolation(source, found, stop_line)

    data_comments: list[str] = []
    epoch_texts: list[str] = []
    rows: list[list[str]] = []
    numbers: list[int] = []
    while index < len(lines) and lines[index].text not in ("META_START", "COVARIANCE_START"):
        line = lines[index]
        index += 1
        if line.keyword == "COMMENT":
            if rows:
                raise source.error(
                    line.number,
                    "COMMENT",
                    "comments only at the start of the ephemeris data",
                    "a COMMENT between state lines",
                )
            data_comments.append(line.value)
            continue
        if line.keyword:
            raise source.error(
                line.number,
                line.keyword,
                "a state line 'epoch x y z vx vy vz' (km, km/s)",
                repr(line.text[:80]),
            )
        tokens = line.text.split()
        if len(tokens) not in (7, 10) or (rows and len(tokens) != len(rows[0]) + 1):
            raise source.error(
                line.number,
                "<state line>",
                "an epoch and 6 numbers (x y z km, vx vy vz km/s), or 9 with accelerations "
                "(km/s**2)",
                f"{len(tokens)} fields: {line.text[:80]!r}",
            )
        epoch_texts.append(tokens[0])
        rows.append(tokens[1:])
        numbers.append(line.number)
    if not rows:
        where = lines[index].number if index < len(lines) else lines[-1].number
        raise source.error(where, "<state line>", "at least one state line after META_STOP", "none")
    epochs = source.epochs(numbers, "<state line epoch>", epoch_texts, time_system)
    values = _numbers(source, numbers, rows, "<state line>", "km, km/s")
    bad = epochs.first_not_increasing()
    if bad is not None:
        raise source.error(
            numbers[bad],
            "<state line epoch>",
            "epochs increasing strictly down the segment",
            f"{epoch_texts[bad]} after {epoch_texts[bad - 1]}",
        )
    _check_span(source, found, times, epochs, numbers, epoch_texts)
    covariance = None
    if index < len(lines) and lines[index].text == "COVARIANCE_START":
        covariance, index = _read_covariance(source, lines, index, time_system)
    segment = OemSegment(
        object_name=found["OBJECT_NAME"].value,
        object_id=found["OBJECT_ID"].value,
        center_name=center,
        ref_frame=ref_frame,
        epochs=epochs,
        states_si=values[:, :6] * _KM,
        accelerations_si=values[:, 6:] * _KM if values.shape[1] == 9 else None,
        start_time=times["START_TIME"],
        stop_time=times["STOP_TIME"],
        useable_start_time=times.get("USEABLE_START_TIME"),
        useable_stop_time=times.get("USEABLE_STOP_TIME"),
        interpolation=interpolation,
        interpolation_degree=degree,
        comments=tuple(comments),
        data_comments=tuple(data_comments),
        covariance=covariance,
        state_lines=tuple(numbers),
    )
    return segment, index


def _read_interpolation(source: Source, found: dict[str, Line], stop_line: int):
    interpolation = degree = None
    if "INTERPOLATION" in found:
        interpolation = check_choice(
            source, found["INTERPOLATION"], INTERPOLATIONS, "an interpolation"
        )
        if "INTERPOLATION_DEGREE" not in found:
            raise source.error(
                stop_line, "INTERPOLATION_DEGREE", "a degree with INTERPOLATION", "missing"
            )
    if "INTERPOLATION_DEGREE" in found:
        line = found["INTERPOLATION_DEGREE"]
        degree = source.integer(line.number, line.keyword, line.value)
        if interpolation is None:
            raise source.error(
                line.number, line.keyword, "INTERPOLATION with a degree", "no INTERPOLATION"
            )
        if degree < 1:
            raise source.error(line.number, line.keyword, "a positive degree", line.value)
    return interpolation, degree


def _check_span(source, found, times, epochs, numbers, epoch_texts) -> None:
    """The states lie within START_TIME..STOP_TIME, the useable span within that."""
    start, stop = times["START_TIME"], times["STOP_TIME"]
    if start.compare(stop)[0] > 0:
        raise source.error(
            found["STOP_TIME"].number,
            "STOP_TIME",
            "a STOP_TIME not before START_TIME",
            found["STOP_TIME"].value,
        )
    before = np.flatnonzero(epochs.compare(start) < 0)
    after = np.flatnonzero(epochs.compare(stop) > 0)
    for where, keyword, word in ((before, "START_TIME", "before"), (after, "STOP_TIME", "after")):
        if where.size:
            i = int(where[0])
            raise source.error(
                numbers[i],
                "<state line epoch>",
                "states within START_TIME..STOP_TIME",
                f"{epoch_texts[i]}, {word} {keyword} {found[keyword].value}",
            )
    for key in ("USEABLE_START_TIME", "USEABLE_STOP_TIME"):
        if key in times and (times[key].compare(start)[0] < 0 or times[key].compare(stop)[0] > 0):
            raise source.error(
                found[key].number,
                key,
                "a useable time within START_TIME..STOP_TIME",
                found[key].value,
            )


def _numbers(source: Source, numbers, rows, keyword: str, unit: str) -> np.ndarray:
    """Rows of number tokens as a float64 array, a malformed token reported at its line."""
    tokens = [token for row in rows for token in row]
    values, bad = parse_numbers(tokens)
    if bad is not None:
        width = len(rows[0])
        raise source.error(numbers[bad // width], keyword, f"a number ({unit})", repr(tokens[bad]))
    return values.reshape(len(rows), -1)


def _read_covariance(source: Source, lines, index: int, time_system: str):
    start = lines[index]
    index += 1
    epochs_lines: list[Line] = []
    frames: list[str | None] = []
    comments: list[tuple[str, ...]] = []
    matrices: list[np.ndarray] = []
    pending: list[str] = []
    while True:
        if index >= len(lines):
            raise source.error(
                start.number,
                "COVARIANCE_STOP",
                "COVARIANCE_STOP closing the section",
                "end of file",
            )
        line = lines[index]
        if line.text == "COVARIANCE_STOP":
            if pending:
                raise source.error(
                    line.number,
                    "COMMENT",
                    "comments before a covariance matrix's EPOCH",
                    "COMMENT lines just before COVARIANCE_STOP",
                )
            index += 1
            break
        if line.keyword == "COMMENT":
            pending.append(line.value)
            index += 1
            continue
        if line.keyword != "EPOCH":
            raise source.error(
                line.number,
                "EPOCH",
                "'EPOCH = ...' opening a covariance matrix",
                repr(line.text[:80]),
            )
        epochs_lines.append(line)
        comments.append(tuple(pending))
        pending = []
        index += 1
        frame = None
        if index < len(lines) and lines[index].keyword == "COV_REF_FRAME":
            frame = check_choice(source, lines[index], SUPPORTED_REF_FRAMES, "a reference frame")
            index += 1
        frames.append(frame)
        matrix = np.zeros((6, 6))
        for i in range(6):
            row = lines[index] if index < len(lines) else None
            if row is None or row.keyword or len(row.text.split()) != i + 1:
                raise source.error(
                    row.number if row else line.number,
                    "<covariance row>",
                    f"row {i + 1} of the lower triangle: {i + 1} numbers "
                    "(km**2, km**2/s, km**2/s**2)",
                    repr(row.text[:80]) if row else "end of file",
                )
            values = [
                source.number(row.number, "<covariance row>", t, "km**2, km**2/s, km**2/s**2")
                for t in row.text.split()
            ]
            matrix[i, : i + 1] = values
            matrix[: i + 1, i] = values
            index += 1
        matrices.append(matrix * _KM**2)
    if not matrices:
        raise source.error(start.number, "EPOCH", "at least one covariance matrix", "none")
    epochs = source.epochs(
        [l.number for l in epochs_lines], "EPOCH", [l.value for l in epochs_lines], time_system
    )
    covariance = OemCovariance(
        epochs=epochs,
        matrices_si=np.array(matrices),
        ref_frames=tuple(frames),
        comments=tuple(comments),
    )
    return covariance, index


__all__ = [
    "OEM_VERSION",
    "Oem",
    "OemCovariance",
    "OemSegment",
    "parse_oem",
    "read_oem",
    "write_oem",
]
