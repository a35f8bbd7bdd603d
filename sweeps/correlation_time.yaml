# Table I protocol (6 AVs) with perception errors that persist: 0 s (a fresh draw every
# step, the default), 0.5 s, 2 s, and 1000 s (one error per run). docs/results/.
name: correlation_sweep
scenarios: [table1_6]
methods: [muacp, tcm, sem]
runs: 30
seed: 0
grid:
  perception.correlation_time: [0.0, 0.5, 2.0, 1000.0]
