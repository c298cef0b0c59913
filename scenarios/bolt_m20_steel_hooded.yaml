# Expected to FAIL: bolt_m20_steel with a rotated box-like hood over its pre-grasp pose, so no
# approach exists (the goal itself is inside the obstacle). The lab must say so, with each
# candidate's reason, and exit 1 without executing (tests/scenarios/test_obstacle_routes.py).
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: bolt_m20_steel_hooded
description: M20 steel bolt under a box-like hood that holds the pre-grasp; no approach (expected FAIL)
seed: 21

object:
  kind: bolt
  size: M20
  material: steel
  pose:
    position_m: [-0.59529, 0.07266, 0.2780]

thread:
  friction_torque_nm: 0.6

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

obstacles:                         # centred 30 mm above the pre-grasp TCP, which it holds
  - name: hood
    shape: superquadric
    exponents: [4, 4, 4]
    position_m: [-0.59529, 0.07266, 0.39208]
    rpy_deg: [0.0, 0.0, 35.0]
    semi_axes_m: [0.06, 0.06, 0.05]

expect:
  passed: false                    # no feasible approach candidate: exit 1, nothing executed
