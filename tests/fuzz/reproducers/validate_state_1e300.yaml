# validate: a state of 1e300 -> numpy 'overflow' RuntimeWarnings, accepted
name: minimal
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon}
spacecraft:
  - name: probe
    initial_state: {type: rotating_nd, state: [1.0e+300, 0.0, 0.0, 0.0, 1.0e+300, 0.0]}
