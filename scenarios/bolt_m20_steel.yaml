# M20x2.5 steel hex bolt, 300 deg (at Table 1 row 4's actual end point, y > 0).
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: bolt_m20_steel
description: M20x2.5 steel hex bolt, 300 deg (at Table 1 row 4's actual end point, y > 0)
seed: 21

object:
  kind: bolt
  size: M20                        # thread.pitch_mm defaults to the ISO coarse pitch, 2.5 mm
  material: steel
  pose:
    position_m: [-0.59529, 0.07266, 0.2780]

thread:
  friction_torque_nm: 0.6

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

expect:
  regrasps: 0                      # 300 deg fits A7's range: no regrasp
