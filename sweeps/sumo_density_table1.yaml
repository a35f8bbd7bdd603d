# sumo_density.yaml under the paper's Table I uncertainty: table1_3 (noisy perception,
# V2V sigma = 0.1, start jitter) among 8 SUMO cars at three densities. Episodes are cut to
# 100 steps (5 s; table1_3 has 200) to fit the CPU shared here: its `not_merged` and
# `timeout` failures are largely that cut. docs/results/.
name: sumo_density_table1
scenarios: [table1_3]
methods: [muacp, tcm, sem]
runs: 20
seed: 0
steps: 100
sim: sumo
grid:
  traffic.vehicles: [8]
  traffic.spacing: [2.0, 1.0, 0.5]
