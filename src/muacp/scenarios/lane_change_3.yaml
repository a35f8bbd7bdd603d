name: lane_change_3
description: >-
  Paper Fig. 3a. Three-lane one-way road; the LV drives the bottom (target) lane, two FVs
  start in the middle and top lanes and form up behind it.
dt: 0.05
steps: 100
seed: 0
road: {lanes: 3, lane_width: 3.7}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 4.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: -11.0, v: 15.0}
