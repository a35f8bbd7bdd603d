name: interaction_interleave
description: >-
  Interaction suite. Six AVs at 20 m/s on a three-lane road; the FVs start almost beside
  each other and beside the LV, so the merges into the LV's lane must interleave: slots
  come from the states, and each FV crosses only into an open gap.
dt: 0.05
steps: 400
seed: 0
road: {lanes: 3, lane_width: 3.7}
start_jitter: {x: 2.0, v: 1.0}
tested: [fv1, fv3]
vehicles:
  - {id: lv, role: LV, lane: 0, x: 60.0, v: 20.0}
  - {id: fv1, role: FV, lane: 1, x: 58.0, v: 20.0}
  - {id: fv2, role: FV, lane: 2, x: 55.0, v: 20.0}
  - {id: fv3, role: FV, lane: 1, x: 42.0, v: 20.0}
  - {id: fv4, role: FV, lane: 2, x: 39.0, v: 20.0}
  - {id: fv5, role: FV, lane: 0, x: 30.0, v: 20.0}
