# The paper's state noise compensation: Turan, Speretta & Gill (2022), section "Estimation
# Model", Q_m (Hill 2008), whose sigma the paper does not give. Table MCtable's two cases
# (range only, range-rate only) with the paper's Q form at four sigmas, to find the one that
# reproduces the Table's after-day-6 column (docs/paper-reproduction.md, "Process noise").
#   liaison sweep scenarios/paper/process_noise_sweep.yaml   (table; results in paper-q.h5)
#   liaison report paper-q.h5
# `seeds: common`: every case draws the baseline's initial errors and noise.
name: paper-q
base: baseline.yaml
seeds: common
seed: 20221213
runs: 100
axes:
  links[0].measurements:
    range: [range]
    rate: [range_rate]
  filter.process_noise.sigma_m_s2:
    q3e-8: 3.0e-8                      # m/s^2, paper Q_m form
    q1e-7: 1.0e-7
    q3e-7: 3.0e-7
    q1e-6: 1.0e-6
