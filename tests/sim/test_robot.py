"""The iiwa 7 R800 URDF against its data sheet (DESIGN.md section 5) and IK on Table 1 targets."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest

from lab.sim.ik import IKSolver, orientation_error, tool_orientation
from lab.sim.robot import RobotModel, load_robot

LIMITS_DEG = (170, 120, 170, 120, 170, 120, 175)
SPEEDS_DEG_S = (98, 98, 100, 130, 140, 180, 180)
TORQUES_NM = (176, 176, 110, 110, 110, 40, 40)
AXES = ((0, 0, 1), (0, 1, 0), (0, 0, 1), (0, -1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1))
#: The paper's Table 1 target points [mm].
TABLE1_MM = (
    (-682.26, 74.35, 363.78),
    (-683.62, -73.51, 361.67),
    (-593.05, -72.52, 362.11),
    (-595.29, -68.36, 361.78),
)


@pytest.fixture(scope="module")
def robot() -> Iterator[RobotModel]:
    c = pb.connect(pb.DIRECT)
    yield load_robot(c)
    pb.disconnect(c)


@pytest.fixture(scope="module")
def ik() -> Iterator[IKSolver]:
    with IKSolver() as solver:
        yield solver


def _link_origin(robot: RobotModel, name: str) -> np.ndarray:
    j = next(j for j, n in robot.link_names.items() if n == name)
    s = pb.getLinkState(robot.body, j, computeForwardKinematics=True, physicsClientId=robot.client)
    return np.array(s[4])


@pytest.mark.parametrize(
    ("link", "height"),
    [
        ("iiwa_link_2", 0.340),
        ("iiwa_link_4", 0.740),
        ("iiwa_link_6", 1.140),
        ("gripper_base", 1.266),
    ],
    ids=["A2", "A4", "A6", "flange"],
)
def test_fk_at_zero_gives_the_data_sheet_heights(
    robot: RobotModel, link: str, height: float
) -> None:
    robot.set_arm(np.zeros(7))
    p = _link_origin(robot, link)
    np.testing.assert_allclose(p, (0.0, 0.0, height), atol=1e-6)


def test_tcp_is_133_mm_below_the_flange(robot: RobotModel) -> None:
    robot.set_arm(np.zeros(7))
    p, _ = robot.tcp_pose()
    np.testing.assert_allclose(p, (0.0, 0.0, 1.266 + 0.133), atol=1e-6)


@pytest.mark.parametrize("i", range(7), ids=[f"A{i + 1}" for i in range(7)])
def test_urdf_limits_equal_the_data_sheet(robot: RobotModel, i: int) -> None:
    assert robot.lower[i] == pytest.approx(-math.radians(LIMITS_DEG[i]), abs=1e-9)
    assert robot.upper[i] == pytest.approx(math.radians(LIMITS_DEG[i]), abs=1e-9)
    assert robot.max_speed[i] == pytest.approx(math.radians(SPEEDS_DEG_S[i]), abs=1e-9)
    assert robot.max_torque[i] == pytest.approx(TORQUES_NM[i])
    info = pb.getJointInfo(robot.body, robot.arm[i], physicsClientId=robot.client)
    assert info[13] == AXES[i]


def test_gripper_data_sheet(robot: RobotModel) -> None:
    assert 2 * robot.finger_stroke == pytest.approx(0.085)
    assert robot.finger_force == pytest.approx(235.0)


@pytest.mark.parametrize("target_mm", TABLE1_MM, ids=[f"T{i + 1}" for i in range(4)])
def test_ik_reaches_table1_targets_tool_down(ik: IKSolver, target_mm: tuple) -> None:
    p = np.array(target_mm) / 1000.0
    q = tool_orientation()
    res = ik.solve(p, q)
    assert res.within_limits
    assert np.all(res.q >= ik.robot.lower) and np.all(res.q <= ik.robot.upper)
    pos, orn = ik.fk(res.q)  # independent re-check of the reported residual
    assert float(np.linalg.norm(pos - p)) < 1e-4
    assert orientation_error(orn, q) < 1e-3
    assert res.position_error_m < 1e-4
