name: lane_change_5
description: >-
  Paper Fig. 3c. Three-lane one-way road; the LV drives the bottom (target) lane, four FVs
  start behind it across the three lanes and form up behind it.
dt: 0.05
steps: 100
seed: 0
road: {lanes: 3, lane_width: 3.7}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 40.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 24.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: 9.0, v: 15.0}
  - {id: fv3, role: FV, lane: 0, x: -6.5, v: 15.0}
  - {id: fv4, role: FV, lane: 1, x: -22.0, v: 15.0}
