# validate: dynamics.mass_ratio 1e-300 and a halo: ValueError traceback in crtbp.py:lagrange_points (brentq), exit 3
name: tiny-mass-ratio
duration_s: 86400.0
dynamics: {model: crtbp, system: earth_moon, mass_ratio: 1.0e-300}
spacecraft:
  - name: probe
    initial_state: {type: halo, point: L2, family: north, jacobi: 2.9}
