name: interaction_trucks
description: >-
  Interaction suite. Two trucks (12 m x 2.5 m) and three cars at 15 m/s on a three-lane
  road; slots are spaced by each pair's lengths, so a truck fits wherever it is assigned.
dt: 0.05
steps: 400
seed: 0
road: {lanes: 3, lane_width: 3.7}
start_jitter: {x: 2.0, v: 1.0}
tested: [truck1]
vehicles:
  - {id: lv, role: LV, lane: 0, x: 60.0, v: 15.0}
  - {id: truck1, role: FV, lane: 1, x: 52.0, v: 15.0,
     geometry: {length: 12.0, width: 2.5, lf: 2.5, lr: 3.5}}
  - {id: car1, role: FV, lane: 2, x: 48.0, v: 15.0}
  - {id: truck2, role: FV, lane: 0, x: 30.0, v: 15.0,
     geometry: {length: 12.0, width: 2.5, lf: 2.5, lr: 3.5}}
  - {id: car2, role: FV, lane: 1, x: 25.0, v: 15.0}
