# validate accepts; run exits 2: the link never closes (no measurement)
# liaison run run_link_never_closes.yaml --runs 2 --no-plots -o r.h5
name: "paper-baseline"
epoch_tdb: "2024-04-18T21:01:09.184"
duration_s: 14400.0
dynamics:
  model: "crtbp"
  system: "earth_moon"
spacecraft:
  -
    name: "LUMIO"
    initial_state:
      type: "rotating_nd"
      state:
        - 1.1473302
        - 0.0
        - -0.15142308
        - 0.0
        - -0.21994554
        - 0.0
  -
    name: "LPF"
    initial_state:
      type: "keplerian"
      central_body: "moon"
      semi_major_axis_m: 5737400.0
      eccentricity: 0.61
      inclination_deg: 57.83
      raan_deg: 61.55
      argument_of_periapsis_deg: 90.0
      true_anomaly_deg: 0.0
links:
  -
    name: "LUMIO-LPF"
    initiator: "LPF"
    transponder: "LUMIO"
    uplink:
      carrier_hz: 2100000000.0
      tx_power_dbw: 3.0
      tx_losses_db: 1.0
      tx_gain_dbi: 1
      polarisation_loss_db: 0.5
      data_rate_bps: 500.0
      required_eb_n0_db: 2.5
    downlink:
      carrier_hz: 2200000000.0
      tx_power_dbw: 3.0
      tx_losses_db: 1.0
      tx_gain_dbi: 6.5
      polarisation_loss_db: 0.5
      data_rate_bps: 4000.0
      required_eb_n0_db: 2.5
    ranging:
      method: "pn"
      pn:
        range_clock_hz: 1000000.0
        loop_bandwidth_hz: 1.0
        uplink_ranging_to_noise_dbhz: 25.0
        downlink_ranging_to_noise_dbhz: 25.0
        reference_distance_m: 89000000.0
        chip_rate_offset_hz: 100.0
        combination: "rss"
      time_derived:
        correlator_time_s: 0.5
        uplink_symbol_rate_sps: 2700.0
        downlink_symbol_rate_sps: 4000.0
        uplink_es_n0_db: -1.0
        downlink_es_n0_db: -1.0
        reference_distance_m: 89000000.0
        combination: "rms"
    doppler:
      count_time_s: 1.0
      downlink_loop_snr_db: 30.8
      uplink_carrier_to_noise_dbhz: 25.0
      uplink_loop_bandwidth_hz: 1.0
      turnaround_ratio: 1.0
      reference_distance_m: 89000000.0
    measurements:
      - "range"
    cadence_s: 60.0
    noise_from: budget  # the weak uplink is the point: its reference SNRs would be refused
    sigma:
      noise_distance: "worst_case"
filter:
  a_priori_sigma:
    position_m: 1000.0
    velocity_m_s: 0.01
  process_noise:
    form: "paper"
    sigma_m_s2: 0.0
  substeps: 1
bias:
  strategy: "neglected"
monte_carlo:
  runs: 100
  seed: 20221213
  initial_error:
    position_m: 500.0
    velocity_m_s: 0.001
output:
  after_day: 0
  requirement:
    position_m: 1000.0
    velocity_m_s: 0.01
    spacecraft:
      - "LUMIO"
  store_every_s: 1800.0
