# Expected to FAIL (NOK): an M24 steel bolt to 10 N m with a weak grip, 30 N per pad. The pads
# cannot transmit it: they slip, the target is never reached, and the report says NOK: grip
# slipped, target torque not reached (tests/scenarios/test_tightening.py). Two pads of F hold
# F (mu w + 2 c) on this head by friction and form (lab/models/grip_hold.py, docs/traps.md):
# 1.40 N m at 30 N. The running torque (0.3 N m) and the snug torque (1.0 N m) are below that, so
# the head seats and snugs before the grip gives way; the snug torque also stays clear of A7's
# 0.6-0.7 N m at the start of the twist (a snug torque of 0.6 N m was taken for a drop there).
# The target is one a full grip (235 N: 11 N m) could reach, seven times what this one holds.
name: bolt_m24_torque_weak_grip
description: M24 steel bolt to 10 N m with a 30 N grip; the pads slip (expected NOK)
seed: 26

object:
  kind: bolt
  size: M24
  material: steel
  pose:
    position_m: [-0.59529, -0.06836, 0.2780]

thread:
  friction_torque_nm: 0.3

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 30                      # weak: the pads hold 1.4 N m

demonstrator:
  twist_count: 4                   # the failure is in physics, not learning: fewer demonstrations

tightening:
  strategy: torque
  target_torque_nm: 10.0
  joint: hard
  seat_deg: 150
  snug_torque_nm: 1.0

expect:
  passed: false
