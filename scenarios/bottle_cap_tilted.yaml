# The bottle cap on a fixture tilted 15 deg about the base x axis, one full turn in two grips.
# A cap is held by friction alone (no flats), so this is the test of the pads' static friction
# on a tilted thread: docs/traps.md, friction creep.
name: bottle_cap_tilted
description: screw cap on a 28 mm PCO bottle neck tilted 15 deg, one full turn (regrasp)
seed: 360

object:
  kind: bottle_cap
  pose:
    position_m: [-0.60, 0.16, 0.2770]
    rpy_deg: [15, 0, 0]            # the axis leans 15 deg towards -y

thread:
  friction_torque_nm: 0.15

task:
  turn_deg: 360
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 40

expect:
  regrasps: 1
