"""Joint position, speed and acceleration limits of a timed joint path, in plain words.

Why here and not in the simulator: PyBullet neither enforces URDF velocity limits under
POSITION_CONTROL nor treats joint limits as hard stops (docs/traps.md), so a plan must be
proven inside them before it is executed. The limits are the robot description's
(:mod:`lab.models.robot`, read from the URDF); the data sheet gives no acceleration limits, so
accelerations are measured and only checked when a limit is supplied.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lab.models.robot import RobotDescription, robot_description

__all__ = [
    "LIMIT_TOLERANCE",
    "SPEED_FRACTION",
    "JointLimits",
    "LimitReport",
    "at_limit",
    "check_limits",
    "joint_rates",
    "over_limit",
    "speed_time_scale",
]

#: The one tolerance of every comparison of a measured or planned figure with a limit (joint
#: speeds, torques, positions): a share of the limit's magnitude. Finite differences and the
#: physics' last digits put a figure that sits exactly on its limit a hair above or below it;
#: within this it counts as at the limit, not past it (the end stops' own tolerance,
#: ``lab.models.objects.END_STOP_TOLERANCE_DEG``, is the same idea for the object's stop).
LIMIT_TOLERANCE = 0.005
#: Planned paths are timed so no joint's peak speed exceeds this share of its data-sheet
#: limit: the margin left for the drives' tracking overshoot (the executor times its moves
#: to the same share).
SPEED_FRACTION = 0.8


def over_limit(value: float, limit: float) -> bool:
    """``value`` past ``limit`` (both >= 0) by more than :data:`LIMIT_TOLERANCE` of it."""
    return bool(value > abs(limit) * (1.0 + LIMIT_TOLERANCE))


def at_limit(value: float, limit: float) -> bool:
    """``value`` at ``limit`` (both >= 0) within :data:`LIMIT_TOLERANCE`, or past it: how a
    force-capped drive shows saturation (its torque cannot pass the cap)."""
    return bool(value >= abs(limit) * (1.0 - LIMIT_TOLERANCE))


def speed_time_scale(peak_speed_ratio: float, fraction: float = SPEED_FRACTION) -> float:
    """Factor (>= 1) by which to stretch a path's time so its peak speed ratio (max of
    ``|q̇| / q̇_max``) becomes at most ``fraction``: speeds scale with 1 / factor."""
    return max(1.0, float(peak_speed_ratio) / fraction)


#: Largest joint change between neighbouring waypoints (rad) before the path counts as a jump
#: (an IK branch change): 200 waypoints of a smooth approach move a joint well under 1° each.
JUMP_RAD = math.radians(10.0)


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Limits of the 7 arm joints: positions (rad), speeds (rad/s), accelerations (rad/s²).

    ``max_accel`` is ``None`` when there is no data-sheet value (then accelerations are only
    reported, not checked).
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    max_speed: np.ndarray
    max_accel: np.ndarray | None = None

    @classmethod
    def from_robot(cls, robot: RobotDescription | None = None) -> JointLimits:
        """The arm's position and speed limits (default: the lab's robot)."""
        robot = robot_description() if robot is None else robot
        return cls(robot.axis_names, robot.lower, robot.upper, robot.max_speed)


@dataclass(frozen=True)
class LimitReport:
    """What the limit checks found on one timed joint path.

    ``peak_speed_ratio`` is max over joints and time of ``|q̇| / q̇_max`` (> 1 is too fast;
    slowing the path in time by that factor makes it fit). Reasons name joint, value, limit
    and time, the worst instance per joint and kind.
    """

    within_limits: bool
    within_speed_limits: bool
    within_accel_limits: bool
    continuous: bool
    peak_speed_ratio: float
    peak_accel_rad_s2: float
    max_step_rad: float
    reasons: list[str]


def joint_rates(t: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint speeds and accelerations by finite differences: t (n,) s, q (n, 7) rad ->
    (n, 7) rad/s, (n, 7) rad/s² (second-order accurate, non-uniform spacing allowed)."""
    qd = np.gradient(q, t, axis=0, edge_order=2)
    qdd = np.gradient(qd, t, axis=0, edge_order=2)
    return qd, qdd


def _position_reasons(
    t: np.ndarray, q: np.ndarray, limits: JointLimits, margin_rad: float
) -> list[str]:
    """One reason per joint that leaves its range shrunk by ``margin_rad`` (worst sample)."""
    reasons: list[str] = []
    lo = limits.lower + margin_rad
    hi = limits.upper - margin_rad
    m_deg = math.degrees(margin_rad)
    for j, name in enumerate(limits.names):
        over = q[:, j] - hi[j]
        under = lo[j] - q[:, j]
        excess = np.maximum(over, under)
        k = int(np.argmax(excess))
        if excess[k] > 0:
            side = limits.upper[j] if over[k] >= under[k] else limits.lower[j]
            sign = "−" if side > 0 else "+"
            reasons.append(
                f"{name} at {math.degrees(q[k, j]):.1f}° exceeds {math.degrees(side):.0f}° "
                f"{sign} {m_deg:g}° margin at t = {t[k]:.2f} s"
            )
    return reasons


def _jump_reason(
    t: np.ndarray, q: np.ndarray, limits: JointLimits, jump_rad: float
) -> tuple[float, str | None]:
    """Largest joint step between waypoints, and the reason when it is a branch change."""
    steps = np.abs(np.diff(q, axis=0)) if len(q) > 1 else np.zeros((0, q.shape[1]))
    max_step = float(steps.max(initial=0.0))
    if max_step <= jump_rad:
        return max_step, None
    k, j = np.unravel_index(int(np.argmax(steps)), steps.shape)
    return max_step, (
        f"IK jumps by {math.degrees(steps[k, j]):.1f}° in {limits.names[j]} between "
        f"t = {t[k]:.2f} s and {t[k + 1]:.2f} s (> {math.degrees(jump_rad):g}°: a branch "
        f"change)"
    )


def _speed_reasons(t: np.ndarray, qd: np.ndarray, limits: JointLimits) -> tuple[float, list[str]]:
    """Peak speed ratio over all joints, and one reason per joint over its speed limit."""
    reasons: list[str] = []
    ratio = np.abs(qd) / limits.max_speed
    peak = float(ratio.max(initial=0.0))
    for j, name in enumerate(limits.names):
        k = int(np.argmax(ratio[:, j]))
        if over_limit(ratio[k, j], 1.0):
            slow = ratio[:, j] > 1.0 + LIMIT_TOLERANCE
            reasons.append(
                f"{name} at {math.degrees(abs(qd[k, j])):.1f}°/s exceeds "
                f"{math.degrees(limits.max_speed[j]):.0f}°/s at t = {t[k]:.2f} s "
                f"(too fast for {np.count_nonzero(slow)} of {len(t)} waypoints)"
            )
    return peak, reasons


def _accel_reasons(t: np.ndarray, qdd: np.ndarray, limits: JointLimits) -> list[str]:
    """One reason per joint over its acceleration limit (none when no limits are given)."""
    reasons: list[str] = []
    if limits.max_accel is not None:
        aratio = np.abs(qdd) / limits.max_accel
        for j, name in enumerate(limits.names):
            k = int(np.argmax(aratio[:, j]))
            if over_limit(aratio[k, j], 1.0):
                reasons.append(
                    f"{name} accelerates at {math.degrees(abs(qdd[k, j])):.0f}°/s² "
                    f"(> {math.degrees(limits.max_accel[j]):.0f}°/s²) at t = {t[k]:.2f} s"
                )
    return reasons


def check_limits(
    t: np.ndarray,
    q: np.ndarray,
    limits: JointLimits,
    margin_rad: float,
    jump_rad: float = JUMP_RAD,
) -> LimitReport:
    """Check a timed joint path: t (n,) s, q (n, 7) rad, position margin inside each limit."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    reasons = _position_reasons(t, q, limits, margin_rad)
    within = not reasons
    max_step, jump = _jump_reason(t, q, limits, jump_rad)
    continuous = jump is None
    if jump is not None:
        reasons.append(jump)
    if len(t) >= 3:
        qd, qdd = joint_rates(t, q)
    else:
        qd = qdd = np.zeros_like(q)
    peak, speed = _speed_reasons(t, qd, limits)
    fast = over_limit(peak, 1.0)
    reasons.extend(speed)
    peak_acc = float(np.abs(qdd).max(initial=0.0))
    accel = _accel_reasons(t, qdd, limits)
    acc_ok = not accel
    reasons.extend(accel)
    return LimitReport(within, not fast, acc_ok, continuous, peak, peak_acc, max_step, reasons)
