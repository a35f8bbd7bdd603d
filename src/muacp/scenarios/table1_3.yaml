name: table1_3
description: >-
  Paper Table I protocol, 3 AVs: lane_change_3 with noisy perception
  (dx, dy ~ U[-1, 1] m, dphi ~ U[-0.5, 0.5] rad, dv ~ U[-1, 1] m/s, rho = 0.7),
  d_max = 2 m, V2V connectivity sigma = 0.1, no rain; the tested vehicles are the
  FVs that start in the middle lane. Each run also jitters every start position by
  U[-3, 3] m and speed by U[-1, 1] m/s (our choice: the paper does not say what else
  its random runs vary).
dt: 0.05
steps: 200
seed: 0
road: {lanes: 3, lane_width: 3.7}
planner: {d_max: 2.0}
perception: {model: noise, dx: 1.0, dy: 1.0, dphi: 0.5, dv: 1.0, confidence: 0.7}
communication: {sigma: 0.1}
start_jitter: {x: 3.0, v: 1.0}
tested: [fv1]
vehicles:
  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 4.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: -11.0, v: 15.0}
