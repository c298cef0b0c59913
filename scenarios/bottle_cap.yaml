# The paper's section 4.2: a plastic bottle cap screwed one full turn; A7 (+-175 deg) forces a regrasp.
# A scenario file states only what differs from the defaults: `lab show FILE` prints the resolved
# scenario with each value's source, and the schema (lab/scenario.py) documents every key.
name: bottle_cap
description: screw cap on a 28 mm PCO bottle neck, one full turn (360 deg, regrasp)
seed: 360

object:
  kind: bottle_cap                 # pp; thread.pitch_mm defaults to the PCO neck's 2.7 mm
  pose:
    position_m: [-0.60, 0.16, 0.2770]

thread:
  friction_torque_nm: 0.15

task:
  turn_deg: 360                    # more than A7's range: the executor plans regrasps
  start:
    position_m: [-0.40, 0.35, 0.52]

grasp:
  force_n: 40                      # a light plastic cap: enough for 0.15 N m

expect:
  regrasps: 1
