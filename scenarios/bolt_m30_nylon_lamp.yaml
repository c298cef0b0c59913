# bolt_m30_nylon with an ellipsoid near the middle of the approach.
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: bolt_m30_nylon_lamp
description: M30 nylon bolt, 300 deg, an ellipsoid on the approach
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

obstacles:                         # an ellipsoid on the straight approach
  - name: lamp
    shape: ellipsoid
    position_m: [-0.5523, 0.22554, 0.42577]
    rpy_deg: [0.0, 0.0, 270.82]
    semi_axes_m: [0.0329, 0.0412, 0.0564]

expect:
  plain_dmp_collides: true       # the unobstructed DMP path must be flagged
  regrasps: 0                      # 300 deg fits A7's range: no regrasp
