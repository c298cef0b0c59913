"""The robot as PyBullet loads it: data-sheet heights, the description's limits, IK on Table 1."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest

from lab.models.robot import robot_description
from lab.sim.ik import IKSolver, orientation_error
from lab.sim.robot import RobotModel, load_robot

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
def test_pybullet_reads_the_descriptions_limits(robot: RobotModel, i: int) -> None:
    """PyBullet parses the URDF itself: its limits must be the description's, bit for bit."""
    info = pb.getJointInfo(robot.body, robot.arm[i], physicsClientId=robot.client)
    assert info[1].decode() == robot.description.arm_joints[i]
    assert (info[8], info[9]) == (robot.lower[i], robot.upper[i])
    assert (info[11], info[10]) == (robot.max_speed[i], robot.max_torque[i])
    assert info[13] == AXES[i]


def test_pybullet_reads_the_descriptions_gripper(robot: RobotModel) -> None:
    for j, name in zip(robot.fingers, robot.description.finger_joints, strict=True):
        info = pb.getJointInfo(robot.body, j, physicsClientId=robot.client)
        assert info[1].decode() == name
        assert (info[9], info[10]) == (robot.finger_stroke, robot.finger_force)
    assert robot.link_names[robot.tcp] == "tcp"


@pytest.mark.parametrize("target_mm", TABLE1_MM, ids=[f"T{i + 1}" for i in range(4)])
def test_ik_reaches_table1_targets_tool_down(ik: IKSolver, target_mm: tuple) -> None:
    p = np.array(target_mm) / 1000.0
    q = robot_description().tool_down()
    res = ik.solve(p, q)
    assert res.within_limits
    assert np.all(res.q >= ik.robot.lower) and np.all(res.q <= ik.robot.upper)
    pos, orn = ik.fk(res.q)  # independent re-check of the reported residual
    assert float(np.linalg.norm(pos - p)) < 1e-4
    assert orientation_error(orn, q) < 1e-3
    assert res.position_error_m < 1e-4
