"""The ``links:`` section -> LinkSettings: crosslink ends, budget legs, error models, schedule.

The schema, with every default and its source, is in scenarios/README.md.  The defaults of the
error-model blocks (``ranging.pn``, ``ranging.time_derived``, ``doppler``) are read off the
paper presets of measurements/radiometric.py, and the default receiver G/T of each leg off
measurements/link_budget.py, so that each value has one home.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from liaison_cli.frames import Primary
from liaison_cli.measurements import error_models, link_budget
from liaison_cli.measurements.link_model import (
    OBSERVABLES,
    NoiseDistance,
    NoiseSource,
    RangingMethod,
)
from liaison_cli.measurements.observables import Observable
from liaison_cli.measurements.radiometric import (
    LegCombination,
)
from liaison_cli.scenario.checks import (
    MAX_CLOCK_DRIFT,
    MAX_CLOCK_OFFSET_S,
    MAX_POSITION_M,
    MAX_VELOCITY_M_S,
    MIN_REFERENCE_DISTANCE_M,
    MISSING,
    NAME_TEXT,
    Reader,
    describe,
    join_path,
    listing,
    within,
)
from liaison_cli.scenario.model import (
    DopplerSettings,
    LegSettings,
    LinkSettings,
    PnRangingSettings,
    RangingSettings,
    TimeDerivedRangingSettings,
)

#: A check: what the issue says is expected, and the test a finite number must pass.
Check = tuple[str, Callable[[float], bool]]

#: Largest magnitude of a dB quantity: 10^(300/10) = 1e30 still fits float64 arithmetic
#: (1e300 overflowed it), and no link budget comes near.
MAX_DB = 300.0


def _db(what: str, unit: str) -> Check:
    return (f"a {what} within +-{MAX_DB:g} ({unit})", within(-MAX_DB, MAX_DB))


def _positive(x: float) -> bool:
    return x > 0.0


def _non_negative(x: float) -> bool:
    return x >= 0.0


_RATE = within(1e-6, 1e12)  # a 5e-324 rate overflowed c / (8 f) (the fuzz)
_TIME = within(1e-9, 1e6)
_FREQUENCY: Check = ("a frequency from 1 to 1e12 (Hz)", within(1.0, 1e12))
_DISTANCE: Check = (
    f"a reference distance from {MIN_REFERENCE_DISTANCE_M:g} to 1e13 m",
    within(MIN_REFERENCE_DISTANCE_M, 1e13),
)
_LOSS: Check = (f"a loss from 0 to {MAX_DB:g} (dB)", within(0.0, MAX_DB))
_FRACTION: Check = (
    f"a share of the leg's received power from -{MAX_DB:g} to 0 (dB)",
    within(-MAX_DB, 0.0),
)

_LINK_REQUIRED = ("initiator", "transponder")
_LINK_OPTIONAL = (
    "uplink",
    "downlink",
    "min_margin_db",
    "name",
    "ranging",
    "doppler",
    "measurements",
    "cadence_s",
    "light_time",
    "sigma",
    "bias",
    "clock",
    "tracking_windows_s",
    "occultation_bodies",
    "noise_from",
)
_LEG_CHECKS: dict[str, Check] = {
    "carrier_hz": _FREQUENCY,
    "tx_power_dbw": _db("power", "dBW"),
    "tx_losses_db": _LOSS,
    "tx_gain_dbi": _db("gain", "dBi"),
    "polarisation_loss_db": _LOSS,
    "data_rate_bps": ("a data rate from 1e-6 to 1e12 (bit/s)", _RATE),
    "required_eb_n0_db": _db("Eb/N0", "dB"),
    "rx_g_over_t_db_k": _db("G/T", "dB/K"),
    "other_losses_db": _LOSS,
}
_LEG_OPTIONAL = ("rx_g_over_t_db_k", "other_losses_db")
_LEG_DEFAULTS = {
    "uplink": {
        "rx_g_over_t_db_k": link_budget.PAPER_UPLINK_RX_G_OVER_T_DB_K,
        "other_losses_db": 0.0,
    },
    "downlink": {
        "rx_g_over_t_db_k": link_budget.PAPER_DOWNLINK_RX_G_OVER_T_DB_K,
        "other_losses_db": 0.0,
    },
}
_PN_CHECKS: dict[str, Check] = {
    "range_clock_hz": _FREQUENCY,
    "loop_bandwidth_hz": ("a loop bandwidth from 1e-6 to 1e12 (Hz)", _RATE),
    "uplink_ranging_to_noise_dbhz": _db("P_rc/N0", "dB-Hz"),
    "downlink_ranging_to_noise_dbhz": _db("P_rc/N0", "dB-Hz"),
    "reference_distance_m": _DISTANCE,
    "chip_rate_offset_hz": ("a chip-rate offset within +-1e9 (Hz)", within(-1e9, 1e9)),
    "bias_integration_time_s": ("an integration time from 1e-9 to 1e6 (s)", _TIME),
    "uplink_power_fraction_db": _FRACTION,
    "downlink_power_fraction_db": _FRACTION,
}
_TIME_DERIVED_CHECKS: dict[str, Check] = {
    "correlator_time_s": ("a correlator integration time from 1e-9 to 1e6 (s)", _TIME),
    "uplink_symbol_rate_sps": ("a symbol rate from 1e-6 to 1e12 (symbol/s)", _RATE),
    "downlink_symbol_rate_sps": ("a symbol rate from 1e-6 to 1e12 (symbol/s)", _RATE),
    "uplink_es_n0_db": _db("Es/N0", "dB"),
    "downlink_es_n0_db": _db("Es/N0", "dB"),
    "reference_distance_m": _DISTANCE,
    "uplink_power_fraction_db": _FRACTION,
    "downlink_power_fraction_db": _FRACTION,
}
_DOPPLER_CHECKS: dict[str, Check] = {
    "count_time_s": ("a Doppler count time from 1e-9 to 1e6 (s)", _TIME),
    "uplink_carrier_to_noise_dbhz": _db("P_C/N0", "dB-Hz"),
    "uplink_loop_bandwidth_hz": ("a loop bandwidth from 1e-6 to 1e12 (Hz)", _RATE),
    "downlink_loop_snr_db": _db("loop SNR", "dB"),
    "reference_distance_m": _DISTANCE,
    "turnaround_ratio": ("a turnaround ratio from 1e-3 to 1e3 (dimensionless)", within(1e-3, 1e3)),
    "uplink_power_fraction_db": _FRACTION,
    "downlink_power_fraction_db": _FRACTION,
    "downlink_loop_bandwidth_hz": ("a loop bandwidth from 1e-6 to 1e12 (Hz)", _RATE),
}
_COMBINATIONS = tuple(rule.value for rule in LegCombination)
_BODIES = tuple(body.value for body in Primary)
#: Defaults of each error-model block: the paper presets (measurements/radiometric.py).
_BLOCK_DEFAULTS = {
    "pn": error_models.PAPER_PN_RANGING,
    "time_derived": error_models.PAPER_TIME_DERIVED_RANGING,
    "doppler": error_models.PAPER_DOPPLER,
}
_BLOCK_CHECKS = {"pn": _PN_CHECKS, "time_derived": _TIME_DERIVED_CHECKS, "doppler": _DOPPLER_CHECKS}

#: Default cadence, s: the paper states none (scenarios/README.md).
DEFAULT_CADENCE_S = 60.0
#: Default link-closure threshold, dB: a leg closes while its margin over the required Eb/N0
#: is >= 0 dB (scenarios/README.md).
DEFAULT_MIN_MARGIN_DB = 0.0


def read_links(
    r: Reader, value: Any, *, spacecraft_names: tuple[str, ...] | None, duration_s: float | None
) -> tuple[LinkSettings, ...] | None:
    """Return the links of a ``links:`` section, or None after adding its issues to ``r``.

    Parameters
    ----------
    r : Reader
        The file's reader (lines, issues).
    value : Any
        The section as plain data.
    spacecraft_names : tuple of str, or None
        Names the ends may use; None when the spacecraft section is unreadable (the ends'
        names are then not checked against it).
    duration_s : float or None
        The scenario's duration, s, bounding the tracking windows (None: unknown).
    """
    if not isinstance(value, list):
        expected = "a list of links, each a mapping with 'initiator' and 'transponder'"
        r.add("links", expected, describe(value))
        return None
    n_issues = len(r.issues)
    links = [
        _read_link(r, item, join_path("links", i), spacecraft_names, duration_s)
        for i, item in enumerate(value)
    ]
    first_index: dict[str, int] = {}
    for i, link in enumerate(links):
        if link is None:
            continue
        if link.name in first_index:
            path = join_path("links", i)
            where = join_path(path, "name") if "name" in value[i] else path
            hint = f"links[{first_index[link.name]}] is already named {link.name!r}"
            r.add(where, "a link name no other link has", repr(link.name), hint)
        else:
            first_index[link.name] = i
    if len(r.issues) > n_issues or None in links:
        return None
    return tuple(links)


def _read_link(
    r: Reader,
    value: Any,
    path: str,
    spacecraft_names: tuple[str, ...] | None,
    duration_s: float | None,
) -> LinkSettings | None:
    n_issues = len(r.issues)
    m = r.mapping(value, path, _LINK_REQUIRED, _LINK_OPTIONAL)
    if m is None:
        return None
    initiator = _read_end(r, m, path, "initiator", spacecraft_names)
    transponder = _read_end(r, m, path, "transponder", spacecraft_names)
    if initiator is not None and initiator == transponder:
        expected = "a spacecraft other than the initiator (a crosslink joins two spacecraft)"
        r.add(join_path(path, "transponder"), expected, repr(transponder))
    name = r.text(m, path, "name", "a name of letters, digits, '_', '-' or '.'", NAME_TEXT)
    if "name" not in m and initiator and transponder:
        name = f"{initiator}-{transponder}"
    uplink, downlink = (
        _read_leg(r, m[leg], join_path(path, leg), leg) if leg in m else None
        for leg in ("uplink", "downlink")
    )
    measurements = _read_measurements(r, m, path)
    measures_range = measurements is not None and Observable.RANGE in measurements
    sigma = _read_sigma(r, m.get("sigma", MISSING), join_path(path, "sigma"), measurements)
    # A link whose every observable has a given sigma needs no budget: its legs, ranging and
    # doppler blocks are then optional (it always closes). Otherwise the sigmas are derived.
    all_given = (
        measurements is not None
        and sigma is not None
        and all(sigma[1 if o is Observable.RANGE else 2] is not None for o in measurements)
    )
    if not all_given:
        for leg in ("uplink", "downlink"):
            if leg not in m:
                hint = "or give every measured observable's sigma in 'sigma'"
                r.add(join_path(path, leg), "the leg's budget (a mapping)", "missing", hint)
    elif ("uplink" in m) != ("downlink" in m):
        given, absent = ("uplink", "downlink") if "uplink" in m else ("downlink", "uplink")
        hint = f"a budget needs both legs; drop {given} or add {absent}"
        r.add(join_path(path, absent), "the leg's budget (a mapping)", "missing", hint)
    if "ranging" not in m and measures_range and not all_given:
        expected = "a 'ranging' mapping with a 'method' ('pn' or 'time_derived')"
        hint = "the link measures range, with no given sigma"
        r.add(join_path(path, "ranging"), expected, "missing", hint)
    ranging = _read_ranging(r, m.get("ranging", MISSING), join_path(path, "ranging"))
    doppler = _read_block(r, m.get("doppler", MISSING), join_path(path, "doppler"), "doppler")
    cadence_s = DEFAULT_CADENCE_S
    if "cadence_s" in m:
        cadence_s = r.number(
            m, path, "cadence_s", "a cadence of at least 1e-3 s", lambda x: x >= 1e-3
        )
    light_time = r.boolean(m, path, "light_time") or False
    if light_time and measurements is not None and not measures_range:
        expected = "false: light time applies to range only"
        r.add(join_path(path, "light_time"), expected, "true", "this link measures no range")
    min_margin_db = DEFAULT_MIN_MARGIN_DB
    if "min_margin_db" in m:
        min_margin_db = None
        if m["min_margin_db"] is not None:  # null: measure whatever the margin
            expected = "a finite margin (dB), or null to measure whatever the margin"
            min_margin_db = r.number(m, path, "min_margin_db", expected)
            if min_margin_db is None:
                min_margin_db = MISSING
    noise_from = NoiseSource.REFERENCE
    if "noise_from" in m:
        choice = r.choice(m, path, "noise_from", tuple(source.value for source in NoiseSource))
        noise_from = None if choice is None else NoiseSource(choice)
        if noise_from is NoiseSource.BUDGET and not ("uplink" in m and "downlink" in m):
            expected = "reference for a link without a budget (its sigmas are given)"
            hint = "add the uplink and downlink budgets, or drop noise_from"
            r.add(join_path(path, "noise_from"), expected, "budget", hint)
    bias = _read_bias(r, m.get("bias", MISSING), join_path(path, "bias"), measurements)
    clock = _read_clock(r, m.get("clock", MISSING), join_path(path, "clock"))
    windows = _read_windows(r, m.get("tracking_windows_s", MISSING), path, duration_s)
    bodies = _read_bodies(r, m.get("occultation_bodies", MISSING), path)
    values = (initiator, transponder, name, measurements, ranging, doppler)
    if (
        len(r.issues) > n_issues
        or min_margin_db is MISSING
        or None
        in (
            *values,
            cadence_s,
            noise_from,
            sigma,
            bias,
            clock,
            windows,
            bodies,
        )
    ):
        return None
    return LinkSettings(
        name=name,
        initiator=initiator,
        transponder=transponder,
        uplink=uplink,
        downlink=downlink,
        ranging=ranging,
        doppler=DopplerSettings(**doppler),
        measurements=measurements,
        cadence_s=cadence_s,
        light_time=light_time,
        noise_distance=sigma[0],
        sigma_range_m=sigma[1],
        sigma_range_rate_m_s=sigma[2],
        bias_range_m=bias[0],
        bias_range_rate_m_s=bias[1],
        clock_offset_s=clock[0],
        clock_drift_s_per_s=clock[1],
        tracking_windows_s=windows,
        occultation_bodies=bodies,
        min_margin_db=min_margin_db,
        noise_from=noise_from,
    )


def _read_end(
    r: Reader, m: dict, path: str, role: str, spacecraft_names: tuple[str, ...] | None
) -> str | None:
    if role not in m:
        return None
    if spacecraft_names is None:
        return r.text(m, path, role, "a spacecraft name", NAME_TEXT)
    expected = f"the name of a spacecraft of this scenario, one of {listing(spacecraft_names)}"
    return r.choice(m, path, role, spacecraft_names, expected)


def _read_numbers(
    r: Reader, m: dict, path: str, checks: dict[str, Check], defaults: dict[str, Any]
) -> dict[str, Any] | None:
    """Return ``checks``' keys read from ``m``, or from ``defaults`` when absent; None if any
    value is bad or a key without default is missing (``Reader.mapping`` reported it)."""
    out: dict[str, Any] = {}
    complete = True
    for key, (expected, ok) in checks.items():
        if key in m:
            out[key] = r.number(m, path, key, expected, ok)
            complete = complete and out[key] is not None
        elif key in defaults:
            out[key] = defaults[key]
        else:
            complete = False
    return out if complete else None


def _read_leg(r: Reader, value: Any, path: str, leg: str) -> LegSettings | None:
    required = tuple(key for key in _LEG_CHECKS if key not in _LEG_OPTIONAL)
    m = r.mapping(value, path, required, _LEG_OPTIONAL)
    if m is None:
        return None
    values = _read_numbers(r, m, path, _LEG_CHECKS, _LEG_DEFAULTS[leg])
    return None if values is None else LegSettings(**values)


def _read_block(r: Reader, value: Any, path: str, block: str) -> dict[str, Any] | None:
    """Read an error-model block (``pn``, ``time_derived``, ``doppler``) with paper defaults."""
    preset = _BLOCK_DEFAULTS[block]
    checks = _BLOCK_CHECKS[block]
    defaults: dict[str, Any] = {key: getattr(preset, key) for key in checks}
    if value is MISSING:
        return {**defaults, "combination": preset.combination}
    m = r.mapping(value, path, (), (*checks, "combination"))
    if m is None:
        return None
    values = _read_numbers(r, m, path, checks, defaults)
    combination = preset.combination
    if "combination" in m:
        rule = r.choice(m, path, "combination", _COMBINATIONS)
        combination = None if rule is None else LegCombination(rule)
    if values is None or combination is None:
        return None
    return {**values, "combination": combination}


def _read_ranging(r: Reader, value: Any, path: str) -> RangingSettings | None:
    methods = tuple(method.value for method in RangingMethod)
    if value is MISSING:  # a link without range measurements: paper PN, for the report
        value = {"method": RangingMethod.PN.value}
    if isinstance(value, dict):
        # A method's parameter written next to 'method' belongs inside its method's block.
        misplaced = {
            key: [block for block in methods if key in (*_BLOCK_CHECKS[block], "combination")]
            for key in value
            if key not in ("method", *methods)
        }
        for key, homes in misplaced.items():
            if homes:
                expected = f"one of the keys {listing(('method', *methods))}"
                hint = f"{key} belongs inside {' or '.join(f'{path}.{h}' for h in homes)}"
                r.add(join_path(path, key), expected, f"unknown key '{key}'", hint)
        value = {key: v for key, v in value.items() if not misplaced.get(key)}
    m = r.mapping(value, path, ("method",), methods, missing_expected=f"one of {listing(methods)}")
    if m is None:
        return None
    method = r.choice(m, path, "method", methods)
    pn = _read_block(r, m.get("pn", MISSING), join_path(path, "pn"), "pn")
    time_derived = _read_block(
        r, m.get("time_derived", MISSING), join_path(path, "time_derived"), "time_derived"
    )
    if method is None or pn is None or time_derived is None:
        return None
    return RangingSettings(
        method=RangingMethod(method),
        pn=PnRangingSettings(**pn),
        time_derived=TimeDerivedRangingSettings(**time_derived),
    )


def _read_measurements(r: Reader, m: dict, path: str) -> tuple[Observable, ...] | None:
    if "measurements" not in m:
        return (Observable.RANGE,)
    value, where = m["measurements"], join_path(path, "measurements")
    if not isinstance(value, list) or not value:
        r.add(where, f"a non-empty list of {listing(OBSERVABLES)}, e.g. [range]", describe(value))
        return None
    items = [r.choice(value, where, i, OBSERVABLES) for i in range(len(value))]
    for i, item in enumerate(items):
        if item is not None and item in items[:i]:
            r.add(join_path(where, i), "each observable once", repr(item))
            items[i] = None
    return None if None in items else tuple(Observable(item) for item in items)


def _read_sigma(
    r: Reader, value: Any, path: str, measurements: tuple[Observable, ...] | None
) -> tuple[NoiseDistance, float | None, float | None] | None:
    if value is MISSING:
        return NoiseDistance.WORST_CASE, None, None
    keys = ("noise_distance", "range_m", "range_rate_m_s")
    if not isinstance(value, dict):
        hint = (
            "derived sigmas are the default: omit 'sigma', or write {noise_distance: worst_case}"
            if value == "derived"
            else None
        )
        r.add(path, f"a mapping with the keys {listing(keys)}", describe(value), hint)
        return None
    m = r.mapping(value, path, (), keys)
    noise = NoiseDistance.WORST_CASE.value
    if "noise_distance" in m:
        noise = r.choice(m, path, "noise_distance", tuple(n.value for n in NoiseDistance))
    _check_observable_keys(r, m, path, measurements)
    range_m = r.number(
        m,
        path,
        "range_m",
        f"a positive range sigma up to {MAX_POSITION_M:g} (m)",
        within(0.0, MAX_POSITION_M, low_open=True),
    )
    rate_m_s = r.number(
        m,
        path,
        "range_rate_m_s",
        f"a positive range-rate sigma up to {MAX_VELOCITY_M_S:g} (m/s)",
        within(0.0, MAX_VELOCITY_M_S, low_open=True),
    )
    bad_range = "range_m" in m and range_m is None
    bad_rate = "range_rate_m_s" in m and rate_m_s is None
    if noise is None or bad_range or bad_rate:
        return None
    return NoiseDistance(noise), range_m, rate_m_s


def _read_bias(
    r: Reader, value: Any, path: str, measurements: tuple[Observable, ...] | None
) -> tuple[float, float] | None:
    if value is MISSING:
        return 0.0, 0.0
    m = r.mapping(value, path, (), ("range_m", "range_rate_m_s"))
    if m is None:
        return None
    _check_observable_keys(r, m, path, measurements)
    range_m = (
        r.number(
            m,
            path,
            "range_m",
            f"a range bias within +-{MAX_POSITION_M:g} (m)",
            within(-MAX_POSITION_M, MAX_POSITION_M),
        )
        if "range_m" in m
        else 0.0
    )
    rate_m_s = (
        r.number(
            m,
            path,
            "range_rate_m_s",
            f"a range-rate bias within +-{MAX_VELOCITY_M_S:g} (m/s)",
            within(-MAX_VELOCITY_M_S, MAX_VELOCITY_M_S),
        )
        if "range_rate_m_s" in m
        else 0.0
    )
    return None if range_m is None or rate_m_s is None else (range_m, rate_m_s)


def _read_clock(r: Reader, value: Any, path: str) -> tuple[float | None, float | None] | None:
    """``clock: {offset_s, drift_s_per_s}``: the relative clock error of the link's ends
    ((None, None): the link has no clock model)."""
    if value is MISSING:
        return None, None
    m = r.mapping(value, path, (), ("offset_s", "drift_s_per_s"))
    if m is None:
        return None
    offset = (
        r.number(
            m,
            path,
            "offset_s",
            f"a clock offset within +-{MAX_CLOCK_OFFSET_S:g} (s)",
            within(-MAX_CLOCK_OFFSET_S, MAX_CLOCK_OFFSET_S),
        )
        if "offset_s" in m
        else 0.0
    )
    drift = (
        r.number(
            m,
            path,
            "drift_s_per_s",
            f"a clock drift within +-{MAX_CLOCK_DRIFT:g} (s/s)",
            within(-MAX_CLOCK_DRIFT, MAX_CLOCK_DRIFT),
        )
        if "drift_s_per_s" in m
        else 0.0
    )
    return None if offset is None or drift is None else (offset, drift)


def _check_observable_keys(
    r: Reader, m: dict, path: str, measurements: tuple[Observable, ...] | None
) -> None:
    """A sigma or bias for an observable the link does not measure is a mistake."""
    if measurements is None:
        return
    for key, kind in (("range_m", Observable.RANGE), ("range_rate_m_s", Observable.RANGE_RATE)):
        observable = kind.value
        if key in m and kind not in measurements:
            expected = f"no '{key}': the link measures no {observable}"
            hint = f"add {observable} to measurements, or drop {key}"
            r.add(join_path(path, key), expected, describe(m[key]), hint)


def _read_windows(
    r: Reader, value: Any, path: str, duration_s: float | None
) -> tuple[tuple[float, float], ...] | None:
    if value is MISSING:
        return ()
    where = join_path(path, "tracking_windows_s")
    expected = "a list of [start, stop] pairs, s since the epoch, e.g. [[0.0, 10800.0]]"
    if not isinstance(value, list):
        r.add(where, expected, describe(value))
        return None
    windows: list[tuple[float, float] | None] = []
    for i, pair in enumerate(value):
        item = join_path(where, i)
        if not isinstance(pair, list) or len(pair) != 2:
            r.add(item, "a [start, stop] pair (s)", describe(pair))
            windows.append(None)
            continue
        start = r.number(pair, item, 0, "a start time >= 0 (s)", _non_negative)
        stop = r.number(pair, item, 1, "a stop time (s)")
        if start is not None and stop is not None and not stop > start:
            r.add(item, "stop > start", f"[{start:g}, {stop:g}]")
            stop = None
        elif stop is not None and duration_s is not None and stop > duration_s:
            expected = f"a stop time within duration_s ({duration_s:g} s)"
            r.add(join_path(item, 1), expected, repr(stop))
            stop = None
        windows.append(None if start is None or stop is None else (start, stop))
    return None if None in windows else tuple(windows)


def _read_bodies(r: Reader, value: Any, path: str) -> tuple[Primary, ...] | None:
    if value is MISSING:
        return (Primary.MOON, Primary.EARTH)
    where = join_path(path, "occultation_bodies")
    if not isinstance(value, list):
        r.add(
            where, f"a list of bodies from {listing(_BODIES)}, e.g. [moon, earth]", describe(value)
        )
        return None
    names = [r.choice(value, where, i, _BODIES) for i in range(len(value))]
    for i, body in enumerate(names):
        if body is not None and body in names[:i]:
            r.add(join_path(where, i), "each body once", repr(body))
            names[i] = None
    return None if None in names else tuple(Primary(name) for name in names)
