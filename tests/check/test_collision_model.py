"""The numpy FK of the FCL robot model equals PyBullet's, and its motion bound really bounds."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from scipy.spatial.transform import Rotation

from lab.check.collision_model import RobotCollisionModel, parse_urdf
from lab.models.robot import robot_description

MODEL = RobotCollisionModel()


def test_urdf_bodies_are_the_primitives_of_the_urdf() -> None:
    links, joints = parse_urdf()
    assert MODEL.body_names == (
        "link_0", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "link_7",
        "gripper_base", "finger_left", "finger_right",
    )  # fmt: skip
    shapes = [b.primitive.shape for b in MODEL.bodies]
    assert shapes == ["cylinder"] + ["capsule"] * 7 + ["box"] * 3
    assert MODEL.bodies[5].primitive.size == (0.06, 0.19)
    assert np.allclose(MODEL.bodies[5].T_parent_body[:3, 3], [0, 0, 0.095])
    assert len(joints) == 11 and "tcp" in links


def test_the_model_flies_the_robot_descriptions_chain() -> None:
    robot = robot_description()
    assert tuple(j.name for j in MODEL.arm_joints) == robot.arm_joints
    assert MODEL.lower is robot.lower and MODEL.upper is robot.upper
    assert robot.tcp_link in MODEL.link_order


@pytest.mark.parametrize("seed", [0, 1, 2], ids=lambda s: f"seed{s}")
def test_numpy_fk_equals_pybullet_for_every_link(ik, seed: int) -> None:
    """Two implementations, one answer: every link frame against PyBullet's link state."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(MODEL.lower, MODEL.upper)
    F = MODEL.link_frames(q[None])[0]
    robot = ik.robot
    robot.set_arm(q)
    for f in robot.fingers:  # the model flies the approach with the gripper open
        pb.resetJointState(robot.body, f, robot.finger_stroke, physicsClientId=ik.client)
    states = {}
    for j in robot.link_names:
        if j >= 0:
            states[j] = pb.getLinkState(
                robot.body, j, computeForwardKinematics=True, physicsClientId=ik.client
            )
    for f in robot.fingers:
        pb.resetJointState(robot.body, f, 0.0, physicsClientId=ik.client)
    for j, name in robot.link_names.items():
        if j < 0:
            continue
        s = states[j]
        T = F[MODEL.link_order.index(name)]
        assert np.linalg.norm(np.array(s[4]) - T[:3, 3]) < 1e-6, name
        R = Rotation.from_quat(s[5]).as_matrix()
        assert Rotation.from_matrix(R.T @ T[:3, :3]).magnitude() < 1e-5, name


@pytest.mark.parametrize("seed", [3, 4], ids=lambda s: f"seed{s}")
def test_tcp_pose_equals_ik_solver_fk(ik, seed: int) -> None:
    rng = np.random.default_rng(seed)
    Q = rng.uniform(MODEL.lower, MODEL.upper, size=(10, 7))
    T = MODEL.tcp_pose(Q)
    for q, Tq in zip(Q, T, strict=True):
        p, o = ik.fk(q)
        assert np.linalg.norm(p - Tq[:3, 3]) < 1e-6
        assert (Rotation.from_quat(o).inv() * Rotation.from_matrix(Tq[:3, :3])).magnitude() < 1e-5


def test_tcp_jacobian_matches_finite_differences() -> None:
    q = np.array([0.3, 0.7, -0.4, -1.2, 0.5, 0.9, -0.2])
    T0, J = MODEL.tcp_jacobian(q[None])
    eps = 1e-7
    Jn = np.zeros((6, 7))
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = eps
        T1 = MODEL.tcp_pose((q + dq)[None])[0]
        Jn[:3, i] = (T1[:3, 3] - T0[0, :3, 3]) / eps
        Jn[3:, i] = Rotation.from_matrix(T1[:3, :3] @ T0[0, :3, :3].T).as_rotvec() / eps
    assert np.abs(Jn - J[0]).max() < 1e-6


def test_heights_at_q0_match_the_data_sheet() -> None:
    F = MODEL.link_frames(np.zeros((1, 7)))[0]
    z = {
        n: F[MODEL.link_order.index(n), 2, 3] for n in ("iiwa_link_2", "iiwa_link_4", "iiwa_link_6")
    }
    assert z == pytest.approx({"iiwa_link_2": 0.340, "iiwa_link_4": 0.740, "iiwa_link_6": 1.140})
    assert MODEL.tcp_pose(np.zeros((1, 7)))[0, 2, 3] == pytest.approx(1.266 + 0.133)


@pytest.mark.parametrize("seed", [0, 1, 2, 3], ids=lambda s: f"seed{s}")
def test_sweep_bound_bounds_the_travel_of_every_body_point(seed: int) -> None:
    """Invariant behind the certified clearance: no body point moves further than the bound."""
    rng = np.random.default_rng(seed)
    qa = rng.uniform(MODEL.lower, MODEL.upper)
    qb = qa + rng.normal(scale=0.3, size=7)
    s = np.linspace(0.0, 1.0, 201)
    Q = qa + s[:, None] * (qb - qa)
    seg = MODEL.segments(MODEL.body_poses(Q))  # (n, B, 2, 3); also check the capsule rims
    poses = MODEL.body_poses(Q)
    bound = MODEL.sweep_bound((qb - qa)[None])[0]
    for b in range(len(MODEL.bodies)):
        ends = seg[:, b]
        travel = np.linalg.norm(ends - ends[:1], axis=-1).max()
        # A point on the rim of the bounding capsule, offset from the segment end.
        rim = poses[:, b, :3, :3] @ (MODEL.seg_local[b, 0] + [MODEL.seg_radius[b], 0, 0])
        rim = rim + poses[:, b, :3, 3]
        travel = max(travel, float(np.linalg.norm(rim - rim[:1], axis=-1).max()))
        assert travel <= bound[b] + 1e-12, MODEL.body_names[b]


def test_held_object_moves_with_the_tcp() -> None:
    from lab.check.collision_model import Body, Primitive

    T_tcp_obj = np.eye(4)
    T_tcp_obj[2, 3] = 0.02
    model = RobotCollisionModel(
        held_object=Body("part", Primitive("box", (0.04, 0.014, 0.03)), T_tcp_obj)
    )
    q = np.array([[0.2, 0.5, 0.1, -1.3, 0.2, 1.0, 0.4]])
    T = model.body_poses(q)[0, -1]
    assert model.body_names[-1] == "part"
    assert np.allclose(T, model.tcp_pose(q)[0] @ T_tcp_obj)
    assert model.n_moving[-1] == 7
