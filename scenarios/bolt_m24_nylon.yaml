# M24x3 nylon hex bolt, 300 deg (Table 1 target 2).
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: bolt_m24_nylon
description: M24x3 nylon hex bolt, 300 deg (Table 1 target 2)
seed: 24

object:
  kind: bolt
  size: M24                        # thread.pitch_mm defaults to the ISO coarse pitch, 3 mm
  material: nylon
  pose:
    position_m: [-0.68362, -0.07351, 0.2780]

thread:
  friction_torque_nm: 0.4

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

expect:
  regrasps: 0                      # 300 deg fits A7's range: no regrasp
