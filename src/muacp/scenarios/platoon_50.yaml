name: platoon_50
description: >-
  50 vehicles in five fleets of ten on a 4-lane one-way road, one fleet behind the other
  (two slot lengths between them): each LV drives its target lane (0, 3, 1, 2, 0 from the
  front), its nine FVs start 15.5 m apart behind it, spread over the four lanes, and form up
  in one line behind their LV (benchmark scenario for episode timing at scale).
dt: 0.05
steps: 100
seed: 0
road: {lanes: 4, lane_width: 3.7}
planner: {max_neighbours: 6}
vehicles:
  # fleet A: LV in lane 0, nine FVs behind it, spread over the lanes
  - {id: a_lv, role: LV, fleet: A, lane: 0, x: 800.0, v: 15.0}
  - {id: a_fv1, role: FV, fleet: A, lane: 1, x: 784.5, v: 15.0}
  - {id: a_fv2, role: FV, fleet: A, lane: 2, x: 769.0, v: 15.0}
  - {id: a_fv3, role: FV, fleet: A, lane: 3, x: 753.5, v: 15.0}
  - {id: a_fv4, role: FV, fleet: A, lane: 0, x: 738.0, v: 15.0}
  - {id: a_fv5, role: FV, fleet: A, lane: 1, x: 722.5, v: 15.0}
  - {id: a_fv6, role: FV, fleet: A, lane: 2, x: 707.0, v: 15.0}
  - {id: a_fv7, role: FV, fleet: A, lane: 3, x: 691.5, v: 15.0}
  - {id: a_fv8, role: FV, fleet: A, lane: 0, x: 676.0, v: 15.0}
  - {id: a_fv9, role: FV, fleet: A, lane: 1, x: 660.5, v: 15.0}
  # fleet B: LV in lane 3, nine FVs behind it, spread over the lanes
  - {id: b_lv, role: LV, fleet: B, lane: 3, x: 629.5, v: 15.0}
  - {id: b_fv1, role: FV, fleet: B, lane: 0, x: 614.0, v: 15.0}
  - {id: b_fv2, role: FV, fleet: B, lane: 1, x: 598.5, v: 15.0}
  - {id: b_fv3, role: FV, fleet: B, lane: 2, x: 583.0, v: 15.0}
  - {id: b_fv4, role: FV, fleet: B, lane: 3, x: 567.5, v: 15.0}
  - {id: b_fv5, role: FV, fleet: B, lane: 0, x: 552.0, v: 15.0}
  - {id: b_fv6, role: FV, fleet: B, lane: 1, x: 536.5, v: 15.0}
  - {id: b_fv7, role: FV, fleet: B, lane: 2, x: 521.0, v: 15.0}
  - {id: b_fv8, role: FV, fleet: B, lane: 3, x: 505.5, v: 15.0}
  - {id: b_fv9, role: FV, fleet: B, lane: 0, x: 490.0, v: 15.0}
  # fleet C: LV in lane 1, nine FVs behind it, spread over the lanes
  - {id: c_lv, role: LV, fleet: C, lane: 1, x: 459.0, v: 15.0}
  - {id: c_fv1, role: FV, fleet: C, lane: 2, x: 443.5, v: 15.0}
  - {id: c_fv2, role: FV, fleet: C, lane: 3, x: 428.0, v: 15.0}
  - {id: c_fv3, role: FV, fleet: C, lane: 0, x: 412.5, v: 15.0}
  - {id: c_fv4, role: FV, fleet: C, lane: 1, x: 397.0, v: 15.0}
  - {id: c_fv5, role: FV, fleet: C, lane: 2, x: 381.5, v: 15.0}
  - {id: c_fv6, role: FV, fleet: C, lane: 3, x: 366.0, v: 15.0}
  - {id: c_fv7, role: FV, fleet: C, lane: 0, x: 350.5, v: 15.0}
  - {id: c_fv8, role: FV, fleet: C, lane: 1, x: 335.0, v: 15.0}
  - {id: c_fv9, role: FV, fleet: C, lane: 2, x: 319.5, v: 15.0}
  # fleet D: LV in lane 2, nine FVs behind it, spread over the lanes
  - {id: d_lv, role: LV, fleet: D, lane: 2, x: 288.5, v: 15.0}
  - {id: d_fv1, role: FV, fleet: D, lane: 3, x: 273.0, v: 15.0}
  - {id: d_fv2, role: FV, fleet: D, lane: 0, x: 257.5, v: 15.0}
  - {id: d_fv3, role: FV, fleet: D, lane: 1, x: 242.0, v: 15.0}
  - {id: d_fv4, role: FV, fleet: D, lane: 2, x: 226.5, v: 15.0}
  - {id: d_fv5, role: FV, fleet: D, lane: 3, x: 211.0, v: 15.0}
  - {id: d_fv6, role: FV, fleet: D, lane: 0, x: 195.5, v: 15.0}
  - {id: d_fv7, role: FV, fleet: D, lane: 1, x: 180.0, v: 15.0}
  - {id: d_fv8, role: FV, fleet: D, lane: 2, x: 164.5, v: 15.0}
  - {id: d_fv9, role: FV, fleet: D, lane: 3, x: 149.0, v: 15.0}
  # fleet E: LV in lane 0, nine FVs behind it, spread over the lanes
  - {id: e_lv, role: LV, fleet: E, lane: 0, x: 118.0, v: 15.0}
  - {id: e_fv1, role: FV, fleet: E, lane: 1, x: 102.5, v: 15.0}
  - {id: e_fv2, role: FV, fleet: E, lane: 2, x: 87.0, v: 15.0}
  - {id: e_fv3, role: FV, fleet: E, lane: 3, x: 71.5, v: 15.0}
  - {id: e_fv4, role: FV, fleet: E, lane: 0, x: 56.0, v: 15.0}
  - {id: e_fv5, role: FV, fleet: E, lane: 1, x: 40.5, v: 15.0}
  - {id: e_fv6, role: FV, fleet: E, lane: 2, x: 25.0, v: 15.0}
  - {id: e_fv7, role: FV, fleet: E, lane: 3, x: 9.5, v: 15.0}
  - {id: e_fv8, role: FV, fleet: E, lane: 0, x: -6.0, v: 15.0}
  - {id: e_fv9, role: FV, fleet: E, lane: 1, x: -21.5, v: 15.0}
