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
  x: 104.5
  v: 15.0
- id: fv2
  role: FV
  lane: 2
  x: 89.0
  v: 15.0
- id: fv3
  role: FV
  lane: 3
  x: 73.5
  v: 15.0
- id: fv4
  role: FV
  lane: 0
  x: 58.0
  v: 15.0
- id: fv5
  role: FV
  lane: 1
  x: 42.5
  v: 15.0
- id: fv6
  role: FV
  lane: 2
  x: 27.0
  v: 15.0
- id: fv7
  role: FV
  lane: 3
  x: 11.5
  v: 15.0
- id: fv8
  role: FV
  lane: 0
  x: -4.0
  v: 15.0
- id: fv9
  role: FV
  lane: 1
  x: -19.5
  v: 15.0
- id: fv10
  role: FV
  lane: 2
  x: -35.0
  v: 15.0
- id: fv11
  role: FV
  lane: 3
  x: -50.5
  v: 15.0
