name: platoon_20
description: '20 vehicles on a 4-lane one-way road: the LV in the bottom lane, 19 FVs spread over the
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
  x: 200.0
  v: 15.0
- id: fv1
  role: FV
  lane: 1
  x: 184.5
  v: 15.0
- id: fv2
  role: FV
  lane: 2
  x: 169.0
  v: 15.0
- id: fv3
  role: FV
  lane: 3
  x: 153.5
  v: 15.0
- id: fv4
  role: FV
  lane: 0
  x: 138.0
  v: 15.0
- id: fv5
  role: FV
  lane: 1
  x: 122.5
  v: 15.0
- id: fv6
  role: FV
  lane: 2
  x: 107.0
  v: 15.0
- id: fv7
  role: FV
  lane: 3
  x: 91.5
  v: 15.0
- id: fv8
  role: FV
  lane: 0
  x: 76.0
  v: 15.0
- id: fv9
  role: FV
  lane: 1
  x: 60.5
  v: 15.0
- id: fv10
  role: FV
  lane: 2
  x: 45.0
  v: 15.0
- id: fv11
  role: FV
  lane: 3
  x: 29.5
  v: 15.0
- id: fv12
  role: FV
  lane: 0
  x: 14.0
  v: 15.0
- id: fv13
  role: FV
  lane: 1
  x: -1.5
  v: 15.0
- id: fv14
  role: FV
  lane: 2
  x: -17.0
  v: 15.0
- id: fv15
  role: FV
  lane: 3
  x: -32.5
  v: 15.0
- id: fv16
  role: FV
  lane: 0
  x: -48.0
  v: 15.0
- id: fv17
  role: FV
  lane: 1
  x: -63.5
  v: 15.0
- id: fv18
  role: FV
  lane: 2
  x: -79.0
  v: 15.0
- id: fv19
  role: FV
  lane: 3
  x: -94.5
  v: 15.0
