name: ramp_fleet4
vehicles:
- id: obs15
  role: FV
  lane: 0
  x: 130.0
  v: 11.0
  fleet: A
  target_lane: null
  y_offset: 0.0
  heading: 0.0
  slot: null
  speed: null
  geometry:
    length: 4.508
    width: 1.61
    lf: 1.158055111111111
    lr: 1.425529777777778
- id: obs13
  role: FV
  lane: 2
  x: 110.0
  v: 25.0
  fleet: A
  target_lane: null
  y_offset: 0.0
  heading: 0.0
  slot: null
  speed: null
  geometry:
    length: 4.508
    width: 1.61
    lf: 1.158055111111111
    lr: 1.425529777777778
- id: obs14
  role: FV
  lane: 2
  x: 100.0
  v: 20.0
  fleet: A
  target_lane: null
  y_offset: 0.0
  heading: 0.0
  slot: null
  speed: null
  geometry:
    length: 4.508
    width: 1.61
    lf: 1.158055111111111
    lr: 1.425529777777778
- id: ego1
  role: LV
  lane: 1
  x: -0.0
  v: 0.0
  fleet: A
  target_lane: 1
  y_offset: 0.0
  heading: -0.0
  slot: null
  speed: 10.0
  geometry:
    length: 4.508
    width: 1.61
    lf: 1.158055111111111
    lr: 1.425529777777778
road:
  lanes: 3
  lane_width: 3.5
  oncoming_lanes: 0
  path:
    start:
    - 0.0
    - 0.0
    heading: 0.0
    points:
    - - 0.0
      - -3.5
    - - 5.0
      - -3.5
    - - 10.0
      - -3.5
    - - 15.0
      - -3.5
    - - 20.0
      - -3.5
    - - 25.0
      - -3.5
    - - 30.0
      - -3.5
    - - 35.0
      - -3.5
    - - 40.0
      - -3.5
    - - 45.0
      - -3.5
    - - 50.0
      - -3.5
    - - 55.0
      - -3.5
    - - 60.0
      - -3.5
    - - 65.0
      - -3.5
    - - 70.0
      - -3.5
    - - 75.0
      - -3.5
    - - 80.0
      - -3.5
    - - 85.0
      - -3.5
    - - 90.0
      - -3.5
    - - 95.0
      - -3.5
    - - 100.0
      - -3.5
    - - 105.0
      - -3.5
    - - 110.0
      - -3.5
    - - 115.0
      - -3.5
    - - 120.0
      - -3.5
    - - 125.0
      - -3.5
    - - 130.0
      - -3.5
    - - 135.0
      - -3.5
    - - 140.0
      - -3.5
    - - 145.0
      - -3.5
    - - 150.0
      - -3.5
    - - 155.0
      - -3.5
    - - 160.0
      - -3.5
    - - 165.0
      - -3.5
    - - 170.0
      - -3.5
    - - 175.0
      - -3.5
    - - 180.0
      - -3.5
    - - 185.0
      - -3.5
    - - 190.0
      - -3.5
    - - 195.0
      - -3.5
    - - 200.0
      - -3.5
    - - 205.0
      - -3.5
    - - 210.0
      - -3.5
    - - 215.0
      - -3.5
    - - 220.0
      - -3.5
    - - 225.0
      - -3.5
    - - 230.0
      - -3.5
    - - 235.0
      - -3.5
    - - 240.0
      - -3.5
    smoothing: 0.05
  lane_ends:
  - lane: 0
    at: 160.966
  lane_starts:
  - lane: 0
    at: 4.732
dt: 0.05
steps: 200
seed: 0
limits:
  a_min: -4.0
  a_max: 4.0
  da_max: 0.3
  delta_max: 0.3
  ddelta_max: 0.2
  v_max: 30.0
  phi_max: 0.6
weights:
  q_z:
  - 1.0
  - 100.0
  - 1.0
  - 0.1
  q_u:
  - 1.0
  - 1.0
  q_du:
  - 1.0
  - 1.0
  road_slack: 200000.0
  margin_slack: 100000.0
planner:
  horizon: 30
  model: exact
  d_min: 0.5
  formation_gap: null
  max_neighbours: 5
  neighbour_range: 60.0
  check_steps: 10
  check_tolerance: 0.05
  lane_change_factor: 1.6
  gap_time_constant: 1.0
  slot_catch_up: 0.4
  d_max: 2.0
  backup_decel: 2.0
  lane_change_heading: 0.25
  lane_change_accel: 3.0
  reference_reset: 0.75
  alpha: 0.1
  alpha_rain: null
  regularizer_norm: unweighted
  feedback_window: 20
  plan_memory: 10
solver:
  name: fast
  max_iter: 25
  tol: 1.0e-06
  fallback_hold: 0
  sqp_iterations: 6
  sqp_trust: 1.0
  sqp_tolerance: 0.001
  sqp_step_tol: 0.0001
  deadline: 0.05
  qp_warm_start: false
  qp_iterations: 2000
formation:
  standstill_gap: 2.0
  time_gap: 0.6
  accept_time: 0.4
  headway: 0.3
  min_headway: 0.5
  closing: true
  deadlock_time: 5.0
  deadlock_gap: 1.0
  stretch: true
  stretch_speed: 0.6
tested: null
perception:
  model: perfect
  dx: 1.0
  dy: 1.0
  dphi: 0.5
  dv: 1.0
  confidence: 0.7
  confidence_high: null
  confidence_model: constant
  correlation_time: 0.0
  beams: 720
  range: 60.0
  range_noise: 0.03
  full_view_points: 12.0
communication:
  sigma: 1.0
weather:
  rain: 0.0
  rain_ref: 50.0
  grip_loss: 0.35
  accel_noise: 0.3
  steer_noise: 0.01
start_jitter:
  x: 0.0
  v: 0.0
traffic:
  vehicles: 0
  speed:
  - 10.0
  - 15.0
  spacing: 1.0
  lanes: null
tracking:
  position_std: 0.577
  heading_std: 0.289
  speed_std: 0.577
  reference_confidence: 0.7
  floor: 0.05
  accel_std: 2.0
  max_coast: 20
  margin_k: 2.0
description: imported from CommonRoad ZAM_ZAMRamp11T1-1 (ZAM-Ramp-1_1-T-1.xml); curved
  road of lanelets [5, 9]..., 240 m, lane widths read as 3.50/3.50/3.50 m (its lanelets
  3.50-3.50 m wide); lane 0 (lanelets [2, 3, 4]) from 5 to 161 m
