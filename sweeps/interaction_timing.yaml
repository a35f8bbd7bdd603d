# Planning times of the interaction suite on a quiet machine: MUACP, perfect information,
# 5 seeded runs per scenario (the first 5 seeds of sweeps/interaction.yaml), one worker so
# that no episode competes with another: `muacp experiment sweeps/interaction_timing.yaml
# --jobs 1` (the suite's p99 with fallbacks included; docs/results/).
name: interaction_timing
scenarios:
  - interaction_interleave
  - interaction_four_lane
  - interaction_trucks
  - interaction_slow_lv
  - interaction_standstill
  - interaction_lidar
  - interaction_two_way
methods: [muacp]
runs: 5
seed: 0
