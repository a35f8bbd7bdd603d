# The interaction suite under the Table I perception noise (dx, dy ~ U[-1, 1] m,
# dphi ~ U[-0.5, 0.5] rad, dv ~ U[-1, 1] m/s, rho = 0.7: the noise model's defaults) with
# V2V up 30 % of the time, the errors drawn afresh every step (correlation_time 0, the
# paper's literal reading) or persisting about 1 s; 10 runs per noise setting (20 per scenario).
# With the MPC horizon at 30 steps (1.5 s): `muacp experiment
# sweeps/interaction_noise_horizon30.yaml --jobs 2`; docs/results/.
name: interaction_noise_horizon30
scenarios:
  - interaction_interleave
  - interaction_four_lane
  - interaction_trucks
  - interaction_slow_lv
  - interaction_standstill
  - interaction_two_way
methods: [muacp, tcm, sem]
runs: 10
seed: 0
grid:
  communication.sigma: [0.3]
  perception.model: [noise]
  perception.correlation_time: [0.0, 1.0]
  planner.horizon: [30]
