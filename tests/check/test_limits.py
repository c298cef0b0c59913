"""Limit checks name the joint, the value, the limit and the time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lab.check.limits import (
    LIMIT_TOLERANCE,
    SPEED_FRACTION,
    JointLimits,
    at_limit,
    check_limits,
    over_limit,
    speed_time_scale,
)
from lab.models.robot import robot_description

LIMITS = JointLimits.from_robot()
MARGIN = math.radians(2.0)


def _path(n: int = 101, duration: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, duration, n)
    q = np.tile(np.radians([10, 30, -20, -80, 5, 60, 0]), (n, 1))
    return t, q


def test_limits_are_the_robot_descriptions() -> None:
    robot = robot_description()
    assert LIMITS.names == ("A1", "A2", "A3", "A4", "A5", "A6", "A7")
    for mine, theirs in ((LIMITS.lower, robot.lower), (LIMITS.upper, robot.upper),
                         (LIMITS.max_speed, robot.max_speed)):  # fmt: skip
        np.testing.assert_array_equal(mine, theirs)


def test_a_quiet_path_passes() -> None:
    t, q = _path()
    rep = check_limits(t, q, LIMITS, MARGIN)
    assert rep.within_limits and rep.within_speed_limits and rep.continuous
    assert rep.reasons == [] and rep.peak_speed_ratio == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    ("joint", "peak_deg", "limit_text"),
    [(3, 121.3, "exceeds 120° − 2° margin"), (1, -119.0, "exceeds -120° + 2° margin"),
     (6, 174.0, "exceeds 175° − 2° margin")],
    ids=["A4_upper", "A2_lower_in_margin", "A7_upper"],
)  # fmt: skip
def test_position_violation_names_joint_value_limit_and_time(joint, peak_deg, limit_text) -> None:
    t, q = _path()
    bump = np.exp(-(((t - 1.2) / 0.1) ** 2))  # peaks at t = 1.2 s
    q[:, joint] = q[0, joint] + bump * (math.radians(peak_deg) - q[0, joint])
    rep = check_limits(t, q, LIMITS, MARGIN)
    assert not rep.within_limits
    (reason,) = [r for r in rep.reasons if "margin" in r]
    assert reason == f"A{joint + 1} at {peak_deg:.1f}° {limit_text} at t = 1.20 s"


def test_speed_violation_names_joint_speed_limit_and_time() -> None:
    t, q = _path(n=201, duration=2.0)
    # A1 swings 60° in 0.5 s (cosine profile): peak 60° * pi / (2 * 0.5 s) = 188.5°/s at 1.0 s.
    s = np.clip((t - 0.75) / 0.5, 0, 1)
    q[:, 0] += math.radians(60.0) * 0.5 * (1 - np.cos(np.pi * s))
    rep = check_limits(t, q, LIMITS, MARGIN)
    assert rep.within_limits and not rep.within_speed_limits
    peak = 60 * math.pi / 2 / 0.5
    assert rep.peak_speed_ratio == pytest.approx(peak / 98, rel=2e-3)
    (reason,) = rep.reasons
    # Finite differences on a 10 ms grid read the peak 0.1°/s low.
    assert reason.startswith("A1 at 188.4°/s exceeds 98°/s at t = 1.00 s (too fast for")


def test_a_jump_between_neighbours_is_a_branch_change() -> None:
    t, q = _path()
    q[60:, 2] += math.radians(25.0)
    rep = check_limits(t, q, LIMITS, MARGIN)
    assert not rep.continuous
    assert any(
        r.startswith("IK jumps by 25.0° in A3 between t = 1.18 s and 1.20 s") for r in rep.reasons
    )


def test_acceleration_is_checked_only_with_a_limit() -> None:
    t, q = _path(n=201)
    q[:, 4] += 0.5 * np.sin(2 * np.pi * t)  # peak 0.5 (2 pi)^2 = 19.7 rad/s²
    free = check_limits(t, q, LIMITS, MARGIN)
    assert free.within_accel_limits and free.peak_accel_rad_s2 == pytest.approx(19.7, rel=0.01)
    strict = JointLimits(
        LIMITS.names, LIMITS.lower, LIMITS.upper, LIMITS.max_speed, np.full(7, 10.0)
    )
    rep = check_limits(t, q, strict, MARGIN)
    assert not rep.within_accel_limits
    assert any(r.startswith("A5 accelerates at") for r in rep.reasons)


def test_comparisons_with_a_limit_allow_the_stated_tolerance() -> None:
    assert not over_limit(180.0, 180.0) and not over_limit(180.0 * (1 + LIMIT_TOLERANCE), 180.0)
    assert over_limit(180.0 * (1 + 2 * LIMIT_TOLERANCE), 180.0)
    assert at_limit(40.0, 40.0) and at_limit(40.0 * (1 - LIMIT_TOLERANCE), 40.0)
    assert not at_limit(40.0 * (1 - 2 * LIMIT_TOLERANCE), 40.0)


def test_a_joint_exactly_at_its_speed_limit_is_within_it() -> None:
    """A constant-speed A6 at exactly its data-sheet speed: at the limit, not over it."""
    t, q = _path(n=201, duration=1.0)
    q[:, 5] = np.radians(-90.0) + LIMITS.max_speed[5] * t  # A6: -90° .. +90°
    rep = check_limits(t, q, LIMITS, MARGIN)
    assert rep.peak_speed_ratio == pytest.approx(1.0)
    assert rep.within_speed_limits and rep.reasons == []


@pytest.mark.parametrize(("ratio", "scale"), [(0.3, 1.0), (0.8, 1.0), (1.6, 2.0), (2.4, 3.0)])
def test_speed_time_scale_only_slows_down_to_the_margin(ratio: float, scale: float) -> None:
    assert speed_time_scale(ratio, 0.8) == pytest.approx(scale)
    assert speed_time_scale(ratio) == pytest.approx(max(1.0, ratio / SPEED_FRACTION))
