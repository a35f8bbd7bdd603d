name: interaction_lidar
description: >-
  Interaction suite. A cluster of five AVs seen by lidar (vehicles hide each other), V2V up
  half of the time; the LV drives the middle lane and the FVs merge into it from both sides.
dt: 0.05
steps: 400
seed: 0
road: {lanes: 3, lane_width: 3.7}
perception: {model: lidar, beams: 720, range: 60.0, range_noise: 0.03}
communication: {sigma: 0.5}
start_jitter: {x: 2.0, v: 1.0}
tested: [fv1, fv2]
vehicles:
  - {id: lv, role: LV, lane: 1, x: 45.0, v: 15.0}
  - {id: fv1, role: FV, lane: 0, x: 40.0, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: 36.0, v: 15.0}
  - {id: fv3, role: FV, lane: 0, x: 26.0, v: 15.0}
  - {id: fv4, role: FV, lane: 2, x: 22.0, v: 15.0}
