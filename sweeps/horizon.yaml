# Table I protocol with the MPC horizon at 20 steps (1 s, the default) and 30 steps (1.5 s):
# are the few failures of the 200-run table short-horizon tangles? docs/results/.
name: horizon
scenarios: [table1_3, table1_6]
methods: [muacp, tcm, sem]
runs: 50
seed: 0
grid:
  planner.horizon: [20, 30]
