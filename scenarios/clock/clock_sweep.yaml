# Beyond the paper: a relative clock error on the LUMIO-LPF crosslink, 1e-7 s offset and
# 1e-12 s/s drift (30 m and 0.3 mm/s range-equivalent: the drift alone adds 363 m of range
# over the 14 days), which the filter neglects, estimates (offset and drift as states 13 and
# 14, constant, the drift's range partial t) or considers (Schmidt-Kalman).
#   liaison sweep scenarios/clock/clock_sweep.yaml            (table; results in clock.h5)
#   liaison report clock.h5                                    (figures)
# The a-priori sigmas are the `bias` section's defaults: sigma_clock_offset_s 1e-7 and
# sigma_clock_drift_s_per_s 1e-12 (not from the paper; docs/design/filters.md).
name: clock
base: ../paper/baseline.yaml
seeds: common
seed: 20221213
runs: 100
set:
  links[0].clock: {offset_s: 1.0e-7, drift_s_per_s: 1.0e-12}
axes:
  bias.clock_strategy:
    neglected: neglected
    estimated: estimated
    considered: considered
