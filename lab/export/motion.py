"""The skill as an ordered list of geometric joint paths and dwells, before any timing.

The order and the moves are the executor's (``lab.execution.executor``): the selected
approach (its still tail trimmed), a settle hold, the descent along the object axis, then per
grip: close, the stroke, release and (between grips) the wrist's turn back; then the retract.
The descent, turn-back and retract paths come from the executor's own builder
(:func:`lab.execution.phases.axis_path`), and the stroke is the one the executor's twist phase
commands with no slip to correct (a file is open-loop: it cannot read the slip). Only the
shape is kept: the paths are timed afterwards by TOPP-RA (:mod:`lab.export.timing`).
Segments where the gripper acts are dwells: the arm holds still while the fingers move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lab.check.twist import AxisKinematics, Segment, TwistPlan
from lab.execution import phases
from lab.execution.executor import PAD_GAP_M
from lab.execution.paths import JointPath, trim_still_tail
from lab.models.objects import object_model
from lab.models.robot import robot_description
from lab.scenario import Scenario

#: Hold after the approach before the descent starts [s] (the executor settles until at rest;
#: a timed trajectory ends at rest, so a fixed hold takes its place).
SETTLE_DWELL_S = 0.2
#: Extra time a close dwell allows beyond the fingers' travel (open width to the part's grip
#: width) at the closing speed and the squeeze [s]: the pads must stall on the part and squeeze
#: it before the stroke starts.
CLOSE_SLACK_S = 0.3
#: Hold at the end of the retract [s] (the executor's retract holds this long too).
RETRACT_HOLD_S = 0.1
#: Stroke samples per degree of turn (at least 20 per stroke): the joint path of a stroke is
#: linear in the turn, so this resolves the axis kinematics' interpolation, not a curvature.
STROKE_SAMPLES_PER_DEG = 1.0


@dataclass(frozen=True)
class GripperCommand:
    """What the gripper is told at the start of a dwell: ``close`` (to width 0, stalling on
    the part at ``force_n`` per pad) or ``open`` (to ``width_m`` between the pads)."""

    action: str
    width_m: float
    speed_m_s: float
    force_n: float


@dataclass(frozen=True, eq=False)
class MotionSegment:
    """One phase (a ``lab.measurements.PHASES`` label): a geometric path ``q (k,7)`` rad to be
    timed (``dwell_s == 0``), or a dwell of ``dwell_s`` at ``q[0]`` (``k == 1``).

    ``gripper`` is issued when the segment starts; ``max_velocity`` (7,) rad/s, when given,
    and ``max_acceleration`` (7,) rad/s² tighten the limits of this segment (a stroke keeps the
    learned twist's pace).
    """

    phase: str
    q: np.ndarray
    dwell_s: float = 0.0
    gripper: GripperCommand | None = None
    max_velocity: np.ndarray | None = None
    max_acceleration: np.ndarray | None = None

    @property
    def is_dwell(self) -> bool:
        return self.dwell_s > 0.0


def finger_opening_m(scenario: Scenario) -> float:
    """Per-finger opening of the open gripper [m], the executor's (part radius + pad gap)."""
    r = robot_description()
    return min(object_model(scenario).part_radius_m + PAD_GAP_M, r.finger_stroke_m)


def stroke_path(
    kin: AxisKinematics, seg: Segment, lead: float, advance: float, psi: float
) -> np.ndarray:
    """Joint path ``(k,7)`` of one gripped stroke: A7 turns from ``seg.angle0`` to
    ``seg.angle1`` about the axis and A1..A6 follow the thread's advance ``lead`` m/rad,
    starting at height ``advance`` m and yaw ``psi`` rad (the twist phase's command, no slip)."""
    turn = seg.angle1 - seg.angle0
    n = max(math.ceil(abs(math.degrees(turn)) * STROKE_SAMPLES_PER_DEG), 20)
    u = np.linspace(0.0, 1.0, n + 1) * turn
    return np.array([kin.q(advance + lead * a, psi + a) for a in u])


def stroke_limits(
    plan: TwistPlan, max_speed: np.ndarray, max_accel: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Speed (7,) rad/s and acceleration (7,) rad/s² limits of a stroke: A7 no faster and no
    more abrupt than the learned profile's peaks (its speed already within the wrist's share
    of the data sheet, ``lab.check.twist``), so the file turns at the skill's pace rather than
    time-optimally. Why: while the pads hold the part, a time-optimal stroke's acceleration
    steps (4 to 5 times the learned peak) load the wrist against the thread; on the tilted
    bolt they saturated A6 (40 Nm)."""
    p = plan.profile
    rate = np.gradient(p.angle, p.t)
    v = np.array(max_speed, dtype=float)
    a = np.array(max_accel, dtype=float)
    v[6] = min(v[6], float(np.max(np.abs(rate))))
    a[6] = min(a[6], float(np.max(np.abs(np.gradient(rate, p.t)))))
    return v, a


def _dwell(
    phase: str, q: np.ndarray, seconds: float, cmd: GripperCommand | None = None
) -> MotionSegment:
    return MotionSegment(phase, np.asarray(q, dtype=float)[None, :], seconds, cmd)


def skill_segments(
    scenario: Scenario,
    approach_q: np.ndarray,
    plan: TwistPlan,
    timing_speed: np.ndarray,
    timing_accel: np.ndarray,
) -> list[MotionSegment]:
    """The whole skill, start to retract, as motion and dwell segments in execution order.

    ``approach_q (n,7)`` rad is the selected candidate's checked joint path, ``plan`` the
    executable twist plan for it, ``timing_speed`` (7,) rad/s and ``timing_accel`` (7,) rad/s²
    the limits the export is timed to (the strokes' A7 is capped further by
    :func:`stroke_limits`).
    """
    if not plan.executable:
        raise ValueError("the twist plan is not executable: " + "; ".join(plan.failures))
    r = robot_description()
    q_app = np.asarray(approach_q, dtype=float)
    t_dummy = np.linspace(0.0, 1.0, len(q_app))
    approach = trim_still_tail(JointPath(t_dummy, q_app), phases.APPROACH_TAIL_RAD).q
    opening = finger_opening_m(scenario)
    width = 2.0 * opening
    F = float(scenario.grasp.force_n)
    close_speed = float(scenario.grasp.close_speed_m_s)
    travel = max(opening - 0.5 * object_model(scenario).grip_width_m, PAD_GAP_M)
    close_s = travel / close_speed + phases.SQUEEZE_S + CLOSE_SLACK_S
    close = GripperCommand("close", 0.0, close_speed, F)
    release = GripperCommand("open", width, phases.FINGER_OPEN_SPEED_M_S, r.finger_force_n)
    kin, segments = plan.kinematics, plan.segments.segments
    lead = object_model(scenario).lead_m_per_rad(scenario.thread)
    h_pre = scenario.task.pregrasp_height_m
    out = [
        MotionSegment("approach", approach, gripper=release),
        _dwell("settle", approach[-1], SETTLE_DWELL_S),
    ]
    psi, advance = kin.psi_ref, 0.0
    stroke_v, stroke_a = stroke_limits(plan, timing_speed, timing_accel)
    for i, seg in enumerate(segments):
        if i == 0:
            out.append(
                MotionSegment(
                    "descend", phases.axis_path(kin, h_pre, advance, psi, seg.psi0, r.max_speed).q
                )
            )
        psi = seg.psi0
        q_grip = kin.q(advance, psi)
        out.append(_dwell("close" if i == 0 else "regrip", q_grip, close_s, close))
        q = stroke_path(kin, seg, lead, advance, psi)
        out.append(MotionSegment("twist", q, max_velocity=stroke_v, max_acceleration=stroke_a))
        turn = seg.angle1 - seg.angle0
        psi, advance = psi + turn, advance + lead * turn
        out.append(_dwell("release", q[-1], phases.STROKE_HOLD_S + phases.RELEASE_S, release))
        if seg.turn_back_rad != 0.0:
            back = phases.axis_path(
                kin, advance, advance, psi, psi - seg.turn_back_rad, r.max_speed
            )
            out.append(MotionSegment("turn_back", back.q))
            psi -= seg.turn_back_rad
    retract = phases.axis_path(kin, advance, advance + h_pre, psi, psi, r.max_speed).q
    out.append(MotionSegment("retract", retract))
    out.append(_dwell("retract", retract[-1], RETRACT_HOLD_S))
    return out
