# The bundled curved road and on-ramp: MUACP, 20 runs each, with start jitter (1 m,
# 0.5 m/s) and the Table I perception noise (errors persisting about 1 s), V2V up 30 % of
# the time, without the wall-clock deadline (rows independent of the machine's load).
# `muacp experiment sweeps/curved_yaml.yaml --jobs 2`; docs/results/real-roads.md.
name: curved_yaml
scenarios:
  - curve_3
  - on_ramp_4
methods: [muacp]
runs: 20
seed: 0
grid:
  start_jitter.x: [1.0]
  start_jitter.v: [0.5]
  perception.model: [noise]
  perception.correlation_time: [1.0]
  communication.sigma: [0.3]
  solver.deadline: [null]
