# The paper's M30 teaching case with the bolt turned 30 deg about its axis. A hex offers a grip
# every 60 deg, and a 300 deg stroke fits the wrist (A7, +-175 deg) only from a 46 deg window of
# start yaws: here no grip of the hex leaves A7 room for one stroke. The teacher turns it in two
# 150 deg strokes, as a person would (grip, turn, let go, turn back, grip again); the learner
# learns the 150 deg stroke and the executor repeats it.
name: bolt_m30_nylon_yawed
description: M30x3.5 nylon hex bolt yawed 30 deg, 300 deg in two strokes
seed: 31

object:
  kind: bolt
  size: M30                        # thread.pitch_mm defaults to the ISO coarse pitch, 3.5 mm
  material: nylon
  pose:
    position_m: [-0.68226, 0.07435, 0.2780]
    rpy_deg: [0, 0, -30]           # the hex flats 30 deg off the shipped bolt's

thread:
  friction_torque_nm: 0.5

task:
  turn_deg: 300
  start:
    position_m: [-0.40, 0.35, 0.52]

expect:
  regrasps: 1                      # two strokes of 150 deg
