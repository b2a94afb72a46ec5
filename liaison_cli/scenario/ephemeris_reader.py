"""The ephemeris model's scenario keys (docs/design/ephemeris.md, "Scenarios"):

``dynamics: {model: ephemeris, ephemeris: de405 | de421 | path.bsp, bodies: [earth, moon, sun],
solar_radiation_pressure: true | false, shadow: conical | cylindrical | none,
gm_m3_s2: {earth: ..., moon: ..., sun: ...}}``, per spacecraft ``mass_kg``, ``srp_area_m2``,
``reflectivity``, the ``cartesian`` initial state, and the checks that need several sections
(``epoch_utc`` required; SRP on needs every spacecraft's surface). What needs the ephemeris
file itself (a missing or non-SPK ``.bsp``, an epoch outside the coverage) is checked when the
model is built (scenario/assemble_ephemeris.py), each at its key.
"""

from __future__ import annotations

from typing import Any

from liaison_cli.dynamics.ephemeris import SHADOW_CODES
from liaison_cli.frames import Primary
from liaison_cli.scenario.checks import Reader, describe, join_path, listing
from liaison_cli.scenario.model import (
    CartesianState,
    EphemerisSettings,
    SpacecraftSettings,
    SurfaceSettings,
)

#: The ephemerides known by name (the packages); anything ending in .bsp is an SPK path.
NAMED_EPHEMERIDES = ("de405", "de421")
#: The point masses of the kernel, all required.
BODIES = ("earth", "moon", "sun")
#: The spacecraft keys of the SRP surface (kept together: scenario/yaml_reader.py adds them
#: to a spacecraft's optional keys).
SURFACE_KEYS = ("mass_kg", "srp_area_m2", "reflectivity")
#: The keys of ``filter.dynamics`` (campaign_reader.py): how the filter's model may differ.
FILTER_DYNAMICS_KEYS = (
    "solar_radiation_pressure",
    "shadow",
    "reflectivity_scale",
    "reflectivity_strategy",
    "sigma_reflectivity",
)
#: ``filter.dynamics.reflectivity_strategy``: how the filter treats each spacecraft's Cr.
REFLECTIVITY_STRATEGIES = ("neglected", "estimated", "considered")

_EPHEMERIS_EXPECTED = (
    f"one of {listing(NAMED_EPHEMERIDES)} (the de405 / de421 packages) or the path of an SPK "
    "kernel ending in .bsp"
)


def read_ephemeris_dynamics(r: Reader, value: dict) -> EphemerisSettings | None:
    """``dynamics: {model: ephemeris, ...}`` (module doc); defaults: DE405, SRP on, conical."""
    keys = ("ephemeris", "bodies", "solar_radiation_pressure", "shadow", "gm_m3_s2")
    m = r.mapping(value, "dynamics", ("model",), keys)
    if m is None:
        return None
    ok = True
    ephemeris = m.get("ephemeris", "de405")
    if not (
        isinstance(ephemeris, str)
        and (ephemeris in NAMED_EPHEMERIDES or ephemeris.lower().endswith(".bsp"))
    ):
        hint = "names are lower case" if str(ephemeris).lower() in NAMED_EPHEMERIDES else None
        r.add("dynamics.ephemeris", _EPHEMERIS_EXPECTED, describe(ephemeris), hint)
        ok = False
    bodies = m.get("bodies", list(BODIES))
    if not isinstance(bodies, list):
        r.add("dynamics.bodies", f"a list of the bodies {listing(BODIES)}", describe(bodies))
        ok = False
    else:
        for i in range(len(bodies)):
            if not r.choice(
                bodies, "dynamics.bodies", i, BODIES, f"a body, one of {listing(BODIES)}"
            ):
                ok = False
        if ok and sorted(set(bodies)) != sorted(BODIES):
            r.add(
                "dynamics.bodies",
                f"all of {listing(BODIES)} (the model's point masses; dropping one is not "
                "implemented)",
                describe(bodies),
            )
            ok = False
    srp = r.boolean(m, "dynamics", "solar_radiation_pressure")
    srp = True if srp is None and "solar_radiation_pressure" not in m else srp
    shadow = m.get("shadow", "conical")
    if "shadow" in m:
        shadow = r.choice(m, "dynamics", "shadow", tuple(SHADOW_CODES))
    gms: list[tuple[str, float]] = []
    if "gm_m3_s2" in m:
        g = r.mapping(m["gm_m3_s2"], "dynamics.gm_m3_s2", (), BODIES)
        for body in BODIES if g is not None else ():
            v = r.number(
                g,
                "dynamics.gm_m3_s2",
                body,
                "a GM from 1e3 to 1e21 m^3/s^2 (the Earth 3.986e14, the Sun 1.327e20)",
                lambda x: 1e3 <= x <= 1e21,
            )
            if v is not None:
                gms.append((body, v))
            elif body in g:
                ok = False
        ok = ok and g is not None
    if not ok or srp is None or shadow is None:
        return None
    return EphemerisSettings(
        model="ephemeris",
        ephemeris=ephemeris,
        bodies=BODIES,
        solar_radiation_pressure=srp,
        shadow=shadow,
        gm_overrides_m3_s2=tuple(gms),
    )


def read_surface(r: Reader, m: dict, path: str) -> SurfaceSettings | None:
    """A spacecraft's ``mass_kg``, ``srp_area_m2``, ``reflectivity`` (all three or none)."""
    given = [key for key in SURFACE_KEYS if key in m]
    if not given:
        return None
    for key in SURFACE_KEYS:
        if key not in m:
            r.add(join_path(path, key), f"all three of {listing(SURFACE_KEYS)}", "missing")
    mass = r.number(m, path, "mass_kg", "a mass from 0.1 to 1e6 kg", lambda x: 0.1 <= x <= 1e6)
    area = r.number(m, path, "srp_area_m2", "an area from 0 to 1e4 m^2", lambda x: 0.0 <= x <= 1e4)
    cr = r.number(
        m,
        path,
        "reflectivity",
        "a reflectivity coefficient Cr from 0 to 2 (1 absorbs, 2 mirrors)",
        lambda x: 0.0 <= x <= 2.0,
    )
    if None in (mass, area, cr):
        return None
    return SurfaceSettings(mass_kg=mass, srp_area_m2=area, reflectivity=cr)


def read_cartesian(r: Reader, m: dict, path: str) -> CartesianState | None:
    """``{type: cartesian, central_body: earth | moon, frame: gcrf, state: [x, y, z, vx, vy,
    vz]}`` in m and m/s (the ephemeris' axes)."""
    body = r.choice(m, path, "central_body", tuple(b.value for b in Primary))
    frame = r.choice(m, path, "frame", ("gcrf",)) if "frame" in m else "gcrf"
    state, state_path = m.get("state"), join_path(path, "state")
    if not isinstance(state, list) or len(state) != 6:
        if "state" in m:
            r.add(state_path, "a list of 6 numbers [x, y, z, vx, vy, vz] in m and m/s",
                  describe(state))  # fmt: skip
        return None
    values = [
        r.number(
            state,
            state_path,
            i,
            "a position within 1e10 m" if i < 3 else "a velocity within 1e5 m/s",
            lambda x, b=(1e10 if i < 3 else 1e5): -b <= x <= b,
        )
        for i in range(6)
    ]
    if None in values or body is None or frame is None:
        return None
    return CartesianState(central_body=Primary(body), state_si=tuple(values), frame=frame)


def ephemeris_scenario_issues(
    r: Reader,
    top: dict,
    dynamics: Any,
    spacecraft: tuple[SpacecraftSettings, ...] | None,
    epoch_given: bool,
) -> None:
    """The checks across sections: an ephemeris scenario needs ``epoch_utc`` (or
    ``epoch_tdb``); with SRP on, every spacecraft needs its surface; a ``cartesian`` state
    needs the ephemeris model."""
    is_ephemeris = isinstance(dynamics, EphemerisSettings)
    if is_ephemeris and not epoch_given and "epoch_utc" not in top and "epoch_tdb" not in top:
        r.add(
            "epoch_utc",
            "the epoch of t = 0 (the ephemeris model needs a date), e.g. 2024-04-18T21:00:00",
            "missing",
        )
    for i, sc in enumerate(spacecraft or ()):
        path = join_path("spacecraft", i)
        if is_ephemeris and dynamics.solar_radiation_pressure and sc.surface is None:
            r.add(
                join_path(path, "mass_kg"),
                f"{listing(SURFACE_KEYS)} (dynamics.solar_radiation_pressure is true)",
                "missing",
                "give the spacecraft's mass, SRP area and Cr, or set "
                "solar_radiation_pressure: false",
            )
        if isinstance(sc.initial_state, CartesianState) and not is_ephemeris and dynamics:
            r.add(
                join_path(path, "initial_state.type"),
                "a state type of the CRTBP (rotating_nd, keplerian, halo): 'cartesian' is in "
                "the ephemeris model's inertial axes",
                "'cartesian'",
            )


def read_filter_dynamics(r: Reader, value: Any, path: str) -> tuple[tuple[str, Any], ...] | None:
    """``filter.dynamics: {solar_radiation_pressure, shadow, reflectivity_scale,
    reflectivity_strategy, sigma_reflectivity}``: how the filter's ephemeris model differs from
    the truth's, and how it treats each spacecraft's Cr (an empty tuple: the truth's model, Cr
    neglected)."""
    m = r.mapping(value, path, (), FILTER_DYNAMICS_KEYS)
    if m is None:
        return None
    out: list[tuple[str, Any]] = []
    if "solar_radiation_pressure" in m:
        v = r.boolean(m, path, "solar_radiation_pressure")
        if v is None:
            return None
        out.append(("solar_radiation_pressure", v))
    if "shadow" in m:
        v = r.choice(m, path, "shadow", tuple(SHADOW_CODES))
        if v is None:
            return None
        out.append(("shadow", v))
    if "reflectivity_scale" in m:
        v = r.number(
            m, path, "reflectivity_scale", "a factor from 0 to 10 on each spacecraft's Cr",
            lambda x: 0.0 <= x <= 10.0,
        )  # fmt: skip
        if v is None:
            return None
        out.append(("reflectivity_scale", v))
    if "reflectivity_strategy" in m:
        v = r.choice(m, path, "reflectivity_strategy", REFLECTIVITY_STRATEGIES)
        if v is None:
            return None
        out.append(("reflectivity_strategy", v))
    if "sigma_reflectivity" in m:
        v = r.number(
            m, path, "sigma_reflectivity", "the a-priori 1-sigma of each Cr, from 0 to 2 "
            "(dimensionless)", lambda x: 0.0 < x <= 2.0,
        )  # fmt: skip
        if v is None:
            return None
        out.append(("sigma_reflectivity", v))
    return tuple(out)
