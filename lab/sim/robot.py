"""The iiwa 7 R800 + gripper as loaded in a PyBullet client: joint indices, limits, TCP link.

The data sheet lives in the URDF (generated from ``urdf/tools/make_iiwa7.py``); this module reads
it back once per client so every stage uses the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

from lab.paths import ROBOT_URDF

ARM_JOINTS = tuple(f"iiwa_joint_{i}" for i in range(1, 8))
FINGER_JOINTS = ("finger_joint_left", "finger_joint_right")
TCP_LINK = "tcp"
#: Tool pointing straight down (TCP z along world -z), as a base-frame quaternion (xyzw).
TOOL_DOWN_XYZW = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RobotModel:
    """Indices and limits of one loaded robot (arrays are over the 7 arm joints, SI units)."""

    client: int
    body: int
    arm: tuple[int, ...]
    fingers: tuple[int, int]
    tcp: int
    link_names: dict[int, str]
    lower: np.ndarray
    upper: np.ndarray
    max_speed: np.ndarray
    max_torque: np.ndarray
    finger_stroke: float
    finger_force: float

    def set_arm(self, q: np.ndarray) -> None:
        """Reset the arm joints (kinematic; only for set-up, never mid-episode)."""
        for j, qi in zip(self.arm, q, strict=True):
            pb.resetJointState(self.body, j, float(qi), 0.0, physicsClientId=self.client)

    def arm_q(self) -> np.ndarray:
        states = pb.getJointStates(self.body, self.arm, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured TCP position (m) and orientation (xyzw) in the base frame."""
        s = pb.getLinkState(
            self.body, self.tcp, computeForwardKinematics=True, physicsClientId=self.client
        )
        return np.array(s[4]), np.array(s[5])


def load_robot(client: int, fixed_base: bool = True) -> RobotModel:
    """Load the robot URDF at the origin of ``client`` and index its joints by name."""
    body = pb.loadURDF(
        str(ROBOT_URDF),
        basePosition=(0, 0, 0),
        useFixedBase=fixed_base,
        flags=pb.URDF_USE_INERTIA_FROM_FILE,
        physicsClientId=client,
    )
    by_name: dict[str, int] = {}
    link_names: dict[int, str] = {-1: "iiwa_link_0"}
    infos = {}
    for j in range(pb.getNumJoints(body, physicsClientId=client)):
        info = pb.getJointInfo(body, j, physicsClientId=client)
        by_name[info[1].decode()] = j
        link_names[j] = info[12].decode()
        infos[j] = info
    arm = tuple(by_name[n] for n in ARM_JOINTS)
    fingers = (by_name[FINGER_JOINTS[0]], by_name[FINGER_JOINTS[1]])
    tcp = next(j for j, n in link_names.items() if n == TCP_LINK)
    f0 = infos[fingers[0]]
    return RobotModel(
        client=client,
        body=body,
        arm=arm,
        fingers=fingers,
        tcp=tcp,
        link_names=link_names,
        lower=np.array([infos[j][8] for j in arm]),
        upper=np.array([infos[j][9] for j in arm]),
        max_speed=np.array([infos[j][11] for j in arm]),
        max_torque=np.array([infos[j][10] for j in arm]),
        finger_stroke=float(f0[9]),
        finger_force=float(f0[10]),
    )
