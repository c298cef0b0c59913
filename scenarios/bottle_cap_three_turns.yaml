# The bottle cap screwed three full turns: 1080 deg, the schema's longest, taught as one 216 deg
# stroke and executed in five grips. Five grips add up whatever each one loses or gains, so
# this holds the pads to their stroke (docs/traps.md, friction creep).
name: bottle_cap_three_turns
description: screw cap on a 28 mm PCO bottle neck, three full turns (1080 deg, five grips)
seed: 360

object:
  kind: bottle_cap
  pose:
    position_m: [-0.60, 0.16, 0.2770]

thread:
  friction_torque_nm: 0.15

task:
  turn_deg: 1080
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 40

expect:
  regrasps: 4
