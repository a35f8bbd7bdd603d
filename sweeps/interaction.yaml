# The interaction suite with perfect perception and V2V: crowded starts that must negotiate
# (interleaving merges, target lane in the middle of four, trucks, a slow LV, a standstill
# start, a lidar cluster, a tight two-way road), each with start jitter.
# `muacp experiment sweeps/interaction.yaml --jobs 2`; docs/results/.
name: interaction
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
