# The founding paper's high-fidelity case, Figure HFMres: Turan, Speretta & Gill (2022),
# section "Simulation setup": "N-body orbital dynamics based on the JPL DE405 ephemeris model
# ... Earth, Moon, and Sun are treated as point masses ... SRP areas are set to 3 m^2 and
# 0.41 m^2, and reflectivities are set to 1.8 and 1.08, for LPF and LUMIO", start "18 April
# 2024, 21:00:00 UTC", 14 days, time-derived ranging ("The other settings for the
# high-fidelity analysis are the same": the link, filter and Monte Carlo of time_derived.yaml).
# This file: ephemeris.yaml with PN ranging (baseline.yaml's link: `ranging.method: pn`, the
# uplink's 3 dBW), the HFMres dynamics with the paper's conventional ranging.
# Units: SI, angles in degrees where the key says _deg.  States are Earth-centred with the
# ephemeris' axes (DE405 is ICRF-aligned: GCRF; docs/design/ephemeris.md, "Frame").
name: paper-ephemeris-pn

# liaison converts it to TDB with ERFA (TAI - UTC = 37 s, TT - TAI = 32.184 s, TDB - TT =
# +1.59 ms): 2024-04-18T21:01:09.186 TDB.
epoch_utc: 2024-04-18T21:00:00

duration_s: 1209600.0          # 14 days (paper: "The simulation duration is set to be 14 days")

dynamics:
  model: ephemeris
  ephemeris: de405             # the paper's ephemeris (the de405 package); GMs from its header
  bodies: [earth, moon, sun]   # point masses, with the third-body indirect terms
  solar_radiation_pressure: true   # cannonball, P0 = 4.56e-6 N/m^2 at 1 AU
  shadow: conical              # the Earth's and the Moon's (the paper does not say; LPF
                               # crosses the Moon's penumbra every orbit)

spacecraft:
  # LUMIO: the paper's "quasi-halo orbit at EML2 with a Jacobi energy of C_j = 3.09".  The
  # southern CRTBP halo of C = 3.09 mapped to the epoch through the instantaneous Earth-Moon
  # frame and corrected by multiple shooting in this model (DE405, SRP with LUMIO's surface,
  # conical shadow) over 60 days, 35 patch points: 4 Newton steps, continuity residuals
  # 1.0 cm and 1.1e-7 m/s; the first patch state below (GCRF, m and m/s).  Produced by
  #   python -c "from liaison_cli.time import Epoch; from liaison_cli.dynamics.crtbp import
  #   CrtbpSystem; from liaison_cli.dynamics.ephemeris import EphemerisSystem,
  #   SpacecraftSurface; from liaison_cli.dynamics.halo import design_halo; from
  #   liaison_cli.dynamics.quasi_halo import correct_quasi_halo, quasi_halo_guess;
  #   c = CrtbpSystem.earth_moon(); h = design_halo(c, point='L2', family='south',
  #   jacobi=3.09); s = EphemerisSystem.create('de405',
  #   epoch_tdb_jd=Epoch.from_utc('2024-04-18T21:00:00').tdb_jd, span_s=(0, 60 * 86400.0),
  #   solar_radiation_pressure=True, shadow='conical', spacecraft=SpacecraftSurface(
  #   reflectivity=1.08, area_m2=0.41, mass_kg=22.0)); t, g = quasi_halo_guess(s, c, h,
  #   days=60.0, patches_per_revolution=8); print(correct_quasi_halo(s, t, g).states_m[0])"
  # (`type: halo` here would run the same correction over the scenario's arc at assembly.)
  - name: LUMIO
    mass_kg: 22.0              # not in the paper: a 12U CubeSat of "approximately 20 kg"
                               # (eoPortal 2019, LUMIO Phase 0 design); issue 12 takes 22 kg
    srp_area_m2: 0.41          # paper
    reflectivity: 1.08         # paper
    initial_state:
      type: cartesian
      central_body: earth
      frame: gcrf
      state: [-420783465.76677805, 212879730.6137219, 71569131.53258225,
              -440.2025604347817, -733.8576774735877, -370.65436849002543]

  # LPF: paper Table LPF, elements in Moon-centred inertial (MCI) about the DE405 Moon at the
  # epoch, read in the ephemeris' axes (the paper's "ECI J2000"; EME2000 differs from GCRF by
  # the 20 mas frame bias, far below the table's own rounding: 0.005 deg of RAAN is 18 arcsec).
  - name: LPF
    mass_kg: 280.0             # not in the paper: Lunar Pathfinder, about 280 kg (SSTL's
                               # announcement, February 2020)
    srp_area_m2: 3.0           # paper
    reflectivity: 1.8          # paper
    initial_state:
      type: keplerian
      central_body: moon
      semi_major_axis_m: 5737.4e3
      eccentricity: 0.61
      inclination_deg: 57.83
      raan_deg: 61.55
      argument_of_periapsis_deg: 90.0
      true_anomaly_deg: 0.0

links:
  # The LUMIO-LPF inter-satellite link of paper Table radioparam ("Assumptions for LUMIO"; the
  # budget is for the maximum distance, 89,000 km).  LPF, the relay, starts each two-way
  # measurement: it transmits the uplink (Table "Uplink" column, 2100 MHz, 23.6 dBi), LUMIO
  # turns it around, and LPF receives the downlink (Table "Downlink" column, 2200 MHz).
  - name: LUMIO-LPF
    initiator: LPF
    transponder: LUMIO
    uplink:                          # LPF -> LUMIO
      carrier_hz: 2100.0e6
      tx_power_dbw: 3.0
      tx_losses_db: 1.0
      tx_gain_dbi: 23.6
      polarisation_loss_db: 0.5
      data_rate_bps: 500.0
      required_eb_n0_db: 2.5
      # rx_g_over_t_db_k: not in the paper; the default, -23.33 dB/K, closes this leg with the
      # Table's 3 dB margin at 89,000 km (docs/design/link-budget.md).
    downlink:                        # LUMIO -> LPF
      carrier_hz: 2200.0e6
      tx_power_dbw: 3.0
      tx_losses_db: 1.0
      tx_gain_dbi: 6.5
      polarisation_loss_db: 0.5
      data_rate_bps: 4000.0
      required_eb_n0_db: 2.5
      # rx_g_over_t_db_k: default +3.21 dB/K, derived likewise.
    ranging:
      method: pn                     # the paper's "conventional" case: 2.98 m at 89,000 km
      pn:                            # Table radioparam; T2B code, chip rate 2 f_rc
        range_clock_hz: 1.0e6
        loop_bandwidth_hz: 1.0
        uplink_ranging_to_noise_dbhz: 25.0
        downlink_ranging_to_noise_dbhz: 25.0
        reference_distance_m: 89000.0e3
        chip_rate_offset_hz: 100.0
        combination: rss             # sqrt(u^2 + d^2) gives the Table's 2.98 m
      time_derived:                  # Table radioparam: 102.44 m at 89,000 km
        correlator_time_s: 0.5
        uplink_symbol_rate_sps: 2700.0
        downlink_symbol_rate_sps: 4000.0
        uplink_es_n0_db: -1.0
        downlink_es_n0_db: -1.0
        reference_distance_m: 89000.0e3
        combination: rms             # sqrt((u^2 + d^2) / 2) gives the Table's 102.44 m
    doppler:                         # eq. (rvsigma): 0.97 mm/s at 89,000 km
      count_time_s: 1.0              # not in the paper: our choice
      downlink_loop_snr_db: 30.8     # not in the paper: fitted to the Table's 0.97 mm/s
      uplink_carrier_to_noise_dbhz: 25.0
      uplink_loop_bandwidth_hz: 1.0
      turnaround_ratio: 1.0
      reference_distance_m: 89000.0e3
    measurements: [range]
    cadence_s: 60.0                  # the paper states none
    sigma: {noise_distance: worst_case}   # the paper's approach: the budget at the largest distance
    # No `bias:` here.  The paper's simulations add a 10 m systematic range bias (Table
    # tablefilterparam); `bias: {range_m: 10.0}` would add it to these measurements.

# -- the navigation campaign (paper section "Simulation setup", Table tablefilterparam) --------
filter:
  a_priori_sigma: {position_m: 1000.0, velocity_m_s: 0.01}   # 1 km and 1 cm/s per axis
  # State noise compensation, paper's Q_m form (Hill 2008). The paper gives no sigma. The
  # truth has no dynamics error (paper: "there is no error in the dynamics"), so Q = 0 is the
  # consistent choice; paper_process_noise.yaml shows the paper-like conservative filter.
  process_noise: {form: paper, sigma_m_s2: 0.0}
  # Four 8th-order DOP853 steps of 15 s per 60 s interval, not one: at 3 m ranging LPF's
  # converged 1-sigma (0.06 mm/s) is small enough that one 60 s step across a shadow edge
  # (where the conical shadow's derivative jumps) is visibly off: NEES after day 6 41.5 with
  # 1 substep, 12.65 with 2, 11.72 with 4 (bounds 11.06-12.98; docs/design/ephemeris.md,
  # "Shadow edges"); the campaign takes twice the time (23 s against 11.5 s). ephemeris.yaml's
  # 100 m ranging needs only 1.
  substeps: 4
bias:
  strategy: neglected               # no bias in the measurements of the baseline
monte_carlo:
  runs: 100                         # "100-execution Monte-Carlo simulation"
  seed: 20221213
  initial_error: {position_m: 500.0, velocity_m_s: 0.001}   # Gaussian, 1 sigma per axis
output:
  after_day: 6                      # Table MCtable: "values in parenthesis ... after day 6"
  requirement: {position_m: 1000.0, velocity_m_s: 0.01, spacecraft: [LUMIO]}
  store_every_s: 1800.0             # per-run series in the results file every 30 min
