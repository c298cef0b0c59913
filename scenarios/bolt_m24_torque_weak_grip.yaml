# Expected to FAIL (NOK): an M24 steel bolt to 30 N m with the gripper's lightest grip, 20 N per
# pad. The pads cannot transmit it: they slip, the target is never reached, and the report says
# NOK: grip slipped, target torque not reached (tests/scenarios/test_tightening.py). In the physics
# the pads held 3.5 to 15 N m before slipping, far above the friction-only bound 2 mu F r = 0.5 N m
# (the hex between the pads also holds by form; docs/tightening.md, limits), so the target is set
# at three quarters of A7's 40 N m, well clear of that. When the head lets go at such a torque
# the release can jolt the arm's drives to their limits; the twist stops at the torque drop.
name: bolt_m24_torque_weak_grip
description: M24 steel bolt to 30 N m with a 20 N grip; the pads slip (expected NOK)
seed: 26

object:
  kind: bolt
  size: M24
  material: steel
  pose:
    position_m: [-0.59529, -0.06836, 0.2780]

thread:
  friction_torque_nm: 0.8

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 20                      # the 2F-85's least force

demonstrator:
  twist_count: 4                   # the failure is in physics, not learning: fewer demonstrations

tightening:
  strategy: torque
  target_torque_nm: 30.0
  joint: hard
  seat_deg: 150
  snug_torque_nm: 2.0

expect:
  passed: false
