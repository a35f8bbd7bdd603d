# A quick check of the interaction suite: MUACP alone, 3 seeded runs per start, perfect
# perception and V2V (the starts and seeds of sweeps/interaction.yaml's first three runs),
# without the wall-clock deadline (rows independent of the machine's load).
# A few minutes on two cores: `muacp experiment sweeps/interaction_quick.yaml --jobs 2`;
# rerun after a change to planning/ or the metrics, next to `muacp bench --quick`.
name: interaction_quick
scenarios:
  - interaction_interleave
  - interaction_four_lane
  - interaction_trucks
  - interaction_slow_lv
  - interaction_standstill
  - interaction_lidar
  - interaction_two_way
methods: [muacp]
runs: 3
seed: 0
grid:
  solver.deadline: [null]
