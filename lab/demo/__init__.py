"""Demonstrations: the scripted drag demonstrator and demonstration files.

Notation: a demonstration is the robot's measured TCP pose every ``sample_period_s`` in the base
frame: ``t (n,) s``, ``position (n, 3) m``, ``quat_xyzw (n, 4)``; ``pose6()`` adds roll, pitch,
yaw (scipy extrinsic ``"xyz"``, rad, unwrapped). Phases: ``approach`` (start pose to the
teaching pre-grasp) and ``twist`` (from the teaching grasp, turning about the object axis).
"""

from lab.demo.data import PHASES, Demonstration, DemoSet, Phase

__all__ = ["PHASES", "DemoSet", "Demonstration", "Phase"]
