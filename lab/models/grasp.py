"""The grasp frame convention: where the TCP is when it grips the part at a given yaw.

Gripping, the tool axis points down the object's axis and the TCP yaw ψ about the object's +z
is defined by ``R_obj_tcp = Rz(ψ) · Rx(π)`` (``Scenario.T_base_grasp`` at ψ = grasp yaw). The
checker plans the twist in ψ, the executor measures slip in ψ; both use these two functions.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation


def tcp_yaw_in_object(T_base_object: np.ndarray, R_base_tcp: np.ndarray) -> float:
    """Yaw ψ of the TCP about the object's +z: ``R_obj_tcp = Rz(ψ) · Rx(π)`` (grasp convention)."""
    x = T_base_object[:3, :3].T @ R_base_tcp[:, 0]
    return math.atan2(float(x[1]), float(x[0]))


def grip_pose(scenario: Any, psi: float, advance: float) -> np.ndarray:
    """TCP pose (4, 4) gripping the part at yaw ``psi`` rad, the object advanced ``advance`` m."""
    T = np.eye(4)
    T[:3, :3] = (
        Rotation.from_euler("z", psi) * Rotation.from_quat([1.0, 0.0, 0.0, 0.0])
    ).as_matrix()
    T[2, 3] = scenario.grip_height_m + advance
    return scenario.T_base_object() @ T
