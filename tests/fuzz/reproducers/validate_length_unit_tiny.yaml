# validate: dynamics.length_unit_m 1e-300 with Keplerian elements -> numpy 'overflow' RuntimeWarning
name: tiny-length-unit
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon, length_unit_m: 1.0e-300}
spacecraft:
  - name: LPF
    initial_state: {type: keplerian, central_body: moon, semi_major_axis_m: 5737.4e3,
      eccentricity: 0.61, inclination_deg: 57.83, raan_deg: 61.55,
      argument_of_periapsis_deg: 90.0, true_anomaly_deg: 0.0}
