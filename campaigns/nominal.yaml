# Every scenario under 20 seeds drawn from the campaign seed, nothing perturbed: the success
# rate of each skill over seeds, and so the failure floor every perturbation is measured against.
# Run: lab campaign campaigns/nominal.yaml [--workers N] [--address ADDR] [--out DIR] [--resume]
name: nominal
description: every scenario, 20 seeds, no perturbation (the nominal failure floor)
seed: 2024                         # the campaign seed: the 20 scenario seeds are drawn from it

scenarios:                         # relative to this file's folder
  - ../scenarios/bolt_m30_nylon.yaml
  - ../scenarios/bolt_m24_nylon.yaml
  - ../scenarios/bolt_m24_steel.yaml
  - ../scenarios/bolt_m20_nylon.yaml
  - ../scenarios/bolt_m20_steel.yaml
  - ../scenarios/bottle_cap.yaml
  - ../scenarios/faucet_obstacle.yaml
  - ../scenarios/faucet_to_stop.yaml
  - ../scenarios/bolt_m20_tilted.yaml
  - ../scenarios/bolt_m24_720.yaml
  - ../scenarios/bottle_cap_free_yaw.yaml
  - ../scenarios/bolt_m24_steel_box.yaml
  - ../scenarios/bolt_m30_nylon_lamp.yaml
  - ../scenarios/bolt_m20_steel_torque.yaml
  - ../scenarios/bolt_m24_soft_torque_angle.yaml
  - ../scenarios/bottle_cap_closing_torque.yaml
  - ../scenarios/bolt_m30_nylon_yawed.yaml
  - ../scenarios/bolt_m20_tilted_y20.yaml
  - ../scenarios/bottle_cap_tilted.yaml
  - ../scenarios/bottle_cap_three_turns.yaml
  # Left out: the scenarios that must fail (bolt_m24_weak_grip, bolt_m24_torque_weak_grip,
  # bolt_m20_steel_hooded); they say nothing about a skill's success rate.
seeds: 20                          # a count (drawn from 'seed') or a list of seeds

perturbations: {}                  # none: every run is a nominal run
plan: {kind: grid}

budget:
  max_runs: 450                    # a plan with more runs is refused
  max_wall_s: null                 # no run starts after this many seconds (null: no limit)

record: failures                   # keep the Rerun recording of failed runs only (all | none)
