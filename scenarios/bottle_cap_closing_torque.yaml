# The 28 mm PCO cap closed to a closing torque: its liner meets the neck's lip 300 deg into the
# 360 deg turn, in the second grip (A7's range forces a regrasp), and the twist stops at 1 N m.
name: bottle_cap_closing_torque
description: screw cap closed to 1 N m (liner seats at 300 deg, in the grip after the regrasp)
seed: 28

object:
  kind: bottle_cap
  pose:
    position_m: [-0.60, 0.16, 0.2770]

thread:
  friction_torque_nm: 0.15

task:
  turn_deg: 360
  start:
    position_m: [-0.40, 0.35, 0.52]

tightening:
  strategy: torque
  target_torque_nm: 1.0
  joint: hard
  seat_deg: 300
  snug_torque_nm: 0.4

expect:
  regrasps: 1
