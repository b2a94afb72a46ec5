# The CI batch sweep: four short cases of the paper baseline (12 h arcs, 6 runs each) whose
# summaries tests/regression/test_ci_sweep.py compares with ci_sweep.expected.json, so that a
# change that moves the science fails CI with a readable diff.
#   liaison sweep scenarios/ci/ci_sweep.yaml --json           (what the test runs, 2 workers)
# Regenerate the expectation after an intended change (and say why in the commit):
#   PYTHONPATH=. python tests/regression/test_ci_sweep.py --regenerate
# Zipped axes: the i-th value of each axis together, one case per column.
name: ci-sweep
base: ../paper/baseline.yaml
mode: zip
seed: 20240418
runs: 6
set:
  duration_s: 43200.0                 # 12 h: 720 measurement epochs at 60 s
  output.after_day: 0.25              # the "after" statistics over the last 6 h
  output.store_every_s: 600.0
  bias.sigma_range_m: 10.0            # a-priori sigma of the estimated bias (case 4)
axes:
  links[0].measurements: [[range], [range_rate], [range], [range]]
  links[0].ranging.method: [pn, pn, time_derived, pn]
  links[0].uplink.tx_power_dbw: [3.0, 3.0, 3.82, 3.0]   # as paper/time_derived.yaml
  links[0].bias: [{range_m: 0.0}, {range_rate_m_s: 0.0}, {range_m: 0.0}, {range_m: 10.0}]
  bias.strategy: [neglected, neglected, neglected, estimated]
names: [range-pn, range-rate, range-time-derived, range-pn-bias-estimated]
