"""``liaison linkbudget``: each crosslink's budget, measurement sigmas, distance range and
occultation gaps over a scenario."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from liaison_cli.cli import app, console
from liaison_cli.cli.units import parse_length_m
from liaison_cli.constants import SECONDS_PER_DAY
from liaison_cli.scenario import (
    assemble,
    load_default_scenario,
    load_scenario,
    survey_links,
    survey_record,
)

_RULES = {
    "rss": "RSS, sqrt(u^2 + d^2)",
    "rms": "RMS, sqrt((u^2 + d^2) / 2)",
    "half_rss": "half RSS, sqrt(u^2 + d^2) / 2",
    "sum": "sum, u + d",
    "mean": "mean, (u + d) / 2",
    "uplink": "uplink term only",
    "downlink": "downlink term only",
}
_METHODS = {"pn": "PN ranging", "time_derived": "time-derived ranging"}
_LEG_NAMES = ("uplink", "downlink")
_BUDGET_ROWS = (
    ("carrier (MHz)", "carrier_hz", 1e-6, "{:.1f}"),
    ("EIRP (dBW)", "eirp_dbw", 1.0, "{:.2f}"),
    ("path loss (dB)", "path_loss_db", 1.0, "{:.2f}"),
    ("receiver G/T (dB/K)", "rx_g_over_t_db_k", 1.0, "{:.2f}"),
    ("C/N0 (dBHz)", "c_n0_dbhz", 1.0, "{:.2f}"),
    ("Eb/N0 (dB)", "eb_n0_db", 1.0, "{:.2f}"),
    ("margin (dB)", "margin_db", 1.0, "{:.2f}"),
)


@app.command()
def linkbudget(
    scenario_path: Annotated[
        Path | None,
        typer.Argument(
            help="Scenario YAML file. Without it, the built-in paper baseline is used.",
            show_default=False,
        ),
    ] = None,
    distance: Annotated[
        str | None,
        typer.Option(
            "--distance",
            help="Evaluate budgets and sigmas at this distance, with its unit (89000km, 8.9e7m), "
            "instead of at the scenario's largest inter-satellite distance.",
            show_default=False,
        ),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the results as one JSON document.")
    ] = False,
) -> None:
    """Show each crosslink's uplink and downlink budget, its range and range-rate sigmas, the
    inter-satellite distance range and the line-of-sight occultation gaps over the scenario."""
    distance_m = parse_length_m(distance, "--distance")
    with console.reporting_errors():
        scenario = load_scenario(scenario_path) if scenario_path else load_default_scenario()
        simulation = assemble(scenario)
        record = survey_record(simulation, survey_links(simulation, distance_m=distance_m))
    if as_json:
        console.print_json(record)
        return
    if not record["links"]:
        console.print_note(f"Scenario {scenario.name!r} has no links: nothing to budget.")
        return
    for link in record["links"]:
        _print_link(link, record)


def _print_link(link: dict[str, Any], record: dict[str, Any]) -> None:
    measures = " and ".join(m.replace("_", "-") for m in link["measurements"])
    console.print_note(
        f"\nLink {link['name']}: {link['initiator']} (initiator) <-> {link['transponder']} "
        f"(transponder), measures {measures}."
    )
    console.print_note(
        f"Distance over {record['duration_s'] / SECONDS_PER_DAY:.2f} days "
        f"({record['grid_step_s']:g} s grid): min {_km(link['distance_min_m'])} at "
        f"{_when(link['distance_min_t_s'])}, max {_km(link['distance_max_m'])} at "
        f"{_when(link['distance_max_t_s'])}."
    )
    given = link["distance_source"] == "given"
    if given:
        points = [(f"at {_km(link['distance_m'])}", link["legs"], link)]
    else:
        points = [
            (f"min\n{_km(link['distance_min_m'])}", link["legs_at_min"], link["sigmas_at_min"]),
            (f"max\n{_km(link['distance_max_m'])}", link["legs_at_max"], link["sigmas_at_max"]),
        ]
    if not link["legs"]:  # given sigmas, no budget
        console.print_note(
            f"{link['name']} has no budget (no uplink/downlink): its measurements use the given "
            "sigmas"
            + "".join(
                f", {name} {link[key]:g} {unit}"
                for name, key, unit in (
                    ("range", "given_sigma_range_m", "m"),
                    ("range-rate", "given_sigma_range_rate_m_s", "m/s"),
                )
                if link.get(key) is not None
            )
            + "; it always closes."
        )
        _print_occultations(link)
        return
    columns = ["budget"] + [f"{leg}\n{label}" for label, _, _ in points for leg in _LEG_NAMES]
    table = console.make_table(f"{link['name']} link budget", columns)
    for row, key, scale, fmt in _BUDGET_ROWS:
        cells = [fmt.format(legs[leg][key] * scale) for _, legs, _ in points for leg in _LEG_NAMES]
        table.add_row(row, *cells)
    console.print_table(table)
    _print_sigmas(link, points)
    _print_occultations(link)


def _print_sigmas(link: dict[str, Any], points: list) -> None:
    table = console.make_table(
        f"{link['name']} measurement errors, 1 sigma, two-way unless noted",
        ["error model"] + [label for label, _, _ in points],
    )
    rows = (
        ("PN range (m) [1]", "pn_range_sigma_m", 1.0, "{:.2f}"),
        ("time-derived range (m) [2]", "time_derived_range_sigma_m", 1.0, "{:.2f}"),
        ("range-rate (mm/s) [3]", "range_rate_sigma_m_s", 1e3, "{:.3f}"),
        ("chip-rate bias, one way (m) [4]", "chip_rate_bias_m", 1.0, "{:.1f}"),
    )
    for row, key, scale, fmt in rows:
        table.add_row(row, *(fmt.format(sigmas[key] * scale) for _, _, sigmas in points))
    console.print_table(table)
    models = link["models"]
    pn, td, doppler, bias = (
        models["pn"],
        models["time_derived"],
        models["doppler"],
        models["chip_rate_bias"],
    )
    notes = [
        f"[1] paper eq. (rsigma) on each leg, legs combined by {_RULES[pn['combination']]}; "
        f"P_rc/N0 given at {_km(pn['reference_distance_m'])}, moved with the path loss.",
        f"[2] paper eq. (tdrange) on each leg, legs combined by {_RULES[td['combination']]}; "
        f"Es/N0 given at {_km(td['reference_distance_m'])}.",
        f"[3] paper eq. (rvsigma), itself the RSS of the transponder (uplink) and downlink "
        f"carrier-loop terms (rule: {_RULES[doppler['combination']]}); Doppler count time "
        f"T = {doppler['count_time_s']:g} s and downlink loop SNR rho_L = "
        f"{doppler['downlink_loop_snr_db']:g} dB at {_km(doppler['reference_distance_m'])} "
        f"(chosen values: the paper gives neither).",
        f"[4] paper eq. (rbias), df_chip = {bias['chip_rate_offset_hz']:g} Hz, f_chip = "
        f"{bias['chip_rate_hz'] / 1e6:g} Mchip/s, T = {bias['integration_time_s']:g} s; "
        f"shown, not applied (the link's constant bias is {link['bias_range_m']:g} m).",
    ]
    for note in notes:
        console.print_note(note)
    console.print_note(_used_sigmas(link))


def _used_sigmas(link: dict[str, Any]) -> str:
    """One sentence on the sigmas the link's measurements get over the scenario."""
    method = _METHODS[link["ranging_method"]]
    range_key = f"{link['ranging_method']}_range_sigma_m"
    quantities = (
        ("range", "sigma_range_m", "sigma_range_given", range_key, method, 1.0, "m", "{:.2f}"),
        ("range-rate", "sigma_range_rate_m_s", "sigma_range_rate_given", "range_rate_sigma_m_s",
         "Doppler", 1e3, "mm/s", "{:.3f}"),
    )  # fmt: skip
    used = []
    for name, key, given_key, model_key, model, scale, unit, fmt in quantities:
        if link[key] is None:
            continue  # not measured
        value = f"{fmt.format(link[key] * scale)} {unit}"
        if link[given_key]:
            used.append(f"{name} {value} (given in the scenario)")
        elif link["distance_source"] == "given":
            used.append(f"{name} {value} at {_km(link['distance_m'])} ({model})")
        elif link["noise_distance"] == "worst_case":
            where = f"the worst-case distance, {_km(link['distance_max_m'])}"
            used.append(f"{name} {value} ({model} at {where})")
        else:
            low = fmt.format(link["sigmas_at_min"][model_key] * scale)
            used.append(f"{name} {low} to {value} ({model}, following the distance)")
    return "Measurement sigmas: " + "; ".join(used) + "."


def _print_occultations(link: dict[str, Any]) -> None:
    bodies = " and ".join(link["occultation_bodies"]) or "no body"
    gaps = link["occultations"]
    if not gaps:
        console.print_note(f"Line of sight: no occultation by {bodies}.")
        return
    table = console.make_table(
        f"{link['name']} line-of-sight occultations ({bodies} spheres)",
        ["#", "body", "start", "stop", "duration"],
    )
    for i, gap in enumerate(gaps, start=1):
        table.add_row(
            str(i),
            gap["body"],
            _when(gap["start_s"]),
            _when(gap["stop_s"]),
            f"{gap['duration_s'] / 60.0:.1f} min",
        )
    console.print_table(table)
    total_s = sum(stop - start for start, stop in link["occultation_gaps_s"])
    console.print_note(f"{len(gaps)} occultations, {total_s / 3600.0:.2f} h without line of sight.")


def _km(distance_m: float) -> str:
    return f"{distance_m / 1e3:,.0f} km"


def _when(t_s: float) -> str:
    """``day 3.25 (3 d 06:00)``: days since the epoch, and the same as days, hours, minutes."""
    minutes = round(t_s / 60.0)
    days, rest = divmod(minutes, 24 * 60)
    return f"day {t_s / SECONDS_PER_DAY:.3f} ({days} d {rest // 60:02d}:{rest % 60:02d})"
