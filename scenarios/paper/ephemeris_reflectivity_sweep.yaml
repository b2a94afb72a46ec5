# Cr as a model parameter of the filter (issue 12 item 5): the paper's HFMres case
# (ephemeris.yaml: truth with SRP, Cr 1.08 for LUMIO and 1.8 for LPF, conical shadow) filtered
# by a model whose Cr is 30 % too high (reflectivity_scale: 1.3), with that Cr neglected (the
# filter propagates with it, as with any wrong model constant), estimated (a 13th and 14th
# state, a-priori 1-sigma 0.4: the error is 0.8 and 1.35 sigma) and considered (Schmidt-Kalman,
# same sigma), beside the shared model. Not in the paper.  docs/paper-reproduction.md,
# Figure HFMres item 3.
#   liaison sweep scenarios/paper/ephemeris_reflectivity_sweep.yaml
name: paper-ephemeris-reflectivity
base: ephemeris.yaml
mode: zip
seeds: common
seed: 20221213
runs: 100
axes:
  filter.dynamics:
    - {}
    - {reflectivity_scale: 1.3}
    - {reflectivity_scale: 1.3, reflectivity_strategy: estimated, sigma_reflectivity: 0.4}
    - {reflectivity_scale: 1.3, reflectivity_strategy: considered, sigma_reflectivity: 0.4}
names: [shared-model, cr-30pc-neglected, cr-30pc-estimated, cr-30pc-considered]
