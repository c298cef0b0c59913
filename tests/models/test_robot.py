"""The robot description against the data sheet, the URDF generator's tables and the URDF."""

from __future__ import annotations

import importlib.util
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from lab.models.robot import read_robot, robot_description
from lab.paths import ROBOT_URDF, URDF_DIR

#: KUKA LBR iiwa 7 R800 data sheet: axis ranges (±deg), speeds (deg/s), torques (Nm).
LIMITS_DEG = (170, 120, 170, 120, 170, 120, 175)
SPEEDS_DEG_S = (98, 98, 100, 130, 140, 180, 180)
TORQUES_NM = (176, 176, 110, 110, 110, 40, 40)
#: Robotiq 2F-85-like gripper: 85 mm opening, 235 N grip force, 150 mm/s per finger.
OPENING_M, GRIP_FORCE_N, FINGER_SPEED_M_S = 0.085, 235.0, 0.150

ROBOT = robot_description()


def _generator():
    spec = importlib.util.spec_from_file_location("make_iiwa7", URDF_DIR / "tools/make_iiwa7.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_joint_names_are_read_from_the_chain_to_the_tcp() -> None:
    assert ROBOT.arm_joints == tuple(f"iiwa_joint_{i}" for i in range(1, 8))
    assert ROBOT.axis_names == ("A1", "A2", "A3", "A4", "A5", "A6", "A7")
    assert ROBOT.finger_joints == ("finger_joint_left", "finger_joint_right")
    assert (ROBOT.base_link, ROBOT.tcp_link) == ("iiwa_link_0", "tcp")
    assert ROBOT.tool_links == ("gripper_base", "finger_left", "finger_right", "tcp")


def test_limits_speeds_and_torques_are_the_data_sheet() -> None:
    np.testing.assert_allclose(ROBOT.upper, np.radians(LIMITS_DEG), rtol=0, atol=1e-9)
    np.testing.assert_allclose(ROBOT.lower, -np.radians(LIMITS_DEG), rtol=0, atol=1e-9)
    np.testing.assert_allclose(ROBOT.max_speed, np.radians(SPEEDS_DEG_S), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(ROBOT.max_torque, TORQUES_NM)
    assert 2 * ROBOT.finger_stroke_m == pytest.approx(OPENING_M)
    assert ROBOT.finger_force_n == GRIP_FORCE_N
    assert ROBOT.finger_speed_m_s == FINGER_SPEED_M_S


def test_the_generators_tables_are_the_data_sheet_and_the_urdf_is_up_to_date() -> None:
    gen = _generator()
    assert tuple(j[0] for j in gen.JOINTS) == ROBOT.arm_joints
    assert tuple(j[3] for j in gen.JOINTS) == LIMITS_DEG
    assert tuple(j[4] for j in gen.JOINTS) == SPEEDS_DEG_S
    assert tuple(j[5] for j in gen.JOINTS) == TORQUES_NM
    assert ROBOT_URDF.read_text() == gen.build(), "run python urdf/tools/make_iiwa7.py"


def test_the_description_is_read_once_and_cannot_be_edited() -> None:
    assert robot_description() is ROBOT
    assert robot_description(str(ROBOT_URDF)) is ROBOT
    with pytest.raises(ValueError):
        ROBOT.max_speed[0] = 10.0


def test_tool_down_points_the_tcp_z_axis_at_the_floor() -> None:
    from scipy.spatial.transform import Rotation

    for yaw in (0.0, 0.7, -2.0):
        R = Rotation.from_quat(ROBOT.tool_down(yaw)).as_matrix()
        np.testing.assert_allclose(R[:, 2], (0.0, 0.0, -1.0), atol=1e-12)
        assert math.atan2(R[1, 0], R[0, 0]) == pytest.approx(yaw)


def test_a_urdf_without_the_tcp_link_is_named(tmp_path: Path) -> None:
    root = ET.parse(ROBOT_URDF).getroot()
    for j in root.findall("joint"):
        if j.get("name") == "tcp_joint":
            root.remove(j)
    bad = tmp_path / "no_tcp.urdf"
    ET.ElementTree(root).write(bad)
    with pytest.raises(ValueError, match=r"no_tcp\.urdf: no joint leads to the TCP link 'tcp'"):
        read_robot(bad)
