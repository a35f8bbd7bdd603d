# The interaction suite (sweeps/interaction.yaml: perfect perception and V2V, 50 seeded runs
# per scenario and method) with the MPC horizon at 30 steps (1.5 s) instead of 20: is N = 30
# as safe on the crowded starts as the former default? (docs/results/).
# `muacp experiment sweeps/interaction_horizon30.yaml --jobs 2`.
name: interaction_horizon30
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
