# A cap gripped without a stated yaw: a round cap can be gripped at any yaw, so the lab grips
# where A7 has the most room for the twist, and a 300 deg turn needs no regrasp.
name: bottle_cap_free_yaw
description: screw cap on a 28 mm PCO neck, 300 deg, grip yaw chosen by the lab (no regrasp)
seed: 301

object:
  kind: bottle_cap                 # pp; thread.pitch_mm defaults to the PCO neck's 2.7 mm
  pose:
    position_m: [-0.60, 0.16, 0.2770]

thread:
  friction_torque_nm: 0.15

task:
  turn_deg: 300                    # no task.grasp_yaw_deg: the lab centres the stroke in A7
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 40                      # a light plastic cap: enough for 0.15 N m

expect:
  regrasps: 0
