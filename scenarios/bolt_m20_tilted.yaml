# An M20 bolt on a fixture tilted 15 deg about the base x axis: approach, grasp, twist about the
# tilted axis and advance along it. The object frame is tilted with the fixture (rpy_deg).
name: bolt_m20_tilted
description: M20x2.5 nylon hex bolt on a fixture tilted 15 deg, 300 deg
seed: 1

object:
  kind: bolt
  size: M20                        # thread.pitch_mm defaults to the ISO coarse pitch, 2.5 mm
  material: nylon
  pose:
    position_m: [-0.59305, -0.07252, 0.2780]
    rpy_deg: [15, 0, 0]            # the axis leans 15 deg towards -y

thread:
  friction_torque_nm: 0.3

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

expect:
  regrasps: 0
