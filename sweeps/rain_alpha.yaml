# rain_3 (heavy rain, perfect perception and V2V) with the motion regularizer's penalty index
# alpha at the paper's 0.1 and 10x, 100x, 1000x that: does the regularizer smooth the
# motion (RMS heading rate, commanded jerk and steering rate of the tested FVs, medians in
# the summary)? TCM ignores alpha: its rows are the reference. README, "Measured results".
name: rain_alpha
scenarios: [rain_3]
methods: [muacp, tcm]
runs: 10
seed: 0
grid:
  planner.alpha: [0.1, 1.0, 10.0, 100.0]
