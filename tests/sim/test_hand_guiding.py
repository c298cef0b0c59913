"""The demonstrator's rig: the arm tracks a hand within the data sheet's speeds, and the
shadow arm's pose and Jacobian agree with each other."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from lab.sim.hand_guiding import SPEED_USE, HandGuidingRig, ShadowArm
from lab.sim.ik import IKSolver

Q0 = np.array([0.0, 0.5, 0.0, -1.4, 0.0, 1.2, 0.0])
DT, SUBSTEPS = 1.0 / 120.0, 12


@pytest.fixture(scope="module")
def rig() -> Iterator[HandGuidingRig]:
    with HandGuidingRig() as r:
        yield r


@pytest.fixture(scope="module")
def arm() -> Iterator[ShadowArm]:
    with IKSolver() as ik:
        yield ShadowArm(ik)


def _ramp(delta_rad: float, duration_s: float, hold_s: float = 1.0) -> np.ndarray:
    n_move, n_hold = round(duration_s / DT), round(hold_s / DT)
    n = (n_move + n_hold) // SUBSTEPS * SUBSTEPS + 1
    s = np.clip(np.arange(n) / n_move, 0.0, 1.0)
    q = np.tile(Q0, (n, 1))
    q[:, 0] += delta_rad * s
    return q


def test_a_slow_hand_is_followed_to_its_end_pose(rig: HandGuidingRig, arm: ShadowArm) -> None:
    q = _ramp(0.3, 2.0)  # 0.15 rad/s on A1, 9 % of its 98 deg/s
    P, Q, peak = rig.follow(q, DT, SUBSTEPS)
    assert P.shape == (len(q) // SUBSTEPS + 1, 3) and Q.shape == (len(P), 4)
    assert peak == pytest.approx(0.15 / rig.robot.max_speed[0], rel=0.02)
    p_end, _ = arm.fk(q[-1])
    assert np.linalg.norm(P[-1] - p_end) < 1e-3


def test_a_hand_faster_than_the_data_sheet_is_rate_limited(rig: HandGuidingRig) -> None:
    q = _ramp(1.0, 0.1)  # 10 rad/s asked of A1 (data sheet: 1.71 rad/s)
    P, _, peak = rig.follow(q, DT, SUBSTEPS)
    assert peak == pytest.approx(SPEED_USE, rel=1e-9)
    # After 0.1 s at most 0.98 * 1.71 rad/s * 0.1 s = 0.17 rad of the 1 rad are done, so the
    # first recorded sample (at 0.1 s) is far short of where the hand is.
    r0 = np.linalg.norm(P[0, :2])
    moved = np.arccos(np.clip(P[1, :2] @ P[0, :2] / r0**2, -1.0, 1.0))
    assert moved < 0.2


def test_the_shadow_jacobian_is_the_derivative_of_its_pose(arm: ShadowArm) -> None:
    q = Q0 + np.array([0.3, -0.2, 0.4, 0.1, -0.5, 0.2, 0.7])
    J = arm.jacobian(q)
    h = 1e-3
    for k in range(7):
        dq = np.zeros(7)
        dq[k] = h
        p1, _ = arm.fk(q + dq)
        p0, _ = arm.fk(q - dq)
        np.testing.assert_allclose(J[:3, k], (p1 - p0) / (2 * h), atol=1e-4)
