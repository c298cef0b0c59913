"""The PyBullet side of the lab: robot model, IK service, object bodies, world, screw thread and
the per-step runner of an execution. The execution package (``lab.execution``) and the twist
check (``lab.check.twist``) reach PyBullet only through these modules; outside ``lab/sim/``,
``lab/demo/demonstrator.py`` and ``lab/pipeline.py`` (which owns the run's client) import it too.
"""
