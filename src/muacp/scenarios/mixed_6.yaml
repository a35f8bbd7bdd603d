name: mixed_6
description: >-
  Mixed traffic: lane_change_6's fleet (an LV and five FVs forming up in the bottom lane of
  a three-lane road) among 30 human-driven cars. 29 start in random lanes and places (about
  20 per km and lane) from 150 m behind to 250 m ahead of the fleet, inside the gaps it
  merges into too, their drivers drawn from timid to aggressive (politeness 0 included),
  their speeds from 3 m/s below to 1 m/s above the fleet's, one in ten a truck. One more,
  h0, an aggressive driver who never yields, starts in the target lane right behind the LV.
  The fleet knows the humans only through perception.
dt: 0.05
steps: 200
seed: 0
road: {lanes: 3, lane_width: 3.7}
traffic: {vehicles: 29, extent: [150, 250], speed_offset: [-3, 1], trucks: 0.1}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 50.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 34.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: 19.0, v: 15.0}
  - {id: fv3, role: FV, lane: 0, x: 3.5, v: 15.0}
  - {id: fv4, role: FV, lane: 1, x: -12.0, v: 15.0}
  - {id: fv5, role: FV, lane: 2, x: -27.5, v: 15.0}
  - {id: h0, role: HV, lane: 0, x: 30.0, v: 15.0, speed: 17.0, driver: {style: aggressive}}
