# The tilted M20 with its fixture tilted 20 deg about the base +y axis instead of 15 deg about x:
# the axis leans towards the robot's base (+x). Before the pad contacts
# were kept fresh and the arm made soft across the axis, A4 saturated here at 110 N m mid-twist
# (docs/traps.md, "The arm and the thread fight through the pads").
name: bolt_m20_tilted_y20
description: M20x2.5 nylon hex bolt on a fixture tilted 20 deg about +y, 300 deg
seed: 1

object:
  kind: bolt
  size: M20                        # thread.pitch_mm defaults to the ISO coarse pitch, 2.5 mm
  material: nylon
  pose:
    position_m: [-0.59305, -0.07252, 0.2780]
    rpy_deg: [0, 20, 0]            # the axis leans 20 deg towards +x

thread:
  friction_torque_nm: 0.3

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]
