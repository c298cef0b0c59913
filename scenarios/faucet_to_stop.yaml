# A faucet opened exactly to its end stop: the turn equals object.end_stop_deg, and a handle at
# its stop (within the stated tolerance) is at the stop, not past it.
name: faucet_to_stop
description: quarter-turn faucet opened to its 90 deg end stop, no obstacle
seed: 91

object:
  kind: faucet                     # brass, end stop at 90 deg, 0.3 N m valve friction
  pose:
    position_m: [-0.55, -0.25, 0.2660]

task:
  turn_deg: 90                     # = object.end_stop_deg
  direction: ccw                   # opening the tap
  start:
    position_m: [-0.25, -0.45, 0.45]

grasp:
  force_n: 60

expect:
  regrasps: 0
