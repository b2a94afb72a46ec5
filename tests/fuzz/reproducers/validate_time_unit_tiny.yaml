# validate: dynamics.time_unit_s 1e-300 -> numpy 'invalid value' RuntimeWarning
name: minimal
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon, time_unit_s: 1.0e-300}
spacecraft:
  - name: probe
    initial_state: {type: rotating_nd, state: [1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]}
