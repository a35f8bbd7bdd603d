# The Table I protocol at N = 30 (the seeds of sweeps/table1_horizon30.yaml) with
# warm-started QPs (solver.qp_warm_start), 50 runs per scenario and method (docs/results/). `muacp experiment sweeps/table1_qp_warm.yaml --jobs 2`.
name: table1_qp_warm
scenarios: [table1_3, table1_6]
methods: [muacp, tcm, sem]
runs: 50
seed: 0
grid:
  planner.horizon: [30]
  solver.qp_warm_start: [true]
