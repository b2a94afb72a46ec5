# validate: !!bool on a non-boolean -> KeyError traceback (exit 3)
name: minimal
duration_s: !!bool maybe
dynamics: {model: crtbp, system: earth_moon}
spacecraft:
  - name: probe
    initial_state: {type: rotating_nd, state: [1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]}
