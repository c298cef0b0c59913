"""Export the verified skill as one timed joint trajectory a real controller can execute.

Why a package of its own: the lab proves a skill in physics, but a real iiwa needs a file, and
that file must be the thing that is proven. The stages, one module each:

- ``replan``: re-plan a report's (or a scenario's) run deterministically, up to the checked
  approach and the twist plan, and refuse a report the re-plan does not reproduce;
- ``motion``: the selected approach, the descent, each grip stroke and regrasp move and the
  retract as geometric joint paths, with dwell segments where the gripper acts;
- ``limits`` and ``timing``: TOPP-RA time-parameterisation of every motion under the iiwa's
  speed and acceleration limits times the scenario's ``checks.speed_fraction``;
- ``trajectory`` and ``formats``: the sampled trajectory and its files (ROS 2
  ``JointTrajectory`` YAML, CSV at a fixed rate, JSON), written atomically and read back;
- ``verify`` and ``certificate``: the limits, the spline's overshoot and the FCL clearance of
  the densely sampled file, and the verdict of playing that file in PyBullet
  (:mod:`lab.execution.playback`).

Entry points: :func:`lab.export.command.export_command` (``lab export``) and
:func:`lab.export.run.run_trajectory` (``lab run --trajectory``). docs/export.md.
"""
