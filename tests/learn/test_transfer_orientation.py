"""Rigid transfer (paper Eq. 12) and the quaternion DMP."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from lab.learn.cartesian_dmp import QuaternionDMP
from lab.learn.transfer import matrices_to_poses, poses_to_matrices, transfer_rigid


def _traj(n=50):
    rng = np.random.default_rng(0)
    P = np.cumsum(rng.normal(0, 0.01, (n, 3)), axis=0) + np.array([0.5, 0.1, 0.3])
    Q = Rotation.from_rotvec(np.linspace([0, 0, 0], [0.1, -0.2, np.deg2rad(300)], n)).as_quat()
    return P, Q


def test_pure_translation_equals_paper_offset_rule():
    P, Q = _traj()
    T = poses_to_matrices(P, Q)
    new_start = T[0].copy()
    new_start[:3, 3] += [0.1, -0.2, 0.05]
    out = transfer_rigid(new_start, T[0], T)
    np.testing.assert_allclose(out[:, :3, 3], P + np.array([0.1, -0.2, 0.05]), atol=1e-12)
    np.testing.assert_allclose(out[:, :3, :3], T[:, :3, :3], atol=1e-12)


def test_rotated_fixture_keeps_relative_motion():
    P, Q = _traj()
    T = poses_to_matrices(P, Q)
    Rz = np.eye(4)
    Rz[:3, :3] = Rotation.from_euler("z", 70, degrees=True).as_matrix()
    Rz[:3, 3] = [0.2, 0.0, -0.1]
    new_start = Rz @ T[0]
    out = transfer_rigid(new_start, T[0], T)
    np.testing.assert_allclose(out[0], new_start, atol=1e-12)
    rel_taught = np.linalg.inv(T[0]) @ T
    rel_new = np.linalg.inv(out[0]) @ out
    np.testing.assert_allclose(rel_new, rel_taught, atol=1e-12)
    P2, Q2 = matrices_to_poses(out)
    np.testing.assert_allclose(poses_to_matrices(P2, Q2), out, atol=1e-12)
    with pytest.raises(ValueError, match="orthonormal"):
        transfer_rigid(np.diag([2.0, 1, 1, 1]), T[0], T)


def _qdemo():
    t = np.linspace(0, 1.5, 151)
    s = t / t[-1]
    p = 10 * s**3 - 15 * s**4 + 6 * s**5  # starts and ends at rest
    rv = np.column_stack([0.3 * np.sin(np.pi * s) ** 2, -0.4 * p, np.deg2rad(170) * p])
    return t, Rotation.from_rotvec(rv).as_quat()


def _angle(Qa, Qb):
    return (Rotation.from_quat(Qa) * Rotation.from_quat(Qb).inv()).magnitude()


def test_quaternion_dmp_reproduces_and_reaches_new_goal():
    t, Q = _qdemo()
    dmp = QuaternionDMP().fit(t, Q)
    tt, Qr = dmp.rollout(dt=0.001)
    ref = Slerp(t, Rotation.from_quat(Q))(tt).as_quat()
    assert _angle(Qr, ref).max() < np.deg2rad(1.0)
    np.testing.assert_allclose(np.linalg.norm(Qr, axis=1), 1.0, atol=1e-12)
    goal = Rotation.from_euler("xyz", [0, 90, -30], degrees=True).as_quat()
    _, Qg = dmp.rollout(goal=goal, dt=0.001, t_end=dmp.settle_time())
    assert _angle(Qg[-1:], goal[None])[0] < 1e-6
    # start == goal stays finite and ends there
    _, Qs = dmp.rollout(q0=Q[0], goal=Q[0], t_end=dmp.settle_time())
    assert np.all(np.isfinite(Qs)) and _angle(Qs[-1:], Q[:1])[0] < 1e-6
    back = QuaternionDMP.from_dict(json.loads(json.dumps(dmp.to_dict())))
    np.testing.assert_allclose(back.rollout()[1], Qr)
