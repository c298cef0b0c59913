# The paper's section 4.3: turn a faucet 90 deg after avoiding an obstacle on the approach.
# Every key is documented here; docs in README "Scenario files". Units: SI unless the key says.
name: faucet_obstacle               # [a-z0-9_]+, names the report and the recording
description: quarter-turn faucet handle (90 deg) with an ellipsoid on the straight approach
seed: 90                           # seeds the run's only random generator

object:
  kind: faucet
  material: brass                  # faucet: brass | steel
  end_stop_deg: 90                 # hard end stop, checked by the lab (PyBullet limits are soft)
  friction_torque_nm: 0.3          # valve friction
  pose:
    position_m: [-0.55, -0.25, 0.2660]
    rpy_deg: [0.0, 0.0, 0.0]

task:
  turn_deg: 90
  direction: ccw                   # opening the tap
  start:
    position_m: [-0.25, -0.45, 0.45]
    yaw_deg: 0.0
  pregrasp_height_m: 0.06
  grasp_yaw_deg: 0.0

grasp:
  force_n: 60                     # per pad, 20..235 N (2F-85 range)
  close_speed_m_s: 0.05            # 0.02..0.15 m/s

obstacles:                         # on the straight path from start to pre-grasp
  - name: lamp
    shape: ellipsoid
    position_m: [-0.40, -0.35, 0.405]   # the middle of the straight start-to-pre-grasp line
    rpy_deg: [0.0, 0.0, 30.0]
    semi_axes_m: [0.05, 0.04, 0.06]

demonstrator:                      # the scripted teleop-like human (all noise from the seed)
  approach_count: 1
  twist_count: 10
  sample_period_s: 0.1             # pose logged every 0.1 s as in the paper
  approach_duration_s: [4.0, 5.0]
  twist_duration_s: [7.5, 9.3]     # 75..93 samples at 10 Hz
  speed_variation: 0.3             # relative amplitude of the uneven speed profile
  hesitations: [0, 2]              # short pauses per demonstration
  route_deviation_m: 0.008         # smooth route difference between demonstrations
  tremor_amplitude_mm: [0.2, 1.0]  # physiological tremor amplitude
  tremor_band_hz: [6.0, 12.0]
  drift_mm: 1.0                    # slow drift over one demonstration
  glitches: [1, 3]                 # sensor glitches (singular points) per demonstration
  glitch_size_mm: [5.0, 15.0]
  teach_offset_m: [0.02, -0.03, 0.0]  # demonstrations are taught on a shifted copy of the task

learner:
  dmp: {n_basis: 50, K: 1050.0, alpha_x: 4.0, dt: 0.001, form: pastor}   # form: pastor | ijspeert
  potentials:                      # the paper's Table 2
    point_static: {p0: 0.1, eta: 1.0}
    point_dynamic: {lam: 0.2, beta: 2.0}
    steering: {gamma: 20.0, beta: 3.0}
    volume_static: {A: 10.0, eta: 1.0}
    volume_dynamic: {lam: 10.0, beta: 2.0, eta: 0.5}
  twist: {length: null, k_max: 8, dtw_window: null}   # length null: shortest demonstration
  obstacle_inflation_m: 0.10       # planner grows obstacles by the tool envelope (fields act on the TCP)

checks:
  clearance_margin_m: 0.01         # robot and held object vs obstacles
  joint_margin_deg: 2.0            # kept inside every joint limit
  ik_tolerance_m: 0.0001
  waypoints: 200

expect:                            # what the verdict and the regression test require
  passed: true
  turned_angle_tol_deg: 3.0
  advance_tol_mm: 0.1
  slip_max_deg: 2.0
  end_error_max_pct: 0.1
  min_clearance_m: null            # null: checks.clearance_margin_m
  selected_method: volume_dynamic  # the paper's choice (section 4.3): smallest error among the feasible
  regrasps: 0
  plain_dmp_collides: true         # the unobstructed DMP path must be flagged
