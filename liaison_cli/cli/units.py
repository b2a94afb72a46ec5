"""Option values with their units: ``--distance 89000km``, ``--z-amplitude 58000km``,
``--window 1d``. One parser per quantity, so that every option of a kind reads alike."""

from __future__ import annotations

import math
import re
from typing import Any

import typer

from liaison_cli.constants import SECONDS_PER_DAY

_NUMBER = r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"
_LENGTH_TEXT = re.compile(rf"\s*({_NUMBER})\s*(km|m)\s*")
_DURATION_TEXT = re.compile(rf"\s*({_NUMBER})\s*(s|min|h|d)\s*")
_METRES_PER_UNIT = {"m": 1.0, "km": 1e3}
_SECONDS_PER_UNIT = {"s": 1.0, "min": 60.0, "h": 3600.0, "d": SECONDS_PER_DAY}


def parse_length_m(
    text: str | None, option: str, *, what: str = "distance", examples: str = "89000km or 8.9e7m"
) -> float | None:
    """Return a length option in metres: a positive finite number with the unit m or km."""
    if text is None:
        return None
    match = _LENGTH_TEXT.fullmatch(text)
    value = float(match.group(1)) * _METRES_PER_UNIT[match.group(2)] if match else 0.0
    if not (value > 0.0 and math.isfinite(value)):
        raise typer.BadParameter(
            f"expected a positive {what} with its unit, m or km (e.g. {examples}); got {text!r}",
            param_hint=option,
        )
    return value


def parse_duration_s(text: str | None, option: str, *, allow_none: bool = False) -> Any:
    """Return a duration option in seconds: a positive number with the unit s, min, h or d
    (``'none'`` too, as the string ``"none"``, where ``allow_none``)."""
    if text is None:
        return None
    if allow_none and text.strip().lower() == "none":
        return "none"
    match = _DURATION_TEXT.fullmatch(text)
    value = float(match.group(1)) * _SECONDS_PER_UNIT[match.group(2)] if match else 0.0
    if not (value > 0.0 and math.isfinite(value)):
        extra = ", or 'none'" if allow_none else ""
        raise typer.BadParameter(
            f"expected a positive duration with its unit, s, min, h or d (e.g. 1d, 4h, 90min)"
            f"{extra}; got {text!r}",
            param_hint=option,
        )
    return value


def finite(value: float | None, option: str, what: str) -> float | None:
    """Return ``value`` if it is a finite number (typer reads 'nan' and 'inf' as floats)."""
    if value is not None and not math.isfinite(value):
        raise typer.BadParameter(
            f"expected {what}, a finite number; got {value!r}", param_hint=option
        )
    return value
