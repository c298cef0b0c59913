# M24x3 steel hex bolt, 300 deg (Table 1 target 4).
# Every key is documented here; docs in README "Scenario files". Units: SI unless the key says.
name: bolt_m24_steel               # [a-z0-9_]+, names the report and the recording
description: M24x3 steel hex bolt, 300 deg (Table 1 target 4)
seed: 25                           # seeds the run's only random generator

object:
  kind: bolt                       # bolt | bottle_cap | faucet
  size: M24                        # bolt: M20 | M24 | M30 (ISO 4017 head, coarse pitch)
  material: steel                  # bolt: nylon | steel (sets mass and friction)
  pose:                            # object frame: on the axis at the fixture top, z out of it
    position_m: [-0.59529, -0.06836, 0.2780]
    rpy_deg: [0.0, 0.0, 0.0]

thread:
  pitch_mm: 3.0                    # > 0; advance = pitch * turn / 360
  friction_torque_nm: 0.8          # resisting torque of the thread (a velocity motor's force)
  hand: right                      # right | left

task:
  turn_deg: 300                    # > 0; the sense is 'direction'
  direction: cw                    # cw | ccw seen from the axis tip (cw tightens a right hand)
  start:                           # approach start: TCP position, tool pointing down
    position_m: [-0.40, 0.35, 0.52]
    yaw_deg: 0.0
  pregrasp_height_m: 0.06          # approach goal this far above the grasp along the axis
  grasp_yaw_deg: 0.0               # tool yaw at the grasp (pads on two hex flats)

grasp:
  force_n: 100                     # per pad, 20..235 N (2F-85 range)
  close_speed_m_s: 0.05            # 0.02..0.15 m/s

obstacles: []                      # list of {name, shape: ellipsoid|superquadric, position_m,
                                   #   rpy_deg, semi_axes_m, exponents (superquadric, ints >= 1)}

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
  selected_method: null            # e.g. volume_dynamic to pin the selection
  regrasps: 0
