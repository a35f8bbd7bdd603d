name: lane_change_6
description: >-
  Paper Fig. 3d. Three-lane one-way road; the LV drives the bottom (target) lane, five FVs
  start behind it across the three lanes and form up behind it; the FV already in the
  target lane keeps room for the others to merge.
dt: 0.05
steps: 100
seed: 0
road: {lanes: 3, lane_width: 3.7}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 50.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 34.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: 19.0, v: 15.0}
  - {id: fv3, role: FV, lane: 0, x: 3.5, v: 15.0}
  - {id: fv4, role: FV, lane: 1, x: -12.0, v: 15.0}
  - {id: fv5, role: FV, lane: 2, x: -27.5, v: 15.0}
