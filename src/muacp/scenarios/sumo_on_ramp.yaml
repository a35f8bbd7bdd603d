name: sumo_on_ramp
description: >-
  The bundled SUMO on-ramp (scenarios/sumo/): a two-lane highway that an on-ramp joins
  through a 244 m acceleration lane, then an 800 m radius bend. The fleet starts on edge
  merge: lane 0 is the acceleration lane, lanes 1 and 2 the highway's. One FV joins from
  the acceleration lane behind the LV, two form up from lanes 1 and 2. Under --sim sumo
  SUMO's demand (1400 veh/h on the highway, 350 veh/h from the ramp) runs 60 s first.
dt: 0.05
steps: 240
seed: 0
road:  # the road muacp reads from the network (muacp import sumo writes it)
  lanes: 3
  lane_width: 3.5
  lane_ends: [{lane: 0, at: 244.28}]
  path:
    start: [1.72, -10.5]
    heading: 0.0
    segments:
      - {length: 348.28}
      - {length: 405.25, curvature: 0.0012338062924120914}  # 1 / 810.5 m
      - {length: 300.0}
sumo:
  net: sumo/on_ramp.net.xml
  routes: [sumo/on_ramp.rou.xml]
  edge: merge
  warmup: 60.0
vehicles:
  - {id: lv, role: LV, lane: 1, x: 60.0, v: 20.0}
  - {id: fv1, role: FV, lane: 1, x: 40.0, v: 20.0}
  - {id: fv2, role: FV, lane: 0, x: 50.0, v: 20.0}
  - {id: fv3, role: FV, lane: 2, x: 25.0, v: 20.0}
