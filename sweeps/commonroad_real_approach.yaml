# Real CommonRoad benchmarks (commonroad-io's test files and the reactive planner's on-ramp
# example, tests/data/commonroad/) imported
# with `muacp import commonroad FILE --fleet N` (N = 1: the ego alone; N = 4: the ego and
# the three recorded vehicles nearest to it). The other recorded vehicles are reactive
# (their recorded paths at IDM speeds). 20 runs each, with start jitter and the Table I
# perception noise (errors persisting about 1 s). Without the wall-clock deadline, so the
# rows do not depend on the machine's load (a call past the deadline takes the backup).
# `muacp experiment sweeps/commonroad_real_approach.yaml --jobs 2`: the same seeds with the
# OBCA slots given by closest approach (planner.slot_rank: approach); docs/real-roads.md.
name: commonroad_real_approach
scenarios:
  - commonroad/us101_fleet1.yaml
  - commonroad/us101_fleet4.yaml
  - commonroad/a9_fleet1.yaml
  - commonroad/a9_fleet4.yaml
  - commonroad/ramp_fleet1.yaml
  - commonroad/ramp_fleet4.yaml
methods: [muacp]
runs: 20
seed: 0
grid:
  replay.mode: [reactive]
  start_jitter.x: [1.0]
  start_jitter.v: [0.5]
  perception.model: [noise]
  perception.correlation_time: [1.0]
  solver.deadline: [null]
  planner.slot_rank: [approach]
