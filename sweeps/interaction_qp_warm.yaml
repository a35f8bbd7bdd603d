# The interaction suite at N = 30 (the seeds of sweeps/interaction_horizon30.yaml) with
# warm-started QPs (solver.qp_warm_start): is the fast path with them as safe as without?
# (docs/results/). `muacp experiment sweeps/interaction_qp_warm.yaml --jobs 2`.
name: interaction_qp_warm
scenarios:
  - interaction_interleave
  - interaction_four_lane
  - interaction_trucks
  - interaction_slow_lv
  - interaction_standstill
  - interaction_lidar
  - interaction_two_way
methods: [muacp, tcm, sem]
runs: 50
seed: 0
grid:
  planner.horizon: [30]
  solver.qp_warm_start: [true]
