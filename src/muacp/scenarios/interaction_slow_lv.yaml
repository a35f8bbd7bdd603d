name: interaction_slow_lv
description: >-
  Interaction suite. A slow LV (8 m/s) in the bottom lane; three FVs come up from behind at
  15 m/s in every lane and must slow down, take their slots and merge behind it.
dt: 0.05
steps: 400
seed: 0
road: {lanes: 3, lane_width: 3.7}
start_jitter: {x: 2.0, v: 1.0}
tested: [fv1]
vehicles:
  - {id: lv, role: LV, lane: 0, x: 50.0, v: 8.0}
  - {id: fv1, role: FV, lane: 1, x: 30.0, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: 20.0, v: 15.0}
  - {id: fv3, role: FV, lane: 0, x: 5.0, v: 15.0}
