name: on_ramp_4
description: >-
  An on-ramp: lane 0 is an acceleration lane that ends at x = 160 m. The LV drives lane 1;
  one FV joins from the ramp and must merge before the lane ends, the two others form up
  from lanes 1 and 2; gap acceptance decides who merges first.
dt: 0.05
steps: 240
seed: 0
road:
  lanes: 3
  lane_width: 3.7
  lane_ends: [{lane: 0, at: 160.0}]
vehicles:
  - {id: lv, role: LV, lane: 1, x: 40.0, v: 20.0}
  - {id: fv1, role: FV, lane: 1, x: 20.0, v: 20.0}
  - {id: fv2, role: FV, lane: 0, x: 30.0, v: 20.0}
  - {id: fv3, role: FV, lane: 2, x: 5.0, v: 20.0}
