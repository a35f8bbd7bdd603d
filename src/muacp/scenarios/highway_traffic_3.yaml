name: highway_traffic_3
description: >-
  lane_change_3 among traffic: the LV drives the bottom (target) lane, two FVs start in the
  middle and top lanes and form up behind it, while eight uncontrolled IDM / MOBIL cars of
  highway-env's own traffic drive ahead in all three lanes, a little slower than the fleet.
  Traffic exists only in highway-env: run it with `muacp run highway_traffic_3 --sim highway`.
dt: 0.05
steps: 160
seed: 0
road: {lanes: 3, lane_width: 3.7}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 4.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: -11.0, v: 15.0}
traffic: {vehicles: 8, speed: [12.0, 15.0], spacing: 1.0}
