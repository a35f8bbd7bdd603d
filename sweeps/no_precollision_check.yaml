# Table I protocol with the pre-collision check off (planner.check_steps: 0; plans run
# unchecked, a failed solve still brakes): what does the safety layer contribute?
# docs/results/.
name: no_precollision_check
scenarios: [table1_3, table1_6]
methods: [muacp, tcm, sem]
runs: 50
seed: 0
grid:
  planner.check_steps: [0]
