name: two_way_6lane
description: >-
  Paper Fig. 5 (CARLA case). Six-lane two-way road, three lanes each way and a solid centre
  line. Fleet A drives +x and merges into lane 2 (the third lane), fleet B drives -x and
  merges into lane 3 (the fourth lane), each as LV + 2 FVs; no vehicle may cross the line.
dt: 0.05
steps: 100
seed: 0
road: {lanes: 6, lane_width: 3.7, oncoming_lanes: 3}
vehicles:
  - {id: a_lv, role: LV, fleet: A, lane: 2, x: 20.0, v: 15.0}
  - {id: a_fv1, role: FV, fleet: A, lane: 1, x: 4.5, v: 15.0}
  - {id: a_fv2, role: FV, fleet: A, lane: 0, x: -11.0, v: 15.0}
  - {id: b_lv, role: LV, fleet: B, lane: 3, x: 80.0, v: 15.0}
  - {id: b_fv1, role: FV, fleet: B, lane: 4, x: 95.5, v: 15.0}
  - {id: b_fv2, role: FV, fleet: B, lane: 5, x: 111.0, v: 15.0}
