# validate: a halo of z_amplitude_m 1e300 runs the continuation for 10+ s before any answer
name: huge-halo
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon}
spacecraft:
  - name: HALO
    initial_state: {type: halo, point: L1, family: south, z_amplitude_m: 1.0e+300}
