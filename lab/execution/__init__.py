"""Physical execution: approach, grasp by friction, threaded twist (with regrasps), release.

The planner says a skill should work; this stage shows in PyBullet whether it does. Nothing is
welded: no fixed constraint joins gripper and object, torque passes from the pads to the part by
friction and by form only, through force-limited finger motors that really reach the commanded
grip force. The twist's feasibility (A1..A7 ranges, the regrasp split, the end stop) is decided
before physics by ``lab.check.twist``; this package executes what it is given, one function per
phase (``phases``: approach, settle, descend, close, twist, release, turn_back, regrip, retract),
and talks to PyBullet only through ``lab.sim.runner.Runner``. What it measured is plain data in
``lab.measurements``, turned into the report's figures by ``run_figures`` (shared with
``playback``, which plays a trajectory file).

Entry points: :class:`ExecutionPlan`, :func:`execute` (an :class:`Execution`), and
`twist_plan` (the twist check ``execute`` would run), and
:func:`ideal_twist` for tests and benches that must not depend on the learner.
"""

from lab.execution.executor import Execution, execute, twist_plan
from lab.execution.plan import ExecutionPlan, ideal_twist

__all__ = ["Execution", "ExecutionPlan", "execute", "ideal_twist", "twist_plan"]
