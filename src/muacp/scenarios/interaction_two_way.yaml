name: interaction_two_way
description: >-
  Interaction suite. A tight two-way road: four 3.5 m lanes, two each way, a solid centre
  line. Each direction's fleet merges into the lane beside the centre line, which no vehicle
  may cross, while the other fleet passes the other way.
dt: 0.05
steps: 400
seed: 0
road: {lanes: 4, lane_width: 3.5, oncoming_lanes: 2}
start_jitter: {x: 2.0, v: 1.0}
tested: [a_fv1, b_fv1]
vehicles:
  - {id: a_lv, role: LV, fleet: A, lane: 1, x: 40.0, v: 15.0}
  - {id: a_fv1, role: FV, fleet: A, lane: 0, x: 37.0, v: 15.0}
  - {id: a_fv2, role: FV, fleet: A, lane: 0, x: 20.0, v: 15.0}
  - {id: b_lv, role: LV, fleet: B, lane: 2, x: 100.0, v: 15.0}
  - {id: b_fv1, role: FV, fleet: B, lane: 3, x: 103.0, v: 15.0}
  - {id: b_fv2, role: FV, fleet: B, lane: 3, x: 120.0, v: 15.0}
