# Two full turns of an M24 bolt: more than one grip can turn, so the demonstrator teaches one
# 240 deg stroke, the learner learns it, and the executor repeats it three times with a regrasp
# between strokes (hold, open, turn back, close, continue). The report's execution.grips lists
# each grip's turn, advance, slip and regrasp disturbance.
name: bolt_m24_720
description: M24x3 nylon hex bolt turned 720 deg in three strokes (two regrasps)
seed: 720

object:
  kind: bolt
  size: M24                        # thread.pitch_mm defaults to the ISO coarse pitch, 3 mm
  material: nylon
  pose:
    position_m: [-0.68362, -0.07351, 0.2780]

thread:
  friction_torque_nm: 0.4

task:
  turn_deg: 720                    # three 240 deg strokes; no task.grasp_yaw_deg: the lab chooses
  start:
    position_m: [-0.40, 0.35, 0.52]

expect:
  regrasps: 2
