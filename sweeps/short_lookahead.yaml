# Table I protocol with the pre-collision check looking one step ahead instead of ten:
# is the safety layer what keeps the baselines safe? docs/results/.
name: short_lookahead
scenarios: [table1_3, table1_6]
methods: [muacp, tcm, sem]
runs: 50
seed: 0
grid:
  planner.check_steps: [1]
