# The Table I protocol (table1_3, table1_6: the paper's noise, V2V up 30 % of the time) at
# N = 30 (1.5 s), 50 runs per scenario and method: the check that the default can
# be 30 (docs/results/table1.md); sweeps/horizon.yaml has N = 20 and 30 side by side.
# `muacp experiment sweeps/table1_horizon30.yaml --jobs 2`.
name: table1_horizon30
scenarios: [table1_3, table1_6]
methods: [muacp, tcm, sem]
runs: 50
seed: 0
grid:
  planner.horizon: [30]
