name: table1_6
description: >-
  Paper Table I protocol, 6 AVs: lane_change_6 with noisy perception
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
tested: [fv1, fv4]
vehicles:
  - {id: lv, role: LV, lane: 0, x: 50.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 34.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: 19.0, v: 15.0}
  - {id: fv3, role: FV, lane: 0, x: 3.5, v: 15.0}
  - {id: fv4, role: FV, lane: 1, x: -12.0, v: 15.0}
  - {id: fv5, role: FV, lane: 2, x: -27.5, v: 15.0}
