# M20x2.5 nylon hex bolt, 300 deg (Table 1 target 3).
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: bolt_m20_nylon
description: M20x2.5 nylon hex bolt, 300 deg (Table 1 target 3)
seed: 20

object:
  kind: bolt
  size: M20                        # thread.pitch_mm defaults to the ISO coarse pitch, 2.5 mm
  material: nylon
  pose:
    position_m: [-0.59305, -0.07252, 0.2780]

thread:
  friction_torque_nm: 0.3

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

expect:
  regrasps: 0                      # 300 deg fits A7's range: no regrasp
