"""The scenario settings: frozen dataclasses of SI floats (radians for angles), read from YAML.

These are *settings*, plain values a user wrote; `assemble.py` turns them into live objects.
Nothing here knows about YAML: the reader in `yaml_reader.py` builds them.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Literal

from liaison_cli.errors import Issue
from liaison_cli.frames import KeplerianElements, Primary
from liaison_cli.measurements.link_model import NoiseDistance, NoiseSource, RangingMethod
from liaison_cli.measurements.observables import Observable
from liaison_cli.measurements.radiometric import (
    LegCombination,
)
from liaison_cli.time import Epoch


@dataclass(frozen=True, slots=True, kw_only=True)
class CrtbpSettings:
    """``dynamics: {model: crtbp, ...}``: the CRTBP, with a preset's constants already resolved.

    One member of the ``dynamics`` tagged union (:data:`DynamicsSettings`): ``model`` is the
    tag, a key of ``assemble.DYNAMICS_BUILDERS``, and each model has its own keys.

    Parameters
    ----------
    model : str
        ``"crtbp"``.
    system : str | None
        The preset the constants came from (``"earth_moon"``), or None when all three were
        given explicitly.  Explicit keys override a preset's values.
    mass_ratio : float
        CRTBP ``mu = m2 / (m1 + m2)``, dimensionless, in (0, 0.5].
    length_unit_m, time_unit_s : float
        Canonical length (m) and time (s) units.
    """

    model: Literal["crtbp"]
    system: str | None
    mass_ratio: float
    length_unit_m: float
    time_unit_s: float


@dataclass(frozen=True, slots=True, kw_only=True)
class EphemerisSettings:
    """``dynamics: {model: ephemeris, ...}``: Earth, Moon and Sun point masses from a JPL
    ephemeris and cannonball solar radiation pressure (dynamics/ephemeris.py; read by
    scenario/ephemeris_reader.py, docs/design/ephemeris.md "Scenarios").

    Parameters
    ----------
    model : str
        ``"ephemeris"``.
    ephemeris : str
        ``de405`` (the paper's), ``de421``, or the path of an SPK kernel (``.bsp``) as written
        (relative to the scenario's folder).
    bodies : tuple[str, ...]
        The point masses: always ``("earth", "moon", "sun")`` (the kernel's).
    solar_radiation_pressure : bool
    shadow : str
        ``conical``, ``cylindrical`` or ``none``.
    gm_overrides_m3_s2 : tuple[tuple[str, float], ...]
        ``(body, GM m^3/s^2)`` replacing the ephemeris' own GMs.
    """

    model: Literal["ephemeris"]
    ephemeris: str = "de405"
    bodies: tuple[str, ...] = ("earth", "moon", "sun")
    solar_radiation_pressure: bool = True
    shadow: str = "conical"
    gm_overrides_m3_s2: tuple[tuple[str, float], ...] = ()


#: The ``dynamics:`` section, a union tagged by ``model``: each model has its settings class
#: here and its reader (yaml_reader.py, ephemeris_reader.py).
DynamicsSettings = CrtbpSettings | EphemerisSettings


@dataclass(frozen=True, slots=True, kw_only=True)
class SurfaceSettings:
    """A spacecraft's cannonball SRP properties (``mass_kg``, ``srp_area_m2``, ``reflectivity``
    keys of a spacecraft; the ephemeris model with SRP needs them)."""

    mass_kg: float
    srp_area_m2: float
    reflectivity: float


@dataclass(frozen=True, slots=True, kw_only=True)
class CartesianState:
    """An initial state given as a Cartesian state (m, m/s) relative to the Earth or the Moon,
    in the ephemeris' inertial axes (GCRF for the JPL DE files; ``frame: gcrf``), at the epoch.
    Only with ``dynamics.model: ephemeris``."""

    central_body: Primary
    state_si: tuple[float, float, float, float, float, float]
    frame: str = "gcrf"
    kind: ClassVar[str] = "cartesian"

    def describe(self) -> str:
        """Return a one-line description for tables."""
        return (
            f"Cartesian about the {self.central_body.value}, {self.frame.upper()} axes, m and m/s"
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class RotatingState:
    """An initial state given directly in the rotating frame, nondimensional, at t = 0.

    Parameters
    ----------
    state_rot_nd : tuple of 6 floats
        ``[x, y, z, vx, vy, vz]`` in CRTBP units.
    """

    state_rot_nd: tuple[float, float, float, float, float, float]
    kind: ClassVar[str] = "rotating_nd"

    def describe(self) -> str:
        """Return a one-line description for tables."""
        return "rotating frame, nondimensional"


@dataclass(frozen=True, slots=True, kw_only=True)
class KeplerianState:
    """An initial state given as classical elements about a primary, in its inertial frame.

    The primary-centred inertial frame is aligned with the rotating frame at t = 0 (the
    paper's "frames coincide at the initial time").  SI and radians; the YAML ``_deg`` keys
    are converted by the reader.

    Parameters
    ----------
    central_body : Primary
        The body the elements are about.
    semi_major_axis_m, eccentricity, inclination_rad, raan_rad, argument_of_periapsis_rad,
    true_anomaly_rad : float
        The elements (``0 <= eccentricity < 1``).
    gm_m3_s2 : float
        The GM used to turn the elements into a Cartesian state, m^3/s^2 (by default the
        DE405 GM of the central body, constants.py).
    """

    central_body: Primary
    semi_major_axis_m: float
    eccentricity: float
    inclination_rad: float
    raan_rad: float
    argument_of_periapsis_rad: float
    true_anomaly_rad: float
    gm_m3_s2: float
    kind: ClassVar[str] = "keplerian"

    @property
    def elements(self) -> KeplerianElements:
        """The elements as a :class:`~liaison_cli.frames.KeplerianElements`."""
        return KeplerianElements(
            semi_major_axis_m=self.semi_major_axis_m,
            eccentricity=self.eccentricity,
            inclination_rad=self.inclination_rad,
            raan_rad=self.raan_rad,
            argument_of_periapsis_rad=self.argument_of_periapsis_rad,
            true_anomaly_rad=self.true_anomaly_rad,
        )

    def describe(self) -> str:
        """Return a one-line description for tables."""
        return (
            f"Keplerian about the {self.central_body.value}: a = {self.semi_major_axis_m:.10g} m, "
            f"e = {self.eccentricity:g}, i = {math.degrees(self.inclination_rad):.10g} deg"
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class HaloState:
    """An initial state on a halo orbit, designed when the scenario is assembled.

    Parameters
    ----------
    point : {"L1", "L2"}
        The collinear Lagrange point the orbit is about.
    family : {"north", "south"}
        The branch of the family (the sign of the out-of-plane excursion at apoapsis).
    jacobi : float | None
        The Jacobi constant, nondimensional; exactly one of ``jacobi`` and ``z_amplitude_m``
        is set.
    z_amplitude_m : float | None
        The out-of-plane amplitude, m.
    """

    point: Literal["L1", "L2"]
    family: Literal["north", "south"]
    jacobi: float | None = None
    z_amplitude_m: float | None = None
    kind: ClassVar[str] = "halo"

    def describe(self) -> str:
        """Return a one-line description for tables."""
        size = (
            f"C = {self.jacobi:g}" if self.jacobi is not None else f"Az = {self.z_amplitude_m:g} m"
        )
        return f"halo about {self.point}, {self.family} family, {size}"


@dataclass(frozen=True, slots=True, kw_only=True)
class OemTrajectory:
    """A spacecraft's truth from a CCSDS OEM (``trajectory: {oem: FILE, object: NAME}``):
    the object's states interpolated as the OEM says and mapped to the dynamics' frame
    (scenario/oem_truth.py); its state at t = 0 is the initial state.

    Parameters
    ----------
    oem : str
        The file as written in the scenario (relative to the scenario's directory).
    object_name : str
        OBJECT_NAME of the segment.
    """

    oem: str
    object_name: str
    kind: ClassVar[str] = "oem"

    def describe(self) -> str:
        return f"OEM {self.oem}, object {self.object_name}"


InitialState = RotatingState | KeplerianState | HaloState | CartesianState | OemTrajectory


@dataclass(frozen=True, slots=True, kw_only=True)
class SpacecraftSettings:
    """One spacecraft: a unique name, how its initial state is given, and its SRP surface
    (None when the scenario gives none: needed by the ephemeris model with SRP only)."""

    name: str
    initial_state: InitialState
    surface: SurfaceSettings | None = None


# ---------------------------------------------------------------------------------------------
# Links (section `links:`; scenarios/README.md gives the schema and every default's source)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class LegSettings:
    """The link-budget parameters of one direction of a crosslink (paper Table radioparam rows).

    Parameters
    ----------
    carrier_hz : float
        Carrier frequency, Hz, > 0.
    tx_power_dbw : float
        Transmitter output power, dBW.
    tx_losses_db : float
        Transmit line losses, dB, >= 0.
    tx_gain_dbi : float
        Transmit antenna gain, dBi.
    polarisation_loss_db : float
        Polarisation mismatch loss, dB, >= 0.
    data_rate_bps : float
        Information bit rate, bit/s, > 0.
    required_eb_n0_db : float
        Eb/N0 needed for the target bit error rate, dB.
    rx_g_over_t_db_k : float
        Receiver G/T, dB/K.  The paper gives none; by default the reader uses the value that
        closes the paper's leg with its 3 dB margin at 89,000 km
        (link_budget.PAPER_UPLINK_RX_G_OVER_T_DB_K / PAPER_DOWNLINK_RX_G_OVER_T_DB_K).
    other_losses_db : float
        Further losses (pointing, receive line), dB, >= 0; 0 by default.
    """

    carrier_hz: float
    tx_power_dbw: float
    tx_losses_db: float
    tx_gain_dbi: float
    polarisation_loss_db: float
    data_rate_bps: float
    required_eb_n0_db: float
    rx_g_over_t_db_k: float
    other_losses_db: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class PnRangingSettings:
    """PN ranging parameters: the fields of
    :class:`~liaison_cli.measurements.error_models.PnRanging`.

    Units: ``range_clock_hz``, ``chip_rate_offset_hz`` and ``loop_bandwidth_hz`` in Hz, the
    ranging-clock-to-noise densities in dB-Hz at ``reference_distance_m`` (m),
    ``bias_integration_time_s`` in s (None: ``1 / loop_bandwidth_hz``), the legs' ranging
    power fractions in dB (<= 0).
    """

    range_clock_hz: float
    loop_bandwidth_hz: float
    uplink_ranging_to_noise_dbhz: float
    downlink_ranging_to_noise_dbhz: float
    reference_distance_m: float
    combination: LegCombination
    chip_rate_offset_hz: float
    bias_integration_time_s: float | None
    uplink_power_fraction_db: float
    downlink_power_fraction_db: float


@dataclass(frozen=True, slots=True, kw_only=True)
class TimeDerivedRangingSettings:
    """Time-derived ranging parameters; the fields of
    :class:`~liaison_cli.measurements.error_models.TimeDerivedRanging`.

    Units: ``correlator_time_s`` in s, symbol rates in symbol/s, ``Es/N0`` in dB at
    ``reference_distance_m`` (m), the legs' data power fractions in dB (<= 0).
    """

    correlator_time_s: float
    uplink_symbol_rate_sps: float
    downlink_symbol_rate_sps: float
    uplink_es_n0_db: float
    downlink_es_n0_db: float
    reference_distance_m: float
    combination: LegCombination
    uplink_power_fraction_db: float
    downlink_power_fraction_db: float


@dataclass(frozen=True, slots=True, kw_only=True)
class RangingSettings:
    """Which ranging method the range measurements use, and the parameters of both methods.

    Both parameter sets are kept so that ``liaison linkbudget`` can show both sigmas; only
    ``method``'s feeds the measurements.
    """

    method: RangingMethod
    pn: PnRangingSettings
    time_derived: TimeDerivedRangingSettings


@dataclass(frozen=True, slots=True, kw_only=True)
class DopplerSettings:
    """Two-way Doppler parameters; the fields of
    :class:`~liaison_cli.measurements.error_models.DopplerTracking` except the downlink carrier,
    which is the link's ``downlink.carrier_hz``.

    Units: ``count_time_s`` in s, ``uplink_loop_bandwidth_hz`` in Hz, the uplink ``P_C/N0`` in
    dB-Hz and the downlink loop SNR in dB at ``reference_distance_m`` (m), ``turnaround_ratio``
    dimensionless, the legs' carrier power fractions in dB (<= 0), ``downlink_loop_bandwidth_hz``
    in Hz.
    """

    count_time_s: float
    uplink_carrier_to_noise_dbhz: float
    uplink_loop_bandwidth_hz: float
    downlink_loop_snr_db: float
    reference_distance_m: float
    turnaround_ratio: float
    combination: LegCombination
    uplink_power_fraction_db: float
    downlink_power_fraction_db: float
    downlink_loop_bandwidth_hz: float


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkSettings:
    """One two-way crosslink between two spacecraft of the scenario.

    Parameters
    ----------
    name : str
        Unique label; ``"<initiator>-<transponder>"`` by default.
    initiator : str
        The spacecraft that transmits the uplink and receives the downlink: the two-way
        measurement is formed there.
    transponder : str
        The spacecraft that receives the uplink and turns it around as the downlink.
    uplink, downlink : LegSettings | None
        Initiator -> transponder and transponder -> initiator budgets; None (both) when every
        measured observable has a given sigma.
    ranging : RangingSettings
        Range error models.
    doppler : DopplerSettings
        Range-rate error model.
    measurements : tuple of Observable
        Observables the link produces, in file order, without repeats.
    cadence_s : float
        Time between measurements, s (60 s by default; the paper states none).
    light_time : bool
        Light-time corrected two-way range (range only); False, the paper's instantaneous
        range, by default.
    noise_distance : NoiseDistance
        Where derived sigmas are evaluated: the arc's largest distance (the paper's approach)
        or each measurement's own distance.
    sigma_range_m, sigma_range_rate_m_s : float | None
        Given sigmas (m, m/s) that replace the derived ones; None keeps the derived one.
    bias_range_m, bias_range_rate_m_s : float
        Constant additive measurement biases, m and m/s (0 by default).
    clock_offset_s, clock_drift_s_per_s : float
        Relative clock error of the link's two ends at the epoch, s, and its rate, s/s (0 by
        given, each 0 if omitted; None: no ``clock``, no clock parameters): adds ``c (offset +
        drift t)`` to the ranges and ``c drift`` to the range-rates
        (campaign.setup.CampaignClock).
    tracking_windows_s : tuple of (start_s, stop_s)
        Times the link may measure, s since the epoch; empty means always.
    occultation_bodies : tuple[Primary, ...]
        Bodies whose spheres (constants.RADIUS_*_M) block the line of sight.
    min_margin_db : float | None
        The link measures only while both legs' margins are at least this, dB (0 by default);
        None measures whatever the margin. No effect without a budget.
    noise_from : NoiseSource
        Derived sigmas from the error models' reference-distance SNRs (default; the budget must
        agree with them within 0.1 dB) or from the legs' budgets.
    """

    name: str
    initiator: str
    transponder: str
    uplink: LegSettings | None
    downlink: LegSettings | None
    ranging: RangingSettings
    doppler: DopplerSettings
    measurements: tuple[Observable, ...]
    cadence_s: float
    light_time: bool
    noise_distance: NoiseDistance
    sigma_range_m: float | None
    sigma_range_rate_m_s: float | None
    bias_range_m: float
    bias_range_rate_m_s: float
    tracking_windows_s: tuple[tuple[float, float], ...]
    occultation_bodies: tuple[Primary, ...]
    clock_offset_s: float | None = None  # None: no clock model
    clock_drift_s_per_s: float | None = None
    min_margin_db: float | None = 0.0
    noise_from: NoiseSource = NoiseSource.REFERENCE


@dataclass(frozen=True, slots=True, kw_only=True)
class RawSection:
    """A top-level section reserved for a later owner, kept as plain data, not yet validated.

    Parameters
    ----------
    name : str
        The section's key, e.g. ``"filter"``.
    value : Any
        Plain Python data (dict, list, str, int, float, bool, None) as read, with the reader's
        quirk guards applied (``1e-3`` is a float; duplicate keys were refused).
    lines : Mapping[str, int]
        1-based line of every key path inside the section, e.g. ``{"filter.type": 12}``,
        so that its owner can raise :class:`~liaison_cli.errors.Issue`s with places.
    file : str
        The file the section came from.
    """

    name: str
    value: Any
    lines: Mapping[str, int]
    file: str

    def line(self, key_path: str) -> int | None:
        """Return the line of ``key_path``, or of its nearest ancestor that has one."""
        return nearest_line(self.lines, key_path)


def nearest_line(lines: Mapping[str, int], key_path: str) -> int | None:
    """Return ``lines[key_path]``, or the line of the nearest ancestor path present.

    ``spacecraft[1].initial_state.eccentricity`` falls back to
    ``spacecraft[1].initial_state``, then ``spacecraft[1]``, then ``spacecraft``.
    """
    while key_path and key_path not in lines:
        key_path = key_path[: max(key_path.rfind("."), key_path.rfind("["), 0)]
    return lines.get(key_path)


# --------------------------------------------------------------------------------------------
# Campaign sections: filter, bias, monte_carlo, output (scenario/campaign_reader.py)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class FilterSectionSettings:
    """``filter:``: a-priori 1-sigma, process noise, integration and divergence settings."""

    position_sigma_m: float = 1000.0
    velocity_sigma_m_s: float = 0.01
    process_noise_form: str = "paper"  # "paper" (sigma_m_s2) | "continuous" (psd_m2_s3)
    process_noise: float = 0.0
    substeps: int = 1
    residual_limit_sigma: float = 1000.0
    residual_edit_sigma: float | None = None  # None: campaigns do not edit; estimate: 5
    #: ``filter.dynamics``: how the filter's ephemeris model differs from the truth's, as
    #: ``(key, value)``: ``solar_radiation_pressure`` (bool), ``shadow`` (str),
    #: ``reflectivity_scale`` (float, the filter's Cr over the true one). Empty: the truth's.
    dynamics_overrides: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True, slots=True, kw_only=True)
class BiasSectionSettings:
    """``bias:``: the filter's strategy for the links' constant biases and clock errors, and
    their a-priori sigmas (not from the paper: our defaults; the paper's bias is 10 m)."""

    strategy: str = "neglected"  # neglected | estimated | considered
    sigma_range_m: float = 10.0
    sigma_range_rate_m_s: float = 1e-4
    realisation: str = "fixed"  # fixed | gaussian (biases and clocks)
    clock_strategy: str | None = None  # None: the same as `strategy`
    clock_realisation: str | None = None  # None: the same as `realisation`
    sigma_clock_offset_s: float = 1e-7  # 30 m of range
    sigma_clock_drift_s_per_s: float = 1e-12  # 0.3 mm/s of range-rate


@dataclass(frozen=True, slots=True, kw_only=True)
class MonteCarloSectionSettings:
    """``monte_carlo:``: number of runs, seed, initial estimate error (Gaussian, per axis)."""

    runs: int = 100
    seed: int = 20221213
    initial_position_error_m: float = 500.0
    initial_velocity_error_m_s: float = 1e-3


@dataclass(frozen=True, slots=True, kw_only=True)
class OutputSectionSettings:
    """``output:``: statistics window, requirement, and what the results file stores."""

    after_day: float | None = None  # None: DEFAULT_AFTER_DAY, or half the arc if shorter
    requirement_position_m: float | None = 1000.0
    requirement_velocity_m_s: float | None = 0.01
    requirement_spacecraft: tuple[str, ...] | None = None  # None: every spacecraft
    store_every_s: float = 1800.0


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignSettings:
    """The four campaign sections together (each with its defaults when absent)."""

    filter: FilterSectionSettings = FilterSectionSettings()
    bias: BiasSectionSettings = BiasSectionSettings()
    monte_carlo: MonteCarloSectionSettings = MonteCarloSectionSettings()
    output: OutputSectionSettings = OutputSectionSettings()


@dataclass(frozen=True, slots=True, kw_only=True)
class ObservabilitySectionSettings:
    """``observability:``: options of ``liaison observability`` (docs/design/observability.md).

    Parameters
    ----------
    normalisation : str
        Scaling of the Gramian metrics, an ``analysis.observability.Normalisation`` value.
    window_s, window_step_s : float
        Sliding-window length and spacing of the window starts, s.
    tracking_budget_s : float | None
        Tracking time per day of the recommended windows, s; None for no plan.
    tracking_step_s : float
        Spacing of the candidate window starts, s.
    crlb_prior : str
        ``filter`` (the filter's a-priori covariance) or ``monte_carlo`` (the initial-error
        distribution): where the bound and the effectiveness start.
    """

    normalisation: str = "nondimensional"
    window_s: float = 86_400.0
    window_step_s: float = 3_600.0
    tracking_budget_s: float | None = 14_400.0
    tracking_step_s: float = 600.0
    crlb_prior: str = "filter"


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    """A validated scenario: what to simulate, in SI units, plus its provenance.

    Parameters
    ----------
    name : str
        A label for tables and result files.
    source : str
        What error messages call the input: the path as given, or a label such as
        ``<string>``.
    source_path : Path | None
        The file it was read from (None when read from a string).
    source_text : str
        The YAML text as given, for provenance in result files.
    epoch_tdb : str | None
        The initial epoch as written under ``epoch_tdb`` (ISO 8601, TDB), or None.
    duration_s : float
        Simulated span from t = 0, s.
    dynamics : DynamicsSettings
        The dynamical system.
    spacecraft : tuple[SpacecraftSettings, ...]
        The spacecraft, in file order, with unique names.
    links : tuple[LinkSettings, ...]
        The crosslinks, in file order, with unique names (empty without a ``links:`` section).
    campaign : CampaignSettings
        The ``filter``, ``bias``, ``monte_carlo`` and ``output`` sections (defaults if absent).
    observability : ObservabilitySectionSettings
        The ``observability`` section (defaults if absent).
    sections : Mapping[str, RawSection]
        The reserved sections present in the file (``filter``, ``monte_carlo``, ...), by name.
    lines : Mapping[str, int]
        1-based line of every key path of the file, so that later stages (``assemble``) can
        report a problem at its place with :meth:`issue`.
    epoch_utc : str | None
        The initial epoch as written under ``epoch_utc`` (ISO 8601, UTC), or None.
    epoch : Epoch | None
        ``t = 0`` as an instant (liaison_cli/time.py), from ``epoch_utc`` or ``epoch_tdb``
        (a scenario gives at most one); None without either. The CRTBP does not depend on it;
        results files and exports carry it.
    fingerprint : str
        SHA-256 (hex) of the scenario's content: the YAML data with its keys sorted, so that
        comments, layout and key order do not change it (:func:`scenario_fingerprint`). A results
        file records it, so that an observability study of one scenario is not merged into the
        results of another.
    """

    name: str
    source: str
    source_path: Path | None
    source_text: str
    epoch_tdb: str | None
    duration_s: float
    dynamics: DynamicsSettings
    spacecraft: tuple[SpacecraftSettings, ...]
    sections: Mapping[str, RawSection]
    lines: Mapping[str, int]
    links: tuple[LinkSettings, ...] = ()
    campaign: CampaignSettings = CampaignSettings()
    observability: ObservabilitySectionSettings = ObservabilitySectionSettings()
    epoch_utc: str | None = None
    epoch: Epoch | None = None
    fingerprint: str = ""

    def issue(self, key_path: str, expected: str, got: str, hint: str | None = None) -> Issue:
        """Return an :class:`~liaison_cli.errors.Issue` at ``key_path`` of this scenario's file."""
        return Issue(key_path, expected, got, nearest_line(self.lines, key_path), self.source, hint)


def scenario_fingerprint(data: Any) -> str:
    """Return the SHA-256 (hex) of a scenario's plain data (what the YAML file holds), keys
    sorted: the same for two files that differ only by comments, layout or key order."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str, allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
