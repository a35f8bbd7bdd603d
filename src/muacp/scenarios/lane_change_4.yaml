name: lane_change_4
description: >-
  Paper Fig. 3b. Three-lane one-way road; the LV drives the bottom (target) lane, three FVs
  start behind it in the middle, top and bottom lanes and form up behind it.
dt: 0.05
steps: 100
seed: 0
road: {lanes: 3, lane_width: 3.7}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 30.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 14.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: -1.0, v: 15.0}
  - {id: fv3, role: FV, lane: 0, x: -16.5, v: 15.0}
