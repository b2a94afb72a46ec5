"""The ``observability:`` section of a scenario -> ObservabilitySectionSettings (the options of
``liaison observability``; absent keys take the defaults of scenario/model.py)."""

from __future__ import annotations

from typing import Any

from liaison_cli.analysis.observability import Normalisation
from liaison_cli.campaign.monte_carlo import (
    CrlbPrior,
)
from liaison_cli.constants import SECONDS_PER_DAY
from liaison_cli.scenario.checks import Reader
from liaison_cli.scenario.model import ObservabilitySectionSettings

_KEYS = (
    "normalisation",
    "window_s",
    "window_step_s",
    "tracking_budget_s",
    "tracking_step_s",
    "crlb_prior",
)


def read_observability(
    r: Reader, value: Any, duration_s: float | None
) -> ObservabilitySectionSettings | None:
    """Return the settings of an ``observability:`` mapping (issues go to ``r``)."""
    path = "observability"
    m = r.mapping(value, path, (), _KEYS)
    if m is None:
        return None
    n_before = len(r.issues)
    longest = duration_s if duration_s is not None else float("inf")
    out: dict[str, Any] = {
        "normalisation": r.choice(m, path, "normalisation", tuple(n.value for n in Normalisation)),
        "crlb_prior": r.choice(m, path, "crlb_prior", tuple(p.value for p in CrlbPrior)),
        "window_s": r.number(
            m,
            path,
            "window_s",
            f"a positive window (s) no longer than duration_s ({longest:g} s)",
            lambda x: 0 < x <= longest,
        ),
        "window_step_s": r.number(
            m, path, "window_step_s", "a positive spacing of window starts (s)", lambda x: x > 0
        ),
        "tracking_step_s": r.number(
            m, path, "tracking_step_s", "a positive spacing of window starts (s)", lambda x: x > 0
        ),
    }
    explicit_null = "tracking_budget_s" in m and m["tracking_budget_s"] is None
    if not explicit_null:
        out["tracking_budget_s"] = r.number(
            m,
            path,
            "tracking_budget_s",
            f"a tracking time per day in (0, {SECONDS_PER_DAY:g}] s, or null for no plan",
            lambda x: 0 < x <= SECONDS_PER_DAY,
        )
    if len(r.issues) > n_before:
        return None
    given = {k: v for k, v in out.items() if v is not None}
    if explicit_null:
        given["tracking_budget_s"] = None  # no tracking plan
    return ObservabilitySectionSettings(**given)
