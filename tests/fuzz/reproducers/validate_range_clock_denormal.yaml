name: "paper-bias-estimated"
duration_s: 1209600.0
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
    initiator: "LPF"
    transponder: "LUMIO"
    uplink:
      carrier_hz: 2100000000.0
      tx_power_dbw: 3.0
      tx_losses_db: 1.0
      tx_gain_dbi: 23.6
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
        range_clock_hz: 5.0e-324
