"""The iiwa 7 R800 + gripper as loaded in a PyBullet client: joint and link indices.

The names and limits come from the one robot description (:mod:`lab.models.robot`); this module
only finds the PyBullet indices of those names in one client.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

from lab.models.robot import RobotDescription, robot_description


@dataclass(frozen=True)
class RobotModel:
    """Indices of one loaded robot, and its description (limits over the 7 arm joints, SI)."""

    client: int
    body: int
    arm: tuple[int, ...]
    fingers: tuple[int, int]
    tcp: int
    link_names: dict[int, str]
    description: RobotDescription

    @property
    def lower(self) -> np.ndarray:
        return self.description.lower

    @property
    def upper(self) -> np.ndarray:
        return self.description.upper

    @property
    def max_speed(self) -> np.ndarray:
        return self.description.max_speed

    @property
    def max_torque(self) -> np.ndarray:
        return self.description.max_torque

    @property
    def finger_stroke(self) -> float:
        return self.description.finger_stroke_m

    @property
    def finger_force(self) -> float:
        return self.description.finger_force_n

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
    desc = robot_description()
    body = pb.loadURDF(
        str(desc.urdf),
        basePosition=(0, 0, 0),
        useFixedBase=fixed_base,
        # SAT features: the pads' contacts are rebuilt from the face polygons every step
        # (lab.sim.world.build_world enables SAT; docs/traps.md, stale contact normals).
        flags=pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_INITIALIZE_SAT_FEATURES,
        physicsClientId=client,
    )
    by_name: dict[str, int] = {}
    link_names: dict[int, str] = {-1: desc.base_link}
    for j in range(pb.getNumJoints(body, physicsClientId=client)):
        info = pb.getJointInfo(body, j, physicsClientId=client)
        by_name[info[1].decode()] = j
        link_names[j] = info[12].decode()
    f_left, f_right = desc.finger_joints
    return RobotModel(
        client=client,
        body=body,
        arm=tuple(by_name[n] for n in desc.arm_joints),
        fingers=(by_name[f_left], by_name[f_right]),
        tcp=next(j for j, n in link_names.items() if n == desc.tcp_link),
        link_names=link_names,
        description=desc,
    )
