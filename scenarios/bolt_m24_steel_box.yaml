# bolt_m24_steel with a rotated box-like obstacle near the middle of the approach.
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: bolt_m24_steel_box
description: M24 steel bolt, 300 deg, a rotated box on the approach
seed: 25

object:
  kind: bolt
  size: M24                        # thread.pitch_mm defaults to the ISO coarse pitch, 3 mm
  material: steel
  pose:
    position_m: [-0.59529, -0.06836, 0.2780]

thread:
  friction_torque_nm: 0.8

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

obstacles:                         # a box-like superquadric across the straight approach
  - name: crate
    shape: superquadric
    exponents: [4, 4, 4]
    position_m: [-0.50905, 0.12324, 0.45392]
    rpy_deg: [0.0, 0.0, 275.76]
    semi_axes_m: [0.0317, 0.0535, 0.0535]

expect:
  plain_dmp_collides: true       # the unobstructed DMP path must be flagged
  regrasps: 0                      # 300 deg fits A7's range: no regrasp
