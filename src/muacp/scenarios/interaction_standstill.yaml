name: interaction_standstill
description: >-
  Interaction suite. Everyone at rest, the FVs close beside and behind the LV; the LV pulls
  away to 10 m/s and the FVs form up behind it (no lateral motion is possible at rest).
dt: 0.05
steps: 400
seed: 0
road: {lanes: 3, lane_width: 3.7}
start_jitter: {x: 1.0, v: 0.0}
tested: [fv1]
vehicles:
  - {id: lv, role: LV, lane: 0, x: 20.0, v: 0.0, speed: 10.0}
  - {id: fv1, role: FV, lane: 1, x: 18.0, v: 0.0}
  - {id: fv2, role: FV, lane: 2, x: 15.0, v: 0.0}
  - {id: fv3, role: FV, lane: 1, x: 6.0, v: 0.0}
