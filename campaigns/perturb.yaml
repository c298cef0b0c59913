# Robustness of every scenario's skill to object pose, obstacle placement, friction and grip
# force, one axis at a time (the others nominal), with the nominal run of each scenario and
# seed as the failure floor. Obstacle axes act on scenarios that have obstacles (the faucet).
# World-only axes (obstacles, friction, grip force) reuse the skill learned for the scenario
# and seed; the object-pose axes change the demonstrations, so each of those runs learns anew.
# Run: lab campaign campaigns/perturb.yaml [--workers N] [--address ADDR] [--out DIR] [--resume]
name: perturb
description: object pose, obstacle placement, thread/valve friction and grip force, one at a time
seed: 2025
scenarios:
  - ../scenarios/bolt_m30_nylon.yaml
  - ../scenarios/bolt_m24_nylon.yaml
  - ../scenarios/bolt_m24_steel.yaml
  - ../scenarios/bolt_m20_nylon.yaml
  - ../scenarios/bolt_m20_steel.yaml
  - ../scenarios/bottle_cap.yaml
  - ../scenarios/faucet_obstacle.yaml
seeds: 5

perturbations:                     # axis: {values: [...]} or {range: [lo, hi], levels: n}
  object_dx_mm: {values: [-20, -10, 10, 20]}     # object position offset (base x)
  object_dy_mm: {values: [-20, -10, 10, 20]}     # object position offset (base y)
  object_yaw_deg: {values: [-30, -15, 15, 30]}   # about the object's axis
  object_tilt_deg: {values: [3, 6]}              # roll of the object axis
  obstacle_dy_mm: {values: [-30, -15, 15, 30]}   # every obstacle moved (world only)
  obstacle_dz_mm: {values: [-30, 30]}
  friction_scale: {values: [0.5, 1.5, 2.0, 3.0]} # thread or valve friction torque (world only)
  grip_force_scale: {values: [0.6, 0.8, 1.5, 2.0]}  # grip force per pad (world only)

plan:
  kind: grid
  sweep: each                      # one axis at a time; 'product' for the full factorial
  include_nominal: true            # the unperturbed run of each scenario and seed

budget:
  max_runs: 1000
  max_wall_s: null

record: failures
