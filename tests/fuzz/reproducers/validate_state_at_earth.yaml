# validate: a spacecraft at the Earth's centre -> numpy 'divide by zero' RuntimeWarning, accepted
name: minimal
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon}
spacecraft:
  - name: probe
    initial_state: {type: rotating_nd, state: [-0.01215, 0.0, 0.0, 0.0, 0.0, 0.0]}
