# M20x2.5 steel bolt tightened to a target torque on a hard joint, as a nutrunner would.
# The head meets the fixture face 200 deg into the 300 deg learned turn; past it the torque rises
# as ISO 5393 defines a hard joint (10 % to 100 % of the target within 30 deg), and the twist stops
# at the control step where A7's torque sensor reads 4 N m. A firm grip: the pads must hold it.
name: bolt_m20_steel_torque
description: M20 steel bolt tightened to 4 N m on a hard joint (torque stop, head seats at 200 deg)
seed: 20

object:
  kind: bolt
  size: M20
  material: steel
  pose:
    position_m: [-0.59529, 0.07266, 0.2780]

thread:
  friction_torque_nm: 0.6          # the running torque before the head seats

task:
  turn_deg: 300                    # the learned motion; the torque stop ends it near 228 deg
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 200

tightening:
  strategy: torque
  target_torque_nm: 4.0
  joint: hard
  seat_deg: 200
  snug_torque_nm: 1.2

expect:
  regrasps: 0
