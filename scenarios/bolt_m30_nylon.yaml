# The paper's teaching case: an M30x3.5 nylon bolt turned 300 deg (Li et al. 2024, section 4.1).
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: bolt_m30_nylon
description: M30x3.5 nylon hex bolt, the paper's teaching case, 300 deg
seed: 30

object:
  kind: bolt
  size: M30                        # thread.pitch_mm defaults to the ISO coarse pitch, 3.5 mm
  material: nylon
  pose:
    position_m: [-0.68226, 0.07435, 0.2780]

thread:
  friction_torque_nm: 0.5

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

expect:
  regrasps: 0                      # 300 deg fits A7's range: no regrasp
