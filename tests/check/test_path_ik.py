"""Path IK: the null-space obstacle objective moves the elbow, never the TCP."""

from __future__ import annotations

import fcl
import numpy as np

from lab.check.clearance import fcl_distance
from lab.check.collision_model import RobotCollisionModel
from lab.check.path_ik import AVOID_MOVING_JOINTS, ObstacleAvoidance, solve_paths

Q0 = np.radians([0.0, 40.0, 0.0, -80.0, 0.0, 60.0, 0.0])


def _sphere_near_the_elbow(model: RobotCollisionModel, q: np.ndarray, gap_m: float):
    """An FCL sphere of radius 0.05 m ``gap_m`` beside link 4 (the elbow), and its capsule."""
    poses = model.body_poses(q[None])[0]
    b = model.body_names.index("link_4")
    centre = poses[b, :3, 3] + np.array([0.0, 1.0, 0.0]) * (model.seg_radius[b] + 0.05 + gap_m)
    obj = fcl.CollisionObject(fcl.Sphere(0.05), fcl.Transform(np.eye(3), centre))
    return obj, centre


def _straight_path(model: RobotCollisionModel, q: np.ndarray, W: int):
    T = model.tcp_pose(q[None])[0]
    P = T[:3, 3] + np.linspace(0.0, 1.0, W)[:, None] * np.array([0.0, 0.0, -0.08])
    R = np.broadcast_to(T[:3, :3], (W, 3, 3))
    return P[None], R[None]


def test_the_push_raises_the_elbow_clearance_and_keeps_the_tcp_on_its_path():
    model = RobotCollisionModel()
    W = 60
    P, R = _straight_path(model, Q0, W)
    obj, centre = _sphere_near_the_elbow(model, Q0, 0.01)
    avoid = ObstacleAvoidance([obj], np.array([[centre, centre]]), np.array([0.05]))
    plain = solve_paths(model, P, R, Q0[None])
    pushed = solve_paths(model, P, R, Q0[None], avoid=avoid)
    assert pushed.position_residual_m.max() < 1e-8  # the TCP path is the task
    assert pushed.orientation_residual_rad.max() < 1e-8
    assert avoid.pushes[0] > 0

    def clearance(q: np.ndarray) -> float:
        robot = model.fcl_objects()
        poses = model.body_poses(q[None])[0]
        out = np.inf
        for b in np.flatnonzero(np.isin(model.n_moving, AVOID_MOVING_JOINTS)):
            T = poses[b]
            robot[b].setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
            out = min(out, fcl_distance(robot[b], obj))
        return out

    assert clearance(pushed.q[0, -1]) > clearance(plain.q[0, -1]) + 0.01
    steps = np.abs(np.diff(pushed.q[0], axis=0)).max()
    assert steps < 0.05  # the elbow moves gradually, no branch jump


def test_far_obstacles_change_nothing():
    model = RobotCollisionModel()
    P, R = _straight_path(model, Q0, 30)
    obj, centre = _sphere_near_the_elbow(model, Q0, 0.5)
    avoid = ObstacleAvoidance([obj], np.array([[centre, centre]]), np.array([0.05]))
    plain = solve_paths(model, P, R, Q0[None])
    pushed = solve_paths(model, P, R, Q0[None], avoid=avoid)
    np.testing.assert_array_equal(pushed.q, plain.q)
    assert avoid.pushes[0] == 0
