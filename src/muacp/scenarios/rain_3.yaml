name: rain_3
description: >-
  Paper Fig. 2b / 6: the 3-AV lane change (LV + 2 FVs) in heavy rain on a slippery road.
  At 40 mm/h the tyres transmit 72% of the commanded acceleration and steering, with noise;
  perception and V2V are perfect, so MUACP and TCM differ only by the motion regularizer.
dt: 0.05
steps: 120
seed: 0
road: {lanes: 3, lane_width: 3.7}
weather: {rain: 40.0, rain_ref: 50.0, grip_loss: 0.35, accel_noise: 0.3, steer_noise: 0.01}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 4.5, v: 15.0}
  - {id: fv2, role: FV, lane: 2, x: -11.0, v: 15.0}
