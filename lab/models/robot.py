"""The robot as a data sheet: the KUKA LBR iiwa 7 R800 with its two-finger gripper.

Why one description: the simulator, the checker, the verdict and the recorder all need the same
joint names, limits, speeds and torques. They come from one place, the robot URDF (itself
generated from the data-sheet tables of ``urdf/tools/make_iiwa7.py``), read here once with
``xml.etree`` so that no stage needs a physics client to know them.

What is read, not written: the arm joints are the movable joints on the chain from the root link
to the TCP link, in chain order (A1..A7); the finger joints are the prismatic joints off that
chain. Only the TCP link's name is a constant of this module.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from lab.paths import ROBOT_URDF

__all__ = ["TCP_LINK", "RobotDescription", "read_robot", "robot_description"]

#: The URDF link whose frame is the tool centre point (pad centre, z along the tool axis).
TCP_LINK = "tcp"


@dataclass(frozen=True, eq=False)
class RobotDescription:
    """Joint names and limits of the arm and gripper, SI units (arrays over the 7 arm joints).

    ``base_link`` is the URDF's root link, ``arm_joints`` the URDF joint names in chain order,
    ``axis_names`` their data-sheet names A1..A7 (used in every message), ``tool_links`` the
    gripper's links (everything mounted beyond the last arm link, the TCP included),
    ``lower``/``upper`` position limits (rad), ``max_speed`` (rad/s), ``max_torque`` (Nm). Each
    finger opens from 0 to ``finger_stroke_m`` and pushes with at most ``finger_force_n`` (the
    grip force per pad).
    """

    urdf: Path
    base_link: str
    arm_joints: tuple[str, ...]
    finger_joints: tuple[str, str]
    tcp_link: str
    tool_links: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    max_speed: np.ndarray
    max_torque: np.ndarray
    finger_stroke_m: float
    finger_force_n: float
    finger_speed_m_s: float

    @property
    def axis_names(self) -> tuple[str, ...]:
        """``("A1", ..., "A7")``: the data sheet's names of the arm joints."""
        return tuple(f"A{i + 1}" for i in range(len(self.arm_joints)))

    def tool_down(self, yaw_rad: float = 0.0) -> np.ndarray:
        """TCP orientation (xyzw, base frame) with the tool axis along world -z, turned by
        ``yaw_rad`` about the base z axis (the grasp posture of every task)."""
        r = Rotation.from_euler("z", yaw_rad) * Rotation.from_quat([1.0, 0.0, 0.0, 0.0])
        return r.as_quat()


def _limit(joint: ET.Element, key: str) -> float:
    lim = joint.find("limit")
    if lim is None or lim.get(key) is None:
        raise ValueError(f"URDF joint {joint.get('name')!r}: <limit {key}=...> is missing")
    return float(lim.get(key, "nan"))


def _parent(joint: ET.Element) -> str:
    return joint.find("parent").get("link", "")  # type: ignore[union-attr]


def _child(joint: ET.Element) -> str:
    return joint.find("child").get("link", "")  # type: ignore[union-attr]


def _chain_to(joints: list[ET.Element], link: str) -> list[ET.Element]:
    """The joints from the root link down to ``link``, root first."""
    by_child = {_child(j): j for j in joints}
    chain: list[ET.Element] = []
    while link in by_child:
        chain.append(by_child[link])
        link = _parent(by_child[link])
    return chain[::-1]


def _links_below(joints: list[ET.Element], link: str) -> list[str]:
    """Every link mounted (directly or not) on ``link``, nearest first."""
    out: list[str] = []
    frontier = {link}
    while frontier:
        below = [_child(j) for j in joints if _parent(j) in frontier]
        out.extend(below)
        frontier = set(below)
    return out


def read_robot(path: str | Path = ROBOT_URDF, tcp_link: str = TCP_LINK) -> RobotDescription:
    """Read the arm chain (root -> ``tcp_link``) and the gripper's fingers from a URDF."""
    path = Path(path)
    joints = ET.parse(path).getroot().findall("joint")
    chain = _chain_to(joints, tcp_link)
    if not chain:
        raise ValueError(f"{path.name}: no joint leads to the TCP link {tcp_link!r}")
    arm = [j for j in chain if j.get("type") in ("revolute", "continuous")]
    fingers = [j for j in joints if j.get("type") == "prismatic" and j not in chain]
    if len(fingers) != 2:
        raise ValueError(f"{path.name}: expected two prismatic finger joints, got {len(fingers)}")

    def arr(key: str) -> np.ndarray:
        a = np.array([_limit(j, key) for j in arm])
        a.flags.writeable = False  # shared by every stage: nobody edits the data sheet
        return a

    return RobotDescription(
        urdf=path,
        base_link=_parent(chain[0]),
        arm_joints=tuple(j.get("name", "") for j in arm),
        finger_joints=(fingers[0].get("name", ""), fingers[1].get("name", "")),
        tcp_link=tcp_link,
        tool_links=tuple(_links_below(joints, _child(arm[-1]))),
        lower=arr("lower"),
        upper=arr("upper"),
        max_speed=arr("velocity"),
        max_torque=arr("effort"),
        finger_stroke_m=_limit(fingers[0], "upper"),
        finger_force_n=_limit(fingers[0], "effort"),
        finger_speed_m_s=_limit(fingers[0], "velocity"),
    )


def robot_description(path: str | Path = ROBOT_URDF) -> RobotDescription:
    """The robot of a URDF (default the lab's ``urdf/iiwa7_gripper.urdf``), read on first use
    and shared by every later caller."""
    return _cached(Path(path).resolve())


@functools.cache
def _cached(path: Path) -> RobotDescription:
    return read_robot(path)
