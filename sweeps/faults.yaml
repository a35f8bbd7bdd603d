# Fault injection: one level of each fault kind, every vehicle exposed, the
# faults drawn per step from the run's fault stream (the same for both methods):
#   v2v_burst        Gilbert-Elliott, p_gb 0.05, p_bg 0.2, loss 1: 20 % of messages lost in
#                    bursts of 5 steps (0.25 s) on average, per link, on top of sigma = 1
#   v2v_delay        every message 5 steps (0.25 s) late, read at its age
#   v2v_corrupt      5 % of messages NaN, 5 % with the position jumped 20 m
#   detector_drop    a detector blind to every target for 20 steps (1 s), 1 % per step
#   planner_failure  the optimizer forced to fail for 10 steps (0.5 s), 1 % per step
#   actuator         the actuator stuck at its command for 20 steps (1 s), 0.5 % per step
# `muacp experiment sweeps/faults.yaml --jobs 2`; docs/results/.
name: faults
scenarios: [lane_change_6, interaction_slow_lv]
methods: [muacp, tcm]
runs: 50
seed: 0
grid:
  faults:
    - {v2v_burst: {p_good_to_bad: 0.05, p_bad_to_good: 0.2, loss: 1.0}}
    - {v2v_delay: {steps: 5}}
    - {v2v_corrupt: {p_nan: 0.05, p_jump: 0.05, jump: 20.0}}
    - {detector_drop: {steps: 20, probability: 0.01}}
    - {planner_failure: {steps: 10, probability: 0.01}}
    - {actuator: {mode: stuck, steps: 20, probability: 0.005}}
