"""JPL ephemeris tables for the numba force model: load, cut to an arc, evaluate (Clenshaw).

An ephemeris is DE405 or DE421 from the Python packages ``de405`` / ``de421`` (Chebyshev
coefficient arrays, read through ``jplephem.ephem``) or any SPK kernel (``.bsp``, read through
``jplephem.spk``; segment types 2 and 3).  :func:`pack_tables` cuts the granules that cover an
arc into one flat float64 array, handed to the numba kernels once; :func:`body_positions`
evaluates the geocentric Moon and Sun from it (Clenshaw) and :func:`body_states` adds their
velocities.

Time is kept split (docs/design/ephemeris.md): the kernels see seconds past the scenario
epoch, and each table stores where its first granule starts, in seconds relative to that
epoch, computed from the two-part TDB Julian date of the epoch and the exact start of the
granule (seconds past J2000 TDB).  The Chebyshev argument of ``t_s`` is then
``2 (t_s - start - k h) / h - 1`` for granule ``k`` of length ``h``: no Julian date in one
float64 (which resolves only ~40 us) ever reaches a kernel.

Legend: ``T0`` is J2000.0 TDB (JD 2451545.0); NAIF ids 0 solar-system barycentre (SSB),
3 Earth-Moon barycentre (EMB), 10 Sun, 301 Moon, 399 Earth.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from liaison_cli.errors import EphemerisError

#: J2000.0 TDB as a Julian date.
T0_JD = 2451545.0
SECONDS_PER_DAY = 86400.0

SSB, EMB, SUN, MOON, EARTH = 0, 3, 10, 301, 399

#: The ephemerides that ship as Python packages (module name -> label).
PACKAGED = {"de405": "DE405", "de421": "DE421"}

#: Most Chebyshev tables one packed array holds (a geocentric Moon and Sun need 3 for the
#: packaged ephemerides, 4 for a DE SPK kernel).
MAX_TABLES = 6

# Layout of a packed table array (offsets from its ``base`` in the kernel parameters):
_N_TABLES = 0
_MOON_W = 1  # MAX_TABLES weights: geocentric Moon = sum_k w_k table_k
_SUN_W = _MOON_W + MAX_TABLES  # the same for the geocentric Sun
_RECORDS = _SUN_W + MAX_TABLES  # per table: start_s, interval_s, n_granules, n_coef, data
_RECORD_SIZE = 5
_DATA = _RECORDS + _RECORD_SIZE * MAX_TABLES
#: Length of a packed array's header; its coefficients follow.
HEADER_SIZE = _DATA


@dataclass(frozen=True, slots=True, eq=False)
class ChebyshevSegment:
    """Chebyshev coefficients of the position of ``target`` relative to ``center``.

    Attributes
    ----------
    center, target : int
        NAIF ids.
    start_s : float
        Start of granule 0, seconds past J2000 TDB (exact: DE granules start on half days).
    interval_s : float
        Granule length, s.
    coefficients_km : np.ndarray
        ``(n_granules, 3, n_coef)`` km, lowest degree first (may be a memory map).
    coverage_s : tuple[float, float]
        The dates the segment is valid for, seconds past J2000 TDB.
    """

    center: int
    target: int
    start_s: float
    interval_s: float
    coefficients_km: np.ndarray
    coverage_s: tuple[float, float]


@dataclass(frozen=True, slots=True, eq=False)
class Ephemeris:
    """A loaded ephemeris: its segments and the GMs of the Earth, Moon and Sun.

    Attributes
    ----------
    name : str
        ``DE405``, ``DE421`` or the SPK file name.
    segments : tuple[ChebyshevSegment, ...]
        Every segment (several may serve one pair at different dates).
    earth_moon_mass_ratio : float | None
        EMRAT, when the Earth is derived from the EMB and the geocentric Moon (the packaged
        ephemerides carry no Earth segment).
    gm_earth_m3_s2, gm_moon_m3_s2, gm_sun_m3_s2 : float
        From the ephemeris constants (GMB, EMRAT, GMS, AU), or DE440's for an SPK kernel.
    gm_source : str
        Where the GMs come from, for result files and docs.
    """

    name: str
    segments: tuple[ChebyshevSegment, ...]
    earth_moon_mass_ratio: float | None
    gm_earth_m3_s2: float
    gm_moon_m3_s2: float
    gm_sun_m3_s2: float
    gm_source: str

    @property
    def coverage_s(self) -> tuple[float, float]:
        """Dates every segment covers, seconds past J2000 TDB."""
        return (
            max(s.coverage_s[0] for s in self.segments),
            min(s.coverage_s[1] for s in self.segments),
        )


# ---------------------------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------------------------


def load_ephemeris(source: str | os.PathLike) -> Ephemeris:
    """Load ``de405`` / ``de421`` (Python packages) or an SPK kernel at a path.

    Raises
    ------
    EphemerisError
        An unknown name, a missing file, a file that is not an SPK kernel, or a kernel without
        the Earth, Moon and Sun.
    """
    text = os.fspath(source)
    if text.lower() in PACKAGED:
        return _load_package(text.lower())
    path = Path(text)
    if path.suffix.lower() != ".bsp" and not path.exists():
        raise EphemerisError(
            f"unknown ephemeris {text!r}: expected one of {', '.join(sorted(PACKAGED))} or the "
            "path of an SPK kernel (.bsp)"
        )
    return _load_spk(path)


def _load_package(module_name: str) -> Ephemeris:
    from jplephem.ephem import Ephemeris as PackagedEphemeris

    if module_name == "de405":
        import de405 as module
    else:
        import de421 as module
    eph = PackagedEphemeris(module)
    days = eph.jomega - eph.jalpha
    coverage = ((eph.jalpha - T0_JD) * SECONDS_PER_DAY, (eph.jomega - T0_JD) * SECONDS_PER_DAY)

    def segment(table: str, center: int, target: int) -> ChebyshevSegment:
        # mmap: the Moon table of DE405 is 17 MB and an arc needs a few granules of it
        coefficients = np.load(eph.path(f"jpl-{table}.npy"), mmap_mode="r")
        return ChebyshevSegment(
            center=center,
            target=target,
            start_s=coverage[0],
            interval_s=days / coefficients.shape[0] * SECONDS_PER_DAY,
            coefficients_km=coefficients,
            coverage_s=coverage,
        )

    emrat = float(eph.EMRAT)
    # GMs in AU^3/day^2 in the header; AU in km (the ephemeris' own AU).
    to_si = (float(eph.AU) * 1e3) ** 3 / SECONDS_PER_DAY**2
    gmb = float(eph.GMB) * to_si
    return Ephemeris(
        name=PACKAGED[module_name],
        segments=(
            segment("earthmoon", SSB, EMB),
            segment("moon", EARTH, MOON),
            segment("sun", SSB, SUN),
        ),
        earth_moon_mass_ratio=emrat,
        gm_earth_m3_s2=gmb * emrat / (1.0 + emrat),
        gm_moon_m3_s2=gmb / (1.0 + emrat),
        gm_sun_m3_s2=float(eph.GMS) * to_si,
        gm_source=f"{PACKAGED[module_name]} header constants GMB, EMRAT, GMS, AU",
    )


def _load_spk(path: Path) -> Ephemeris:
    from jplephem.spk import SPK

    from liaison_cli import constants

    if not path.is_file():
        raise EphemerisError(f"SPK kernel {str(path)!r} does not exist (or is not a file)")
    try:
        kernel = SPK.open(str(path))
    except Exception as exc:  # jplephem raises ValueError, struct.error, OSError...
        raise EphemerisError(
            f"{str(path)!r} is not an SPK kernel (a NAIF DAF/SPK file): {exc}"
        ) from exc
    segments = []
    try:
        for seg in kernel.segments:
            if seg.data_type not in (2, 3) or (seg.center, seg.target) not in _WANTED_PAIRS:
                continue
            # The type 2/3 directory (NAIF SPK Required Reading): INIT (s past J2000), INTLEN (s),
            # RSIZE, N; INIT exactly as stored (load_array's Julian date would round it).
            init, intlen, _rsize, _n = seg.daf.read_array(seg.end_i - 3, seg.end_i)
            _jd, _days, coefficients = seg.load_array()  # (components, n, n_coef) km
            segments.append(
                ChebyshevSegment(
                    center=int(seg.center),
                    target=int(seg.target),
                    start_s=float(init),
                    interval_s=float(intlen),
                    coefficients_km=np.ascontiguousarray(
                        np.transpose(coefficients[:3], (1, 0, 2)), dtype=np.float64
                    ),
                    coverage_s=(float(seg.start_second), float(seg.end_second)),
                )
            )
    finally:
        kernel.close()
    ephemeris = Ephemeris(
        name=path.name,
        segments=tuple(segments),
        earth_moon_mass_ratio=None,
        gm_earth_m3_s2=constants.GM_EARTH_DE440_M3_S2,
        gm_moon_m3_s2=constants.GM_MOON_DE440_M3_S2,
        gm_sun_m3_s2=constants.GM_SUN_DE440_M3_S2,
        gm_source="DE440 (Park et al. 2021, Table 8): an SPK kernel carries no constants",
    )
    for body in (MOON, SUN):  # fail now, not at the first propagation
        if not segments or not _geocentric_weights(ephemeris, body, None):
            raise EphemerisError(
                f"SPK kernel {str(path)!r} cannot give the geocentric "
                f"{_BODY_NAMES[body]}: it needs type 2 or 3 segments linking the Earth (399), "
                "Moon (301) and Sun (10), e.g. 3->301, 3->399, 0->3, 0->10 as in JPL's DE files"
            )
    return ephemeris


_WANTED_PAIRS = {(0, 3), (0, 10), (3, 301), (3, 399), (399, 301), (0, 399), (0, 301)}
_BODY_NAMES = {MOON: "Moon", SUN: "Sun", EARTH: "Earth"}


# ---------------------------------------------------------------------------------------------
# Which segments make a geocentric position
# ---------------------------------------------------------------------------------------------


def _covering(
    ephemeris: Ephemeris, center: int | None, target: int, span: tuple[float, float] | None
) -> ChebyshevSegment | None:
    """The last segment with this target (and center) covering ``span`` (any date if None)."""
    found = None
    for seg in ephemeris.segments:
        if seg.target != target or (center is not None and seg.center != center):
            continue
        if span is None or (seg.coverage_s[0] <= span[0] and span[1] <= seg.coverage_s[1]):
            found = seg
    return found


def _ssb_chain(ephemeris: Ephemeris, body: int, span) -> dict[int, float] | None:
    """``{segment index: weight}`` summing to the position of ``body`` relative to the SSB."""
    weights: dict[int, float] = {}
    if body == SSB:
        return weights
    seg = _covering(ephemeris, None, body, span)
    if seg is None:
        if body == EARTH and ephemeris.earth_moon_mass_ratio is not None:
            # Earth = EMB - Moon_geocentric / (1 + EMRAT)  (the packaged DE405 / DE421)
            emb = _ssb_chain(ephemeris, EMB, span)
            moon = _covering(ephemeris, EARTH, MOON, span)
            if emb is None or moon is None:
                return None
            weights.update(emb)
            key = ephemeris.segments.index(moon)
            weights[key] = weights.get(key, 0.0) - 1.0 / (1.0 + ephemeris.earth_moon_mass_ratio)
            return weights
        return None
    parent = _ssb_chain(ephemeris, seg.center, span)
    if parent is None:
        return None
    weights.update(parent)
    key = ephemeris.segments.index(seg)
    weights[key] = weights.get(key, 0.0) + 1.0
    return weights


def _geocentric_weights(ephemeris: Ephemeris, body: int, span) -> dict[int, float] | None:
    """``{segment index: weight}`` summing to the geocentric position of ``body``."""
    direct = _covering(ephemeris, EARTH, body, span)
    if direct is not None:
        return {ephemeris.segments.index(direct): 1.0}
    chain, earth = _ssb_chain(ephemeris, body, span), _ssb_chain(ephemeris, EARTH, span)
    if chain is None or earth is None:
        return None
    weights = dict(chain)
    for key, w in earth.items():
        weights[key] = weights.get(key, 0.0) - w
    return {k: w for k, w in weights.items() if w != 0.0}


# ---------------------------------------------------------------------------------------------
# Packing: the granules covering an arc into one flat array
# ---------------------------------------------------------------------------------------------


def epoch_seconds_past_j2000(epoch_tdb_jd: tuple[float, float]) -> tuple[float, float]:
    """Split a two-part TDB Julian date into ``(whole_s, fraction_s)`` past J2000 TDB.

    ``whole_s`` is a whole number of half days (exact in float64), ``fraction_s`` the rest
    (|fraction_s| < 1 day plus whatever the second part held): their sum is the epoch with
    the precision the two parts carried, and differences with exact granule starts lose
    nothing.
    """
    jd1, jd2 = (float(x) for x in epoch_tdb_jd)
    if not (math.isfinite(jd1) and math.isfinite(jd2)):
        raise EphemerisError(f"epoch_tdb_jd must be two finite numbers, got {epoch_tdb_jd!r}")
    whole_jd = math.floor(jd1 - 0.5) + 0.5
    fraction_days = (jd1 - whole_jd) + jd2  # jd1 - whole_jd is exact
    return (whole_jd - T0_JD) * SECONDS_PER_DAY, fraction_days * SECONDS_PER_DAY


def _calendar(seconds_past_j2000: float) -> str:
    """``YYYY-MM-DD`` (TDB) of a date in seconds past J2000, for messages."""
    from jplephem.calendar import compute_calendar_date

    jd = T0_JD + seconds_past_j2000 / SECONDS_PER_DAY
    y, m, d = compute_calendar_date(math.floor(jd + 0.5))
    return f"{y:04d}-{m:02d}-{d:02d}"


def pack_tables(
    ephemeris: Ephemeris, epoch_tdb_jd: tuple[float, float], start_s: float, end_s: float
) -> np.ndarray:
    """Cut the granules covering ``[start_s, end_s]`` (s past the epoch) into one flat array.

    Parameters
    ----------
    ephemeris
        From :func:`load_ephemeris`.
    epoch_tdb_jd
        The scenario epoch, a two-part TDB Julian date ``(jd1, jd2)`` as ERFA gives it.
    start_s, end_s
        The arc, seconds past the epoch (``start_s <= end_s``; a backward arc is the same).

    Returns
    -------
    np.ndarray
        ``(HEADER_SIZE + n_coefficients,)`` float64, metres and seconds: the number of tables,
        the weights giving the geocentric Moon and Sun, per table the start of its first kept
        granule (s past the epoch), the granule length, granule and coefficient counts and
        the offset of its coefficients ``(n_granules, 3, n_coef)`` from the array's start.

    Raises
    ------
    EphemerisError
        When the arc is outside the ephemeris' coverage (the message names both).
    """
    lo, hi = sorted((float(start_s), float(end_s)))
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise EphemerisError(f"the arc must be finite, got [{start_s}, {end_s}] s")
    whole_s, fraction_s = epoch_seconds_past_j2000(epoch_tdb_jd)
    span = (whole_s + (fraction_s + lo), whole_s + (fraction_s + hi))  # for coverage only
    weights = {body: _geocentric_weights(ephemeris, body, span) for body in (MOON, SUN)}
    if weights[MOON] is None or weights[SUN] is None:
        c0, c1 = ephemeris.coverage_s
        raise EphemerisError(
            f"the arc {_calendar(span[0])} to {_calendar(span[1])} TDB is outside the coverage "
            f"of ephemeris {ephemeris.name}: {_calendar(c0)} to {_calendar(c1)} TDB "
            f"(JD {T0_JD + c0 / SECONDS_PER_DAY:.1f} to {T0_JD + c1 / SECONDS_PER_DAY:.1f})"
        )
    used = sorted(set(weights[MOON]) | set(weights[SUN]))
    if len(used) > MAX_TABLES:
        raise EphemerisError(
            f"ephemeris {ephemeris.name} needs {len(used)} segments for the geocentric Moon and "
            f"Sun; at most {MAX_TABLES} are supported"
        )
    header = np.zeros(HEADER_SIZE)
    header[_N_TABLES] = len(used)
    blocks = []
    offset = HEADER_SIZE
    for k, key in enumerate(used):
        seg = ephemeris.segments[key]
        h = seg.interval_s
        n_all = seg.coefficients_km.shape[0]
        # Start of the segment relative to the epoch, s: exact difference of exact numbers
        # first, then the epoch's fraction (docs/design/ephemeris.md, "time argument").
        rel0 = (seg.start_s - whole_s) - fraction_s
        # one granule of margin each side: a time on a granule boundary must not fall out
        k0 = max(0, min(n_all - 1, math.floor((lo - rel0) / h) - 1))
        k1 = max(k0, min(n_all - 1, math.floor((hi - rel0) / h) + 1))
        coefficients = np.ascontiguousarray(seg.coefficients_km[k0 : k1 + 1], dtype=np.float64)
        coefficients = coefficients * 1e3  # km -> m
        r = _RECORDS + _RECORD_SIZE * k
        header[r] = (seg.start_s + k0 * h - whole_s) - fraction_s
        header[r + 1] = h
        header[r + 2] = coefficients.shape[0]
        header[r + 3] = coefficients.shape[2]
        header[r + 4] = offset
        header[_MOON_W + k] = weights[MOON].get(key, 0.0)
        header[_SUN_W + k] = weights[SUN].get(key, 0.0)
        blocks.append(coefficients.ravel())
        offset += coefficients.size
    return np.concatenate([header, *blocks])


# ---------------------------------------------------------------------------------------------
# numba evaluation (Clenshaw)
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True, inline="always")
def _granule(params, base, k, t_s):
    """Granule index, Chebyshev argument in [-1, 1] and coefficient offset of table ``k`` at
    ``t_s`` (s past the epoch); index -1 outside the packed granules."""
    r = base + _RECORDS + _RECORD_SIZE * k
    start = params[r]
    h = params[r + 1]
    n_granules = int(params[r + 2])
    n_coef = int(params[r + 3])
    u = t_s - start
    g = math.floor(u / h)
    if g == n_granules and u <= n_granules * h:  # the very end of the last granule
        g = n_granules - 1
    if g < 0 or g >= n_granules:
        return -1, 0.0, 0, n_coef, h
    x = 2.0 * (u - g * h) / h - 1.0
    data = base + int(params[r + 4]) + g * 3 * n_coef
    return g, x, data, n_coef, h


@numba.njit(cache=True, inline="always")
def _clenshaw3(params, o, n_coef, x):
    """``sum_j c_j T_j(x)`` for each of the three components whose coefficients
    ``params[o : o + n_coef]``, then the next ``n_coef``, then the next, follow one another:
    Clenshaw's recurrence of the three side by side in one loop (three independent chains, so
    not bound by one chain's latency)."""
    x2 = 2.0 * x
    oy = o + n_coef
    oz = o + 2 * n_coef
    bx1 = bx2 = by1 = by2 = bz1 = bz2 = 0.0
    for j in range(n_coef - 1, 0, -1):
        bx0 = params[o + j] + x2 * bx1 - bx2
        by0 = params[oy + j] + x2 * by1 - by2
        bz0 = params[oz + j] + x2 * bz1 - bz2
        bx2, by2, bz2 = bx1, by1, bz1
        bx1, by1, bz1 = bx0, by0, bz0
    return (
        params[o] + x * bx1 - bx2,
        params[oy] + x * by1 - by2,
        params[oz] + x * bz1 - bz2,
    )


@numba.njit(cache=True)
def body_positions(params, base, t_s):
    """Geocentric Moon and Sun positions (m) at ``t_s`` (s past the epoch) from the table packed
    at ``params[base:]``: ``(xm, ym, zm, xs, ys, zs)``, NaN outside its granules.

    Clenshaw's recurrence ``b_j = c_j + 2 x b_{j+1} - b_{j+2}``, ``p = c_0 + x b_1 - b_2``.
    """
    xm = ym = zm = xs = ys = zs = 0.0
    for k in range(int(params[base + _N_TABLES])):
        g, x, data, n_coef, _h = _granule(params, base, k, t_s)
        if g < 0:
            nan = np.nan
            return nan, nan, nan, nan, nan, nan
        px, py, pz = _clenshaw3(params, data, n_coef, x)
        wm = params[base + _MOON_W + k]
        ws = params[base + _SUN_W + k]
        xm += wm * px
        ym += wm * py
        zm += wm * pz
        xs += ws * px
        ys += ws * py
        zs += ws * pz
    return xm, ym, zm, xs, ys, zs


@numba.njit(cache=True)
def body_states(params, base, t_s, out):
    """Fill ``out`` (12,) with the geocentric Moon state then the Sun state (m, m/s) at ``t_s``;
    NaN outside the packed granules.  The velocity differentiates Clenshaw's recurrence:
    ``b'_j = 2 b_{j+1} + 2 x b'_{j+1} - b'_{j+2}``, ``p' = b_1 + x b'_1 - b'_2``, times
    ``dx/dt = 2 / h``."""
    for i in range(12):
        out[i] = 0.0
    for k in range(int(params[base + _N_TABLES])):
        g, x, data, n_coef, h = _granule(params, base, k, t_s)
        if g < 0:
            for i in range(12):
                out[i] = np.nan
            return
        wm = params[base + _MOON_W + k]
        ws = params[base + _SUN_W + k]
        for c in range(3):
            o = data + c * n_coef
            b1 = b2 = d1 = d2 = 0.0
            for j in range(n_coef - 1, 0, -1):
                d0 = 2.0 * b1 + 2.0 * x * d1 - d2
                b0 = params[o + j] + 2.0 * x * b1 - b2
                d2 = d1
                d1 = d0
                b2 = b1
                b1 = b0
            p = params[o] + x * b1 - b2
            v = (b1 + x * d1 - d2) * 2.0 / h
            out[c] += wm * p
            out[3 + c] += wm * v
            out[6 + c] += ws * p
            out[9 + c] += ws * v


@numba.njit(cache=True)
def _body_states_many(params, base, t_s):
    out = np.empty((t_s.shape[0], 12))
    for i in range(t_s.shape[0]):
        body_states(params, base, t_s[i], out[i])
    return out


def geocentric_moon_sun(table: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """Return ``(n, 2, 6)`` geocentric states of the Moon and the Sun (m, m/s) at ``t_s`` (s past
    the epoch) from a packed table (:func:`pack_tables`); NaN outside it."""
    t = np.ascontiguousarray(np.atleast_1d(np.asarray(t_s, dtype=np.float64)).ravel())
    out = _body_states_many(np.ascontiguousarray(table, dtype=np.float64), 0, t)
    return np.stack([out[:, :6], out[:, 6:]], axis=1)
