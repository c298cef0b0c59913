# M24x3 steel bolt on a soft joint (a gasket), tightened by torque-angle: run to the snug torque,
# then turn 180 deg more and check the final torque lies in its window. A soft joint in ISO 5393's
# sense needs 324 deg from 10 % to 100 % of its target, so the final torque comes from the angle.
name: bolt_m24_soft_torque_angle
description: M24 steel bolt, soft joint, torque-angle (snug 1.2 N m, then 180 deg, window 2.2-2.6 N m)
seed: 24

object:
  kind: bolt
  size: M24
  material: steel
  pose:
    position_m: [-0.59529, -0.06836, 0.2780]

thread:
  friction_torque_nm: 0.8

task:
  turn_deg: 300                    # seat 30 + snug ~60 + 180 deg past snug, inside the learned turn
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 150

tightening:
  strategy: torque_angle
  target_torque_nm: 2.4            # nominal final torque: sizes the soft class's rate
  joint: soft
  seat_deg: 30
  snug_torque_nm: 1.2
  final_angle_deg: 180
  torque_window_nm: [2.2, 2.6]

expect:
  regrasps: 0
