# The paper's section 4.3: turn a faucet 90 deg after avoiding an obstacle on the approach.
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: faucet_obstacle
description: quarter-turn faucet handle (90 deg) with an ellipsoid on the straight approach
seed: 90

object:
  kind: faucet                     # brass, end stop at 90 deg, 0.3 N m valve friction
  pose:
    position_m: [-0.55, -0.25, 0.2660]

task:
  turn_deg: 90
  direction: ccw                   # opening the tap
  start:
    position_m: [-0.25, -0.45, 0.45]

grasp:
  force_n: 60

obstacles:                         # on the straight path from start to pre-grasp
  - name: lamp
    shape: ellipsoid
    position_m: [-0.40, -0.35, 0.405]   # the middle of the straight start-to-pre-grasp line
    rpy_deg: [0.0, 0.0, 30.0]
    semi_axes_m: [0.05, 0.04, 0.06]

expect:
  selected_method: volume_dynamic  # the paper's choice (section 4.3): smallest error among the feasible
  regrasps: 0
  plain_dmp_collides: true         # the unobstructed DMP path must be flagged
