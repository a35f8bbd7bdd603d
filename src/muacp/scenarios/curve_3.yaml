name: curve_3
description: >-
  The three-vehicle lane change of Fig. 3a on a bend: a 300 m radius curve to the left
  between two straights. The LV holds the bottom (target) lane; two FVs start in the middle
  and top lanes and form up behind it while the road turns by 0.9 rad.
dt: 0.05
steps: 160
seed: 0
road:
  lanes: 3
  lane_width: 3.7
  path:
    segments:
      - {length: 50}
      - {length: 400, curvature: 0.0033333333333333335}
      - {length: 150}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 30.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 14.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: -1.0, v: 15.0}
