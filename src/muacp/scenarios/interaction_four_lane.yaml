name: interaction_four_lane
description: >-
  Interaction suite. Four lanes, eight AVs at 25 m/s; the LV drives lane 2, so the target
  lane is in the middle and FVs merge into it from below (lanes 0 and 1) and above (lane 3).
dt: 0.05
steps: 400
seed: 0
road: {lanes: 4, lane_width: 3.7}
start_jitter: {x: 2.0, v: 1.0}
tested: [fv2, fv6]
vehicles:
  - {id: lv, role: LV, lane: 2, x: 110.0, v: 25.0}
  - {id: fv1, role: FV, lane: 3, x: 104.0, v: 25.0}
  - {id: fv2, role: FV, lane: 1, x: 98.0, v: 25.0}
  - {id: fv3, role: FV, lane: 0, x: 90.0, v: 25.0}
  - {id: fv4, role: FV, lane: 2, x: 75.0, v: 25.0}
  - {id: fv5, role: FV, lane: 3, x: 68.0, v: 25.0}
  - {id: fv6, role: FV, lane: 1, x: 60.0, v: 25.0}
  - {id: fv7, role: FV, lane: 0, x: 50.0, v: 25.0}
