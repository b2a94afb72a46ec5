# Paper Figure "100mMC": Turan, Speretta & Gill (2022), section "Results": the time-derived
# ranging method (102.44 m at 89,000 km) beside the conventional PN ranging (2.98 m), 100 runs;
# and the paper's side note that even time-derived ranging estimates the 10 m systematic bias,
# only more slowly than PN (compare bias_sweep.yaml's `estimated` case).
#   liaison sweep scenarios/paper/ranging_sweep.yaml         (table; results in paper-ranging.h5)
#   liaison report paper-ranging.h5                           (figures 100mMC, biasest, ...)
# Zipped axes: one case per column. The first two cases equal `liaison run` of baseline.yaml
# and time_derived.yaml (a 0 m bias the filter neglects is no bias; `seeds: common`).
name: paper-ranging
base: baseline.yaml
mode: zip
seeds: common
seed: 20221213
runs: 100
set:
  bias.sigma_range_m: 10.0             # a-priori 1 sigma of the estimated bias (third case)
axes:
  links[0].ranging.method: [pn, time_derived, time_derived]
  # time-derived ranging's uplink Es/N0 needs 0.82 dB more power than the Table's uplink
  # (time_derived.yaml; docs/design/link-budget.md, section 5f')
  links[0].uplink.tx_power_dbw: [3.0, 3.82, 3.82]
  links[0].bias: [{range_m: 0.0}, {range_m: 0.0}, {range_m: 10.0}]
  bias.strategy: [neglected, neglected, estimated]
names: [pn, time-derived, time-derived-bias-estimated]
