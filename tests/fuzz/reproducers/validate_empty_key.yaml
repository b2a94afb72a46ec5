# validate: an empty key at the top level is reported at '<top level>'
name: minimal
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon}
spacecraft:
  - name: probe
    initial_state: {type: rotating_nd, state: [1.1473302, 0.0, -0.15142308, 0.0, -0.21994554, 0.0]}
"": x
