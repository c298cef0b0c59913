# Expected to FAIL: an M24 steel bolt held with the gripper's lightest grip against a stiff thread.
# Coulomb: two pads at 20 N, friction 0.6, 18 mm from the axis hold 2 x 0.6 x 20 x 0.018 = 0.43 N m,
# and the hex corners pushing the pads apart about as much again (~0.85 N m; in physics 0.8 N m
# holds, 1.5 N m slips). The thread resists 3 N m, so the pads must slip; the regression suite
# checks that the lab says no, for this reason (tests/scenarios/test_weak_grip.py).
name: bolt_m24_weak_grip
description: M24 steel bolt, 20 N grip against a 3 N m thread, 90 deg; must slip (expected FAIL)
seed: 26

object:
  kind: bolt
  size: M24
  material: steel
  pose:
    position_m: [-0.59529, -0.06836, 0.2780]

thread:
  friction_torque_nm: 3.0          # far beyond what a 20 N grip holds

task:
  turn_deg: 90                     # a quarter turn shows the slip and keeps the run short
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 20                      # the 2F-85's least force

demonstrator:
  twist_count: 4                   # the failure is in physics, not learning: fewer demonstrations

expect:
  passed: false
