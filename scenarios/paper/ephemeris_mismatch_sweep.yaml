# Force-model error (issue 12 item 5): the paper's HFMres case (ephemeris.yaml: truth with
# SRP and the conical shadow) filtered by a model without SRP, without and with state-noise
# compensation (the paper's Q_m form, sigma in m/s^2; the neglected SRP is ~9e-8 m/s^2 on
# both spacecraft), beside the shared model.  docs/paper-reproduction.md, Figure HFMres.
name: paper-ephemeris-mismatch
base: ephemeris.yaml
mode: zip
seeds: common
seed: 20221213
runs: 100
axes:
  filter.dynamics:
    - {}
    - {solar_radiation_pressure: false}
    - {solar_radiation_pressure: false}
    - {solar_radiation_pressure: false}
    - {solar_radiation_pressure: false}
    - {solar_radiation_pressure: false}
  filter.process_noise:
    - {form: paper, sigma_m_s2: 0.0}
    - {form: paper, sigma_m_s2: 0.0}
    - {form: paper, sigma_m_s2: 1.0e-8}
    - {form: paper, sigma_m_s2: 1.0e-7}
    - {form: paper, sigma_m_s2: 1.0e-6}
    - {form: paper, sigma_m_s2: 1.0e-5}
names: [shared-model, no-srp, no-srp-snc-1e-8, no-srp-snc-1e-7, no-srp-snc-1e-6, no-srp-snc-1e-5]
