name: occlusion_3
description: >-
  Paper Fig. 2c/2d (CARLA Town04 case) in 2D: LV + 2 FVs with lidar perception, where the
  middle-lane FV hides much of the LV from the top-lane FV during the lane change, so that
  FV's box of the LV is fitted to a partial view, shifted and of low confidence; V2V
  connectivity sigma = 0.1 (90% of messages lost).
dt: 0.05
steps: 240
seed: 0
road: {lanes: 3, lane_width: 3.7}
perception: {model: lidar, beams: 720, range: 60.0, range_noise: 0.03}
communication: {sigma: 0.1}
tested: [fv2]
vehicles:
  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 16.0, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: 6.0, v: 15.0}
