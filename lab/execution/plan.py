"""What the executor is given: the checked approach, the learned twist, its checked twist plan."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from lab.check.twist import TwistPlan, stroke_count
from lab.models.objects import object_model
from lab.scenario import Scenario


@dataclass(frozen=True)
class ExecutionPlan:
    """What to execute.

    ``approach_t (n,)`` s and ``approach_q (n,7)`` rad: the selected candidate's joint path from
    the checker, ending at the pre-grasp. ``twist_T (m,4,4)`` TCP poses in the base frame of
    the learned twist already transferred to this object's start pose (paper Eq. 12, see
    :func:`lab.learn.transfer.transfer_rigid`), ``twist_t (m,)`` s. ``approach_goal`` (3,) m
    is ``g`` of Eq. 11 (default: the scenario's pre-grasp position). ``twist`` is the twist's
    feasibility check (:func:`lab.check.twist.check_twist`); when it is None, ``execute`` runs
    that check itself before the first step (with ``allow_regrasp``: False makes a turn beyond
    A7's range a rejected plan instead of a regrasp plan), repeating the twist ``strokes`` times
    (default :func:`lab.check.twist.stroke_count`; a learned stroke is repeated
    :func:`lab.check.twist.taught_strokes` times).
    """

    approach_t: np.ndarray
    approach_q: np.ndarray
    twist_t: np.ndarray
    twist_T: np.ndarray
    approach_goal: np.ndarray | None = None
    allow_regrasp: bool = True
    twist: TwistPlan | None = None
    strokes: int | None = None


def ideal_twist(
    scenario: Scenario,
    turn_deg: float | None = None,
    duration_s: float = 4.0,
    sample_period_s: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """An ideal twist curve (what a perfect demonstrator would teach) for this object.

    A minimum-jerk rotation by ``turn_deg`` (default: one stroke of the task's turn,
    :func:`lab.check.twist.stroke_count`) in the task's sense about the
    object axis, the TCP following the thread's advance, sampled like a demonstration.
    Returns ``t (m,)`` s and ``T (m,4,4)`` TCP poses in the base frame. For tests and benches
    that must not depend on the learner.
    """
    stroke = scenario.task.turn_deg / stroke_count(scenario)
    turn = math.radians(stroke if turn_deg is None else turn_deg)
    t = np.arange(0.0, duration_s + 1e-9, sample_period_s)
    s = t / t[-1]
    phi = scenario.turn_sign * turn * (10 * s**3 - 15 * s**4 + 6 * s**5)
    lead = object_model(scenario).lead_m_per_rad(scenario.thread)
    T0 = scenario.T_base_grasp()
    axis = scenario.T_base_object()[:3, 2]
    out = np.tile(np.eye(4), (t.size, 1, 1))
    for i, a in enumerate(phi):
        R = Rotation.from_rotvec(axis * a).as_matrix()
        out[i, :3, :3] = R @ T0[:3, :3]
        out[i, :3, 3] = T0[:3, 3] + axis * lead * a
    return t, out
