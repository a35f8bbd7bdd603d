name: platoon_12
description: '12 vehicles on a 4-lane one-way road: the LV in the bottom lane, 11 FVs spread over the
  lanes behind it form up in one line (benchmark scenario for episode timing).'
dt: 0.05
steps: 100
seed: 0
road:
  lanes: 4
  lane_width: 3.7
planner:
  max_neighbours: 6
vehicles:
- id: lv
  role: LV
  lane: 0
  x: 120.0
  v: 15.0
- id: fv1
  role: FV
  lane: 1
  x: 110.0
  v: 15.0
- id: fv2
  role: FV
  lane: 2
  x: 100.0
  v: 15.0
- id: fv3
  role: FV
  lane: 3
  x: 90.0
  v: 15.0
- id: fv4
  role: FV
  lane: 0
  x: 80.0
  v: 15.0
- id: fv5
  role: FV
  lane: 1
  x: 70.0
  v: 15.0
- id: fv6
  role: FV
  lane: 2
  x: 60.0
  v: 15.0
- id: fv7
  role: FV
  lane: 3
  x: 50.0
  v: 15.0
- id: fv8
  role: FV
  lane: 0
  x: 40.0
  v: 15.0
- id: fv9
  role: FV
  lane: 1
  x: 30.0
  v: 15.0
- id: fv10
  role: FV
  lane: 2
  x: 20.0
  v: 15.0
- id: fv11
  role: FV
  lane: 3
  x: 10.0
  v: 15.0
