# rain_3 (heavy rain, perfect perception and V2V) with the motion regularizer's penalty index
# alpha at the paper's 0.1 and 10x, 100x, 1000x that: does the regularizer smooth the
# motion (RMS heading rate, commanded jerk and steering rate of the tested FVs, medians in
# the summary)? TCM ignores alpha: its rows are the reference. docs/results/.
# The numbers in docs/results/regularizer.md were measured with the old planner.alpha_rain = 1 mm/h (alpha_t = 40
# alpha at rain_3's 40 mm/h); since then alpha_t = alpha at weather.rain_ref (50 mm/h):
# add `planner.alpha_rain: [1.0]` to the grid to rerun those numbers.
name: rain_alpha
scenarios: [rain_3]
methods: [muacp, tcm]
runs: 10
seed: 0
grid:
  planner.alpha: [0.1, 1.0, 10.0, 100.0]
