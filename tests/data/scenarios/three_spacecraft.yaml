# Three spacecraft, three crosslinks at three cadences (issue 11): the filter's grid steps by
# their common divisor (15 s) and each link measures on its own cadence, exactly
# 86400 / cadence times a day (tests/unit/campaign/test_measurement_grid.py).  Given sigmas,
# no budget and no occulting body, so that every scheduled epoch is measured.
name: three-spacecraft
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon}
spacecraft:
  - name: LUMIO          # the paper's L2 halo state (Table ICTable)
    initial_state:
      type: rotating_nd
      state: [1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]
  - name: LPF            # the paper's elliptical lunar frozen orbit (Table LPF)
    initial_state:
      type: keplerian
      central_body: moon
      semi_major_axis_m: 5737.4e3
      eccentricity: 0.61
      inclination_deg: 57.83
      raan_deg: 61.55
      argument_of_periapsis_deg: 90.0
      true_anomaly_deg: 0.0
  - name: ORBITER        # a second lunar orbiter, polar
    initial_state:
      type: keplerian
      central_body: moon
      semi_major_axis_m: 8000.0e3
      eccentricity: 0.2
      inclination_deg: 80.0
      raan_deg: 0.0
      argument_of_periapsis_deg: 0.0
      true_anomaly_deg: 90.0
links:
  - name: LPF-LUMIO
    initiator: LPF
    transponder: LUMIO
    cadence_s: 45.0
    sigma: {range_m: 3.0}
    occultation_bodies: []
  - name: ORBITER-LUMIO
    initiator: ORBITER
    transponder: LUMIO
    cadence_s: 60.0
    sigma: {range_m: 3.0}
    occultation_bodies: []
  - name: LPF-ORBITER
    initiator: LPF
    transponder: ORBITER
    measurements: [range, range_rate]
    cadence_s: 90.0
    sigma: {range_m: 3.0, range_rate_m_s: 1.0e-3}
    occultation_bodies: []
filter:
  a_priori_sigma: {position_m: 1000.0, velocity_m_s: 0.01}
  process_noise: {form: paper, sigma_m_s2: 0.0}
monte_carlo:
  runs: 20
  seed: 20240418
  # drawn from the filter's own prior, so that its NEES is chi-square from the start
  initial_error: {position_m: 1000.0, velocity_m_s: 0.01}
output:
  after_day: 0.5
