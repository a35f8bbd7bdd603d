# The interaction suite for MUACP alone: the seven crowded starts, 50 seeded runs each
# (the seeds of sweeps/interaction.yaml), perfect perception and V2V, without the
# wall-clock deadline (the rows do not depend on the machine's load).
# `muacp experiment sweeps/interaction_muacp.yaml --jobs 2`; docs/results/interaction.md.
name: interaction_muacp
scenarios:
  - interaction_interleave
  - interaction_four_lane
  - interaction_trucks
  - interaction_slow_lv
  - interaction_standstill
  - interaction_lidar
  - interaction_two_way
methods: [muacp]
runs: 50
seed: 0
grid:
  solver.deadline: [null]
