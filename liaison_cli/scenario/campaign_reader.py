"""The campaign sections of a scenario -> CampaignSettings: ``filter``, ``bias``,
``monte_carlo`` and ``output``. Each is optional; absent keys take the defaults of
scenario/model.py, whose sources are given in scenarios/README.md.
"""

from __future__ import annotations

import math
from typing import Any

from liaison_cli.scenario.checks import (
    MAX_CLOCK_DRIFT,
    MAX_CLOCK_OFFSET_S,
    MAX_POSITION_M,
    MAX_VELOCITY_M_S,
    MISSING,
    Reader,
    describe,
    join_path,
    within,
)
from liaison_cli.scenario.ephemeris_reader import read_filter_dynamics
from liaison_cli.scenario.model import (
    BiasSectionSettings,
    CampaignSettings,
    FilterSectionSettings,
    MonteCarloSectionSettings,
    OutputSectionSettings,
)

CAMPAIGN_SECTIONS = ("filter", "bias", "monte_carlo", "output")

_PROCESS_NOISE_KEYS = {"paper": "sigma_m_s2", "continuous": "psd_m2_s3"}


def _positive(x: float) -> bool:
    return x > 0.0


def _non_negative(x: float) -> bool:
    return x >= 0.0


#: Largest process noise, m/s^2 (paper form) or m^2/s^3 (continuous).
MAX_PROCESS_NOISE = 1.0
_POSITION = within(0.0, MAX_POSITION_M, low_open=True)
_VELOCITY = within(0.0, MAX_VELOCITY_M_S, low_open=True)


#: Most Monte Carlo runs of one campaign (the memory check bounds it further).
MAX_RUNS = 1_000_000


def _integer(
    r: Reader, m: dict, path: str, key: str, expected: str, low: int, high: int | None = None
) -> int | None:
    value = m.get(key, MISSING)
    if value is MISSING:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or value != int(value)
        or int(value) < low
        or (high is not None and int(value) > high)
    ):
        r.add(join_path(path, key), expected, describe(value))
        return None
    return int(value)


def read_campaign_sections(
    r: Reader, top: dict, spacecraft_names: tuple[str, ...] | None
) -> CampaignSettings | None:
    """Return the campaign settings of a scenario's top-level mapping (issues go to ``r``)."""
    parts: dict[str, Any] = {}
    ok = True
    readers = {
        "filter": _read_filter,
        "bias": _read_bias,
        "monte_carlo": _read_monte_carlo,
        "output": lambda r_, v: _read_output(r_, v, spacecraft_names),
    }
    for key, read in readers.items():
        if key in top:
            value = read(r, top[key])
            ok &= value is not None
            parts[key] = value
    if not ok:
        return None
    return CampaignSettings(**parts)


def _read_filter(r: Reader, value: Any) -> FilterSectionSettings | None:
    path = "filter"
    m = r.mapping(
        value,
        path,
        (),
        (
            "a_priori_sigma",
            "process_noise",
            "substeps",
            "residual_limit_sigma",
            "residual_edit_sigma",
            "dynamics",
        ),
    )
    if m is None:
        return None
    n_before = len(r.issues)
    out: dict[str, Any] = {}
    if "a_priori_sigma" in m:
        p = join_path(path, "a_priori_sigma")
        a = r.mapping(m["a_priori_sigma"], p, ("position_m", "velocity_m_s"))
        if a is not None:
            out["position_sigma_m"] = r.number(
                a, p, "position_m", f"a positive sigma up to {MAX_POSITION_M:g} (m)", _POSITION
            )
            out["velocity_sigma_m_s"] = r.number(
                a,
                p,
                "velocity_m_s",
                f"a positive sigma up to {MAX_VELOCITY_M_S:g} (m/s)",
                _VELOCITY,
            )
    if "process_noise" in m:
        p = join_path(path, "process_noise")
        pn = r.mapping(m["process_noise"], p, ("form",), tuple(_PROCESS_NOISE_KEYS.values()))
        if pn is not None:
            form = r.choice(pn, p, "form", tuple(_PROCESS_NOISE_KEYS))
            if form is not None:
                key = _PROCESS_NOISE_KEYS[form]
                other = [k for k in _PROCESS_NOISE_KEYS.values() if k != key and k in pn]
                for k in other:
                    r.add(join_path(p, k), f"'{key}' for form '{form}'", f"'{k}'")
                if key not in pn:
                    r.add(join_path(p, key), f"the process noise of form '{form}'", "missing")
                else:
                    unit = "m/s^2" if form == "paper" else "m^2/s^3"
                    out["process_noise"] = r.number(
                        pn,
                        p,
                        key,
                        f"a process noise from 0 to {MAX_PROCESS_NOISE:g} ({unit}; the Moon's "
                        "pull at 10,000 km is 0.05 m/s^2)",
                        within(0.0, MAX_PROCESS_NOISE),
                    )
                out["process_noise_form"] = form
    if "substeps" in m:
        out["substeps"] = _integer(
            r, m, path, "substeps", "an integer >= 1 (steps per interval)", 1
        )
    if "residual_limit_sigma" in m:
        out["residual_limit_sigma"] = r.number(
            m, path, "residual_limit_sigma", "a positive number of sigmas", _positive
        )
    if "residual_edit_sigma" in m:  # residual editing (campaign/estimate.py)
        limit = out.get("residual_limit_sigma") or FilterSectionSettings.residual_limit_sigma
        out["residual_edit_sigma"] = r.number(
            m,
            path,
            "residual_edit_sigma",
            f"a positive number of sigmas below residual_limit_sigma ({limit:g})",
            lambda v: 0.0 < v < limit,
        )
    if "dynamics" in m:  # the filter's model, if not the truth's (ephemeris_reader.py)
        out["dynamics_overrides"] = read_filter_dynamics(r, m["dynamics"], "filter.dynamics")
    if len(r.issues) > n_before:
        return None
    return FilterSectionSettings(**{k: v for k, v in out.items() if v is not None})


def _read_bias(r: Reader, value: Any) -> BiasSectionSettings | None:
    path = "bias"
    strategies = ("neglected", "estimated", "considered")
    m = r.mapping(
        value,
        path,
        ("strategy",),
        (
            "sigma_range_m",
            "sigma_range_rate_m_s",
            "realisation",
            "clock_strategy",
            "clock_realisation",
            "sigma_clock_offset_s",
            "sigma_clock_drift_s_per_s",
        ),
    )
    if m is None:
        return None
    n_before = len(r.issues)
    out: dict[str, Any] = {
        "strategy": r.choice(m, path, "strategy", strategies),
        "realisation": r.choice(m, path, "realisation", ("fixed", "gaussian")),
        "sigma_range_m": r.number(
            m, path, "sigma_range_m", f"a positive sigma up to {MAX_POSITION_M:g} (m)", _POSITION
        ),
        "sigma_range_rate_m_s": r.number(
            m,
            path,
            "sigma_range_rate_m_s",
            f"a positive sigma up to {MAX_VELOCITY_M_S:g} (m/s)",
            _VELOCITY,
        ),
        "clock_strategy": r.choice(m, path, "clock_strategy", strategies),
        "clock_realisation": r.choice(m, path, "clock_realisation", ("fixed", "gaussian")),
        "sigma_clock_offset_s": r.number(
            m,
            path,
            "sigma_clock_offset_s",
            f"a positive clock-offset sigma up to {MAX_CLOCK_OFFSET_S:g} (s)",
            within(0.0, MAX_CLOCK_OFFSET_S, low_open=True),
        ),
        "sigma_clock_drift_s_per_s": r.number(
            m,
            path,
            "sigma_clock_drift_s_per_s",
            f"a positive clock-drift sigma up to {MAX_CLOCK_DRIFT:g} (s/s)",
            within(0.0, MAX_CLOCK_DRIFT, low_open=True),
        ),
    }
    if len(r.issues) > n_before:
        return None
    return BiasSectionSettings(**{k: v for k, v in out.items() if v is not None})


def _read_monte_carlo(r: Reader, value: Any) -> MonteCarloSectionSettings | None:
    path = "monte_carlo"
    m = r.mapping(value, path, (), ("runs", "seed", "initial_error"))
    if m is None:
        return None
    n_before = len(r.issues)
    out: dict[str, Any] = {
        "runs": _integer(
            r, m, path, "runs", f"an integer from 1 to {MAX_RUNS:,} (Monte Carlo runs)", 1, MAX_RUNS
        ),
        "seed": _integer(r, m, path, "seed", "an integer >= 0 (the campaign seed)", 0),
    }
    if "initial_error" in m:
        p = join_path(path, "initial_error")
        e = r.mapping(m["initial_error"], p, ("position_m", "velocity_m_s"))
        if e is not None:
            out["initial_position_error_m"] = r.number(
                e,
                p,
                "position_m",
                f"a 1-sigma per axis from 0 to {MAX_POSITION_M:g} (m)",
                within(0.0, MAX_POSITION_M),
            )
            out["initial_velocity_error_m_s"] = r.number(
                e,
                p,
                "velocity_m_s",
                f"a 1-sigma per axis from 0 to {MAX_VELOCITY_M_S:g} (m/s)",
                within(0.0, MAX_VELOCITY_M_S),
            )
    if len(r.issues) > n_before:
        return None
    return MonteCarloSectionSettings(**{k: v for k, v in out.items() if v is not None})


def _read_output(
    r: Reader, value: Any, spacecraft_names: tuple[str, ...] | None
) -> OutputSectionSettings | None:
    path = "output"
    m = r.mapping(value, path, (), ("after_day", "requirement", "store_every_s"))
    if m is None:
        return None
    n_before = len(r.issues)
    out: dict[str, Any] = {
        "after_day": r.number(
            m, path, "after_day", "a day >= 0 (statistics after it)", _non_negative
        ),
        "store_every_s": r.number(
            m, path, "store_every_s", "a positive interval (s) between stored epochs", _positive
        ),
    }
    if "requirement" in m:
        p = join_path(path, "requirement")
        if m["requirement"] is None:
            out["requirement_position_m"] = None
            out["requirement_velocity_m_s"] = None
        else:
            q = r.mapping(m["requirement"], p, ("position_m", "velocity_m_s"), ("spacecraft",))
            if q is not None:
                out["requirement_position_m"] = r.number(
                    q, p, "position_m", "a positive 3-D RMS position requirement (m)", _positive
                )
                out["requirement_velocity_m_s"] = r.number(
                    q,
                    p,
                    "velocity_m_s",
                    "a positive 3-D RMS velocity requirement (m/s)",
                    _positive,
                )
                if "spacecraft" in q:
                    out["requirement_spacecraft"] = _names(
                        r, q["spacecraft"], join_path(p, "spacecraft"), spacecraft_names
                    )
    if len(r.issues) > n_before:
        return None
    return OutputSectionSettings(
        **{
            k: v
            for k, v in out.items()
            if v is not None or k in ("requirement_position_m", "requirement_velocity_m_s")
        }
    )


def _names(
    r: Reader, value: Any, path: str, known: tuple[str, ...] | None
) -> tuple[str, ...] | None:
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        r.add(path, "a non-empty list of spacecraft names", describe(value))
        return None
    for i, name in enumerate(value):
        if known is not None and name not in known:
            import difflib

            close = difflib.get_close_matches(name, known, n=1)
            r.add(
                join_path(path, i),
                f"one of the spacecraft {', '.join(known)}",
                repr(name),
                f"did you mean '{close[0]}'?" if close else None,
            )
    return tuple(value)
