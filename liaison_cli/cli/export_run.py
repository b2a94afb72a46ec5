"""One run of a results file as message text: the truth or estimate OEM, the measurements' TDM
and the initial estimate's OPMs (`liaison export`).

The states of a results file are those of its dynamics' frame (``truth/states`` attribute
``frame``; the CRTBP's: Earth-Moon rotating, barycentric, m and m/s); cli/navdata.py maps them
to EME2000. docs/design/ccsds.md, "Export".
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from liaison_cli.campaign.inputs import draw_runs, prepare_shared
from liaison_cli.ccsds import write_oem, write_opm, write_tdm
from liaison_cli.ccsds.export import oem_from_states, tdm_from_measurements
from liaison_cli.ccsds.opm import Opm
from liaison_cli.cli.navdata import (
    ExportError,
    StateFrame,
    header,
    interpolation_warnings,
    message_epochs,
    sample_times,
    split_comment,
)
from liaison_cli.dynamics.fleet import propagate_fleet
from liaison_cli.results.campaign_file import StoredCampaign, read_campaign
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble, assemble_campaign
from liaison_cli.time import Epoch

#: Significant bits of the stored float32 errors are at least this (results/io.py keeps 16):
#: the redrawn initial estimate must agree with the stored one to 2**-15 of the error.
_STORED_ERROR_RTOL = 2.0**-15


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class RunExport:
    """One run of a results file, ready to export.

    Attributes
    ----------
    path : Path
        The results file.
    run : int
        The run.
    stored : StoredCampaign
        The file read back.
    frame : StateFrame
        How its states map to EME2000 (needs the calendar epoch).
    warnings : list of str
        What the export could not carry exactly, for the command to print.
    """

    path: Path
    run: int
    stored: StoredCampaign
    frame: StateFrame
    warnings: list[str] = dataclasses.field(default_factory=list)

    @property
    def spacecraft(self) -> tuple[str, ...]:
        return tuple(self.stored.result.spacecraft)


def read_run(path: Path, run: int) -> RunExport:
    """Read ``path`` and check that run ``run`` exists and that its states can be mapped.

    Raises
    ------
    ResultsFileError
        When the file is not a readable liaison results file.
    ExportError
        For a run that does not exist.
    FrameMappingError
        Without a calendar epoch (the message says to add ``epoch_utc``), or states in a
        frame with no EME2000 mapping.
    """
    stored = read_campaign(path)
    n_runs = stored.result.n_runs
    if not 0 <= run < n_runs:
        raise ExportError(f"{path}: --run {run}: the file holds runs 0 to {n_runs - 1}")
    reference = stored.state_reference
    epoch = None if reference.epoch_tdb_jd is None else Epoch.from_tdb_jd(*reference.epoch_tdb_jd)
    system = stored.resolved_parameters.get("system") or {}
    frame = StateFrame.of(
        reference.frame,
        epoch,
        system,
        where=str(path),
        ephemeris=str(system.get("ephemeris", "de405")),
    )
    return RunExport(path=Path(path), run=run, stored=stored, frame=frame)


def _method_comments(export: RunExport, what: str) -> tuple[str, ...]:
    reference = export.stored.state_reference
    return (
        what,
        f"from {export.path.name}, run {export.run}, "
        f"scenario '{export.stored.result.scenario_name}'",
        f"t = 0 at {reference.epoch}",
        *split_comment(export.frame.method),
    )


#: A re-propagated truth must meet the stored one this closely (m) at the stored epochs.
_REPROPAGATION_TOLERANCE_M = 1e-3


def finer_truth(export: RunExport, step_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(t_s (T,), states (n_sc, T, 6))``: the truth every ``step_s`` over the stored
    arc, propagated again from the stored truth at ``t = 0`` with the scenario's truth
    dynamics (the scenario text in the file), and checked against the stored truth at the
    stored epochs.

    Raises
    ------
    ExportError
        When the propagation does not reproduce the stored truth (to 1 mm).
    """
    result = export.stored.result
    stored_t = np.asarray(result.t_s, dtype=float)
    truth = np.asarray(result.truth_states, dtype=float)
    scenario = load_scenario_text(
        export.stored.scenario_text, source=f"{export.path}:scenario/text"
    )
    dynamics = assemble(scenario).dynamics
    t_s = sample_times(float(stored_t[-1]), step_s)
    grid = np.union1d(t_s, stored_t)
    states = propagate_fleet(dynamics, truth[:, 0], grid).states  # (n_sc, len(grid), 6)
    miss = np.abs(states[:, np.searchsorted(grid, stored_t), :3] - truth[:, :, :3]).max()
    if not miss <= _REPROPAGATION_TOLERANCE_M:
        raise ExportError(
            f"{export.path}: the truth propagated again from t = 0 with the file's scenario "
            f"misses the stored truth by {miss:.3g} m (more than 1 mm): the file was written "
            "by another version of liaison? Export without --step (the stored epochs)"
        )
    return t_s, states[:, np.searchsorted(grid, t_s)]


def run_oem(
    export: RunExport, *, time_system: str, estimate: bool, step_s: float | None = None
) -> tuple[str, str]:
    """Return the OEM text of the run's truth (or estimate and covariance) and a summary;
    ``step_s``: the truth propagated again every ``step_s`` (:func:`finer_truth`) instead of
    the stored epochs."""
    result = export.stored.result
    t_s = np.asarray(result.t_s, dtype=float)
    truth = np.asarray(result.truth_states, dtype=float)  # (n_sc, T, 6)
    if step_s is not None and not estimate:
        t_s, truth = finer_truth(export, step_s)
    n_sc = truth.shape[0]
    covariances = None
    if estimate:
        if result.status[export.run] != 0:
            raise ExportError(
                f"{export.path}: run {export.run} diverged (runs/status "
                f"{int(result.status[export.run])}): it has no estimate to export; choose "
                "another --run"
            )
        errors = np.asarray(result.errors[export.run], dtype=float)[:, : 6 * n_sc]  # (T, 6n)
        states = truth + errors.reshape(t_s.shape[0], n_sc, 6).transpose(1, 0, 2)
        covariances = _run_covariances(export, n_sc)
        what = "filter estimate (truth + stored estimation error) with its covariance"
    else:
        states = truth
        what = "truth (reference trajectory)"
    mapped = np.stack([export.frame.to_eme2000(states[k], t_s) for k in range(n_sc)])
    if covariances is not None:
        covariances = np.stack(
            [
                export.frame.covariance_to_eme2000(covariances[k], states[k], t_s)
                for k in range(n_sc)
            ]
        )
    export.warnings.extend(
        interpolation_warnings(
            t_s,
            export.spacecraft,
            mapped,
            "the file stores states every output.store_every_s: export the truth with --step "
            "60s, or run the scenario with output.store_every_s: 60",
        )
    )
    epochs = message_epochs(export.frame.epoch, t_s, time_system)
    oem = oem_from_states(
        header=header(),
        epoch=epochs[0],
        t_s=t_s,
        names=export.spacecraft,
        states_si=mapped,
        center_name="EARTH",
        ref_frame="EME2000",
        covariances_si=covariances,
        comments=_method_comments(export, what),
        sample_epochs=epochs,
    )
    summary = (
        f"OEM 2.0, {what}, {n_sc} segment{'s' if n_sc != 1 else ''} "
        f"({', '.join(export.spacecraft)}), {t_s.shape[0]} states each, EME2000, "
        f"TIME_SYSTEM {time_system}"
    )
    return write_oem(oem), summary


def _run_covariances(export: RunExport, n_sc: int) -> np.ndarray:
    """``(n_sc, T, 6, 6)`` each spacecraft's filter covariance at the stored epochs (SI, the
    states' frame): the full covariance when the file holds it, else the diagonal of the
    stored 1-sigmas (with a warning: the correlations are not in the file)."""
    stored, run = export.stored, export.run
    if stored.full_covariance is not None:
        P = np.asarray(stored.full_covariance[run], dtype=float)  # (T, n, n)
        return np.stack([P[:, 6 * k : 6 * k + 6, 6 * k : 6 * k + 6] for k in range(n_sc)])
    export.warnings.append(
        f"{export.path} holds no full filter covariance (estimation/covariance), only its "
        "1-sigmas: the OEM covariance is their diagonal in the filter's frame, rotated to "
        "EME2000 (the filter's correlations are not carried)"
    )
    sigma = np.asarray(stored.result.sigmas[run], dtype=float)[:, : 6 * n_sc]  # (T, 6n)
    diagonal = sigma.reshape(sigma.shape[0], n_sc, 6).transpose(1, 0, 2) ** 2
    return np.einsum("kti,ij->ktij", diagonal, np.eye(6))


def run_tdm(export: RunExport, *, time_system: str) -> tuple[str, str]:
    """Return the TDM text of the run's simulated measurements and a summary."""
    result = export.stored.result
    if result.measurement_values is None:
        raise ExportError(
            f"{export.path}: the file holds no measurement values (measurements/values: a "
            "results file of format 1); run the scenario again with this liaison to export them"
        )
    links = {
        link["name"]: (link["initiator"], link["transponder"])
        for link in export.stored.resolved_parameters.get("links", ())
    }
    t_s = np.asarray(result.measurement_t_s, dtype=float)
    epochs = message_epochs(export.frame.epoch, t_s, time_system)
    try:
        tdm = tdm_from_measurements(
            header=header(
                (
                    f"from {export.path.name}, run {export.run}, scenario "
                    f"'{result.scenario_name}'; t = 0 at {export.stored.state_reference.epoch}",
                )
            ),
            epoch=epochs[0],
            t_s=t_s,
            observable_names=result.observable_names,
            values=np.asarray(result.measurement_values[export.run], dtype=float),
            sigmas=np.asarray(result.measurement_sigma, dtype=float),
            links=links,
            sample_epochs=epochs,
        )
    except ValueError as exc:  # an observable a TDM cannot carry, or none measured
        raise ExportError(f"{export.path}: cannot write a TDM: {exc}") from None
    records = sum(
        (0 if s.range_m is None else len(s.range_m))
        + (0 if s.range_rate_m_s is None else len(s.range_rate_m_s))
        for s in tdm.segments
    )
    summary = (
        f"TDM 2.0, run {export.run}'s measurements, {len(tdm.segments)} segment"
        f"{'s' if len(tdm.segments) != 1 else ''} ({', '.join(links)}), {records} records, "
        f"TIME_SYSTEM {time_system}"
    )
    return write_tdm(tdm), summary


def opm_paths(path: Path, spacecraft: tuple[str, ...]) -> list[Path]:
    """The OPM file of each spacecraft: ``path`` for one, ``<stem>_<name><suffix>`` for more."""
    path = Path(path)
    if len(spacecraft) == 1:
        return [path]
    return [path.with_name(f"{path.stem}_{name}{path.suffix}") for name in spacecraft]


def initial_estimates(export: RunExport) -> tuple[np.ndarray, np.ndarray]:
    """Return the run's initial estimate ``(n_sc, 6)`` and a-priori covariance
    ``(n_sc, 6, 6)`` (SI, the states' frame), drawn again from the scenario text in the
    file and its seed (campaign/inputs.draw_runs: a run's draws are its own), exactly.

    Raises
    ------
    ExportError
        When the redrawn estimate disagrees with the stored estimation error at ``t = 0``
        (the scenario text or the software changed what a run draws).
    """
    stored, run = export.stored, export.run
    scenario = load_scenario_text(stored.scenario_text, source=f"{export.path}:scenario/text")
    setup, _ = assemble_campaign(scenario)
    shared = prepare_shared(setup, seed=stored.result.seed)
    drawn = draw_runs(setup, shared, run, run + 1)
    n_sc = len(setup.spacecraft)
    x0 = drawn.x0[0, : 6 * n_sc].reshape(n_sc, 6)
    P0 = drawn.P0[: 6 * n_sc, : 6 * n_sc]
    truth0 = np.asarray(stored.result.truth_states, dtype=float)[:, 0]
    error0 = np.asarray(stored.result.errors[run, 0, : 6 * n_sc], dtype=float).reshape(n_sc, 6)
    scale = np.abs(error0) + np.sqrt(np.diag(P0)).reshape(n_sc, 6) * 1e-9
    if not np.all(np.abs(x0 - truth0 - error0) <= _STORED_ERROR_RTOL * scale):
        raise ExportError(
            f"{export.path}: run {run}'s initial estimate drawn again from the scenario in the "
            "file does not match its stored estimation error at t = 0 (the file was written by "
            "another version of liaison?); cannot export the initial estimate"
        )
    off_diagonal = P0.copy()
    for k in range(n_sc):
        off_diagonal[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = 0.0
    if np.any(off_diagonal != 0.0):
        export.warnings.append(
            "the a-priori covariance correlates the spacecraft; each OPM carries its own 6x6 "
            "block only"
        )
    return x0, np.stack([P0[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] for k in range(n_sc)])


def initial_estimate_opms(export: RunExport, *, time_system: str) -> list[tuple[str, str]]:
    """Return the OPM text and a summary of each spacecraft's initial estimate and a-priori
    covariance at ``t = 0``, EME2000."""
    x0, P0 = initial_estimates(export)
    t0 = np.zeros(x0.shape[0])
    mapped = export.frame.to_eme2000(x0, t0)
    covariances = export.frame.covariance_to_eme2000(P0, x0, t0)
    epoch = message_epochs(export.frame.epoch, [0.0], time_system)
    out = []
    for k, name in enumerate(export.spacecraft):
        opm = Opm(
            header=header(),
            object_name=name,
            object_id=name,
            center_name="EARTH",
            ref_frame="EME2000",
            epoch=epoch,
            state_si=mapped[k],
            covariance_si=covariances[k],
            cov_ref_frame="EME2000",
            comments=_method_comments(
                export, f"initial estimate of {name} (the filter's a priori)"
            ),
        )
        out.append(
            (write_opm(opm), f"OPM 2.0, {name}'s initial estimate and a-priori covariance at t = 0")
        )
    return out
