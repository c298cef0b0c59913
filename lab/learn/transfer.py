"""Rigid transfer of a taught pose trajectory to a new start pose (paper Eq. 12 generalised).

``T_new(t) = T_start_new @ inv(T_start_taught) @ T_taught(t)``: for a pure translation this is
the paper's "add the offset between the new and the taught start"; it also handles a rotated
fixture. Poses are 4x4 homogeneous matrices in the base frame; quaternions are ``xyzw``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from lab.learn.arrays import as_array

__all__ = ["matrices_to_poses", "poses_to_matrices", "transfer_rigid"]


def _check_T(T: np.ndarray, name: str, batch: bool) -> np.ndarray:
    T = as_array(T, name, ("n", 4, 4) if batch else (4, 4))
    R = T[..., :3, :3]
    eye = np.broadcast_to(np.eye(3), R.shape)
    if not np.allclose(np.swapaxes(R, -1, -2) @ R, eye, atol=1e-6):
        raise ValueError(f"{name} rotation part is not orthonormal")
    if not np.allclose(T[..., 3, :], [0, 0, 0, 1]):
        raise ValueError(f"{name} last row must be [0, 0, 0, 1]")
    return T


def _inv(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


def transfer_rigid(
    T_start_new: np.ndarray, T_start_taught: np.ndarray, T_taught: np.ndarray
) -> np.ndarray:
    """``(4,4), (4,4), (n,4,4) -> (n,4,4)``: the taught trajectory moved rigidly so that its
    start lands on ``T_start_new`` (paper Eq. 12)."""
    A = _check_T(T_start_new, "T_start_new", False)
    B = _check_T(T_start_taught, "T_start_taught", False)
    T = _check_T(T_taught, "T_taught", True)
    return (A @ _inv(B)) @ T


def poses_to_matrices(P: np.ndarray, Q_xyzw: np.ndarray) -> np.ndarray:
    """Positions (n, 3) m and unit quaternions (n, 4) xyzw -> (n, 4, 4)."""
    P = as_array(P, "P", ("n", 3))
    Q = as_array(Q_xyzw, "Q_xyzw", (P.shape[0], 4))
    norms = np.linalg.norm(Q, axis=1)
    if np.any(np.abs(norms - 1.0) > 1e-6):
        raise ValueError("Q_xyzw must hold unit quaternions")
    T = np.tile(np.eye(4), (P.shape[0], 1, 1))
    T[:, :3, :3] = Rotation.from_quat(Q).as_matrix()
    T[:, :3, 3] = P
    return T


def matrices_to_poses(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 4, 4) -> positions (n, 3) m and quaternions (n, 4) xyzw (w >= 0 not enforced:
    consecutive quaternions are sign-aligned so the sequence is continuous)."""
    T = _check_T(T, "T", True)
    Q = Rotation.from_matrix(T[:, :3, :3]).as_quat()
    for i in range(1, len(Q)):
        if Q[i] @ Q[i - 1] < 0:
            Q[i] = -Q[i]
    return T[:, :3, 3].copy(), Q
