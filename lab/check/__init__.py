"""Candidate checks: IK, joint limits and speeds, FCL clearance, self-collision, selection.

Notation: ``t (W,) s`` waypoint times, ``q (W, 7) rad`` joint path (A1..A7), TCP positions
``(W, 3) m`` and poses ``T_base_x`` in the robot base frame (the world frame), quaternions
``xyzw``. Distances are in m; a negative distance is a penetration depth. Body names are the
URDF link names without the ``iiwa_`` prefix (``link_5``, ``gripper_base``, ``finger_left``),
scene bodies keep their scenario / world names (``lamp``, ``fixture``).

Entry points: :func:`check_candidates` (one :class:`CandidateCheck` per method) and
:func:`select_candidate` (a :class:`Selection`).
"""

from lab.check.checker import CandidateCheck, check_candidates, resample_candidate
from lab.check.collision_model import Body, Primitive, RobotCollisionModel, parse_urdf
from lab.check.limits import JointLimits, check_limits
from lab.check.scene import Scene, StaticBody, build_scene
from lab.check.selection import Selection, select_candidate

__all__ = [
    "Body",
    "CandidateCheck",
    "JointLimits",
    "Primitive",
    "RobotCollisionModel",
    "Scene",
    "Selection",
    "StaticBody",
    "build_scene",
    "check_candidates",
    "check_limits",
    "parse_urdf",
    "resample_candidate",
    "select_candidate",
]
