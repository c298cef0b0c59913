"""FCL model of the robot, read from the URDF's collision geometry, with numpy FK.

Why numpy and not PyBullet: the checker needs the pose of every collision body at thousands of
joint configurations (waypoints and the sub-steps between them). A batched numpy forward pass
over the URDF's joint chain costs microseconds per configuration and needs no physics client;
``tests/check/test_collision_model.py`` proves it equals :meth:`lab.sim.ik.IKSolver.fk`.

Frames: every pose is ``T_base_x`` (4x4, m), the robot base frame being the world frame. A body's
FCL geometry is centred in its own frame (capsules and cylinders along z, as in URDF and FCL).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import fcl
import numpy as np
from scipy.spatial.transform import Rotation

from lab.models.robot import robot_description
from lab.paths import ROBOT_URDF

__all__ = [
    "Body",
    "Primitive",
    "RobotCollisionModel",
    "UrdfJoint",
    "UrdfLink",
    "parse_urdf",
]

SHAPES = ("box", "cylinder", "capsule", "sphere", "ellipsoid", "convex", "mesh")


def pose_matrix(xyz: Sequence[float], rpy: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """URDF ``<origin>`` as a 4x4 matrix (rpy is fixed-axis x-y-z, rad)."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    T[:3, 3] = xyz
    return T


@dataclass(frozen=True, eq=False)
class Primitive:
    """One collision shape, centred in its own frame.

    Parameters
    ----------
    shape : ``box`` (size = full extents x, y, z), ``cylinder`` / ``capsule`` (radius, length
        along z; a capsule's length excludes its caps), ``sphere`` (radius,), ``ellipsoid``
        (semi-axes), ``convex`` / ``mesh`` (``vertices`` (n, 3) m and ``faces`` (m, 3) ints;
        convex goes to ``fcl.Convex`` (GJK, µs), mesh to a BVH (≈ 300x slower,
        docs/traps.md §FCL cost)).
    """

    shape: str
    size: tuple[float, ...] = ()
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"unknown shape {self.shape!r}; expected one of {SHAPES}")
        need = {"box": 3, "cylinder": 2, "capsule": 2, "sphere": 1, "ellipsoid": 3}
        if self.shape in need:
            size = tuple(float(s) for s in self.size)
            if len(size) != need[self.shape] or not all(np.isfinite(size)) or min(size) <= 0:
                raise ValueError(
                    f"{self.shape} needs {need[self.shape]} positive sizes, got {self.size}"
                )
            object.__setattr__(self, "size", size)
        else:
            v = np.asarray(self.vertices, dtype=float)
            f = np.asarray(self.faces, dtype=np.int64)
            if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
                raise ValueError(f"{self.shape} needs vertices (n, 3) and faces (m, 3)")
            object.__setattr__(self, "vertices", v)
            object.__setattr__(self, "faces", f)

    def geometry(self) -> fcl.CollisionGeometry:
        """A fresh FCL geometry for this shape."""
        s = self.size
        if self.shape == "box":
            return fcl.Box(*s)
        if self.shape == "cylinder":
            return fcl.Cylinder(s[0], s[1])
        if self.shape == "capsule":
            return fcl.Capsule(s[0], s[1])
        if self.shape == "sphere":
            return fcl.Sphere(s[0])
        if self.shape == "ellipsoid":
            return fcl.Ellipsoid(*s)
        assert self.vertices is not None and self.faces is not None
        if self.shape == "convex":
            flat = np.hstack([np.full((len(self.faces), 1), 3), self.faces]).ravel()
            return fcl.Convex(self.vertices, len(self.faces), flat)
        bvh = fcl.BVHModel()
        bvh.beginModel(len(self.vertices), len(self.faces))
        bvh.addSubModel(self.vertices, self.faces)
        bvh.endModel()
        return bvh

    def bounding_segment(self) -> tuple[np.ndarray, float]:
        """A capsule containing the shape: endpoints (2, 3) m in the shape frame and radius m.

        Used for cheap lower bounds on distances (the true distance is never smaller).
        """
        s = self.size
        if self.shape in ("capsule", "cylinder"):
            h = s[1] / 2.0
            # A cylinder lies inside the capsule of the same radius and segment.
            return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), s[0]
        if self.shape == "sphere":
            return np.zeros((2, 3)), s[0]
        if self.shape in ("box", "ellipsoid"):
            half = np.asarray(s) / 2.0 if self.shape == "box" else np.asarray(s)
            k = int(np.argmax(half))
            others = np.delete(half, k)
            # Box: every point lies within hypot(others) of the long axis; ellipsoid: within
            # max(others) of it (its cross-sections are ellipses inside that circle).
            rad = float(np.hypot(*others)) if self.shape == "box" else float(others.max())
            a = np.zeros((2, 3))
            a[0, k], a[1, k] = -half[k], half[k]
            return a, rad
        assert self.vertices is not None
        c = 0.5 * (self.vertices.min(axis=0) + self.vertices.max(axis=0))
        return np.array([c, c]), float(np.linalg.norm(self.vertices - c, axis=1).max())

    def extent(self) -> float:
        """Largest distance of any point of the shape from its frame origin [m]."""
        seg, r = self.bounding_segment()
        return float(np.linalg.norm(seg, axis=1).max() + r)


@dataclass(frozen=True, eq=False)
class Body:
    """A named collision primitive fixed in a link (robot) or in the base frame (scene).

    ``T_parent_body`` is the body pose in its parent link frame (robot) or ``T_base_body``
    (scene bodies, whose parent is the base frame).
    """

    name: str
    primitive: Primitive
    T_parent_body: np.ndarray = field(default_factory=lambda: np.eye(4))
    parent: str = "base"


@dataclass(frozen=True)
class UrdfLink:
    """A URDF link: its name and its collision bodies (in the link frame)."""

    name: str
    collisions: tuple[Body, ...]


@dataclass(frozen=True, eq=False)
class UrdfJoint:
    """A URDF joint's kinematics: origin ``T_parent_joint`` (4x4) and unit axis (3,).

    Its limits are the robot description's (:mod:`lab.models.robot`), not repeated here.
    """

    name: str
    type: str
    parent: str
    child: str
    T_parent_joint: np.ndarray
    axis: np.ndarray


def _floats(text: str | None, default: str) -> list[float]:
    return [float(v) for v in (text if text is not None else default).split()]


def _origin(el: ET.Element | None) -> np.ndarray:
    if el is None:
        return np.eye(4)
    return pose_matrix(_floats(el.get("xyz"), "0 0 0"), _floats(el.get("rpy"), "0 0 0"))


def _primitive(geom: ET.Element, base_dir: Path) -> Primitive:
    child = next(iter(geom), None)
    if child is None:
        raise ValueError("URDF <geometry> without a shape")
    tag = child.tag
    if tag == "box":
        return Primitive("box", tuple(_floats(child.get("size"), "")))
    if tag in ("cylinder", "capsule"):
        return Primitive(
            tag, (float(child.get("radius", "nan")), float(child.get("length", "nan")))
        )
    if tag == "sphere":
        return Primitive("sphere", (float(child.get("radius", "nan")),))
    if tag == "mesh":
        import trimesh

        fname = child.get("filename", "").removeprefix("file://")
        scale = np.asarray(_floats(child.get("scale"), "1 1 1"))
        mesh = trimesh.load(base_dir / fname, force="mesh")
        return Primitive("mesh", vertices=np.asarray(mesh.vertices) * scale, faces=mesh.faces)
    raise ValueError(f"unsupported URDF collision geometry <{tag}>")


def parse_urdf(path: str | Path = ROBOT_URDF) -> tuple[dict[str, UrdfLink], list[UrdfJoint]]:
    """Links (with collision bodies) and joints of a URDF file, parsed with ``xml.etree``."""
    path = Path(path)
    root = ET.parse(path).getroot()
    links: dict[str, UrdfLink] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        bodies = []
        cols = link.findall("collision")
        for k, col in enumerate(cols):
            geom = col.find("geometry")
            if geom is None:
                continue
            short = name.removeprefix("iiwa_")
            bodies.append(
                Body(
                    name=short if len(cols) == 1 else f"{short}#{k}",
                    primitive=_primitive(geom, path.parent),
                    T_parent_body=_origin(col.find("origin")),
                    parent=name,
                )
            )
        links[name] = UrdfLink(name, tuple(bodies))
    joints: list[UrdfJoint] = []
    for j in root.findall("joint"):
        axis = np.asarray(
            _floats(j.find("axis").get("xyz") if j.find("axis") is not None else None, "1 0 0")
        )
        joints.append(
            UrdfJoint(
                name=j.get("name", ""),
                type=j.get("type", "fixed"),
                parent=j.find("parent").get("link", ""),  # type: ignore[union-attr]
                child=j.find("child").get("link", ""),  # type: ignore[union-attr]
                T_parent_joint=_origin(j.find("origin")),
                axis=axis / np.linalg.norm(axis),
            )
        )
    return links, joints


class RobotCollisionModel:
    """The robot's kinematic chain and collision bodies, with batched numpy FK.

    Parameters
    ----------
    urdf : path of the robot URDF (default: the lab's iiwa 7 + gripper).
    finger_position_m : per-finger prismatic joint value (m); ``None`` = fully open (the
        approach is flown with the gripper open).
    held_object : an extra :class:`Body` rigidly attached to the TCP (``T_parent_body`` =
        ``T_tcp_object``), e.g. after the grasp.
    """

    def __init__(
        self,
        urdf: str | Path = ROBOT_URDF,
        *,
        finger_position_m: float | None = None,
        held_object: Body | None = None,
    ) -> None:
        self._urdf = Path(urdf)
        self.held_object = held_object
        links, joints = parse_urdf(urdf)
        by_child = {j.child: j for j in joints}
        children = {j.child for j in joints}
        roots = [n for n in links if n not in children]
        if len(roots) != 1:
            raise ValueError(f"URDF must have one root link, got {roots}")
        self.root = roots[0]
        self.robot = robot_description(self._urdf)
        by_name = {j.name: j for j in joints}
        self.arm_joints = tuple(by_name[n] for n in self.robot.arm_joints)
        self.lower, self.upper = self.robot.lower, self.robot.upper
        fixed: dict[str, float] = {}
        opening = self.robot.finger_stroke_m if finger_position_m is None else finger_position_m
        for name in self.robot.finger_joints:
            fixed[name] = float(opening)
        # Links in topological order (parent before child).
        order: list[str] = [self.root]
        pending = list(joints)
        while pending:
            nxt = [j for j in pending if j.parent in order]
            if not nxt:
                raise ValueError("URDF joints do not form a tree")
            for j in nxt:
                order.append(j.child)
                pending.remove(j)
        self.link_order = tuple(order)
        self._joint_of = {c: by_child[c] for c in order[1:]}
        self._arm_index = {j.name: i for i, j in enumerate(self.arm_joints)}
        self._fixed = fixed
        self._link_index = {n: i for i, n in enumerate(order)}
        self._build_chain()
        self._build_arm_steps()
        bodies = [b for name in order for b in links[name].collisions]
        if held_object is not None:
            bodies.append(replace(held_object, parent=self.robot.tcp_link))
        self.bodies: tuple[Body, ...] = tuple(bodies)
        self.body_names = tuple(b.name for b in self.bodies)
        self._body_link = np.array([self._link_index[b.parent] for b in self.bodies])
        self._body_T = np.stack([b.T_parent_body for b in self.bodies])
        #: Arm joints that move each body: body b moves with joints 0..n_moving[b]-1.
        self.n_moving = np.array([self._moving_joints(b.parent) for b in self.bodies])
        self.lever_arms = self._lever_arms()
        segs = [b.primitive.bounding_segment() for b in self.bodies]
        self.seg_local = np.stack([s[0] for s in segs])  # (B, 2, 3) in body frames
        self.seg_radius = np.array([s[1] for s in segs])  # (B,)

    def _moving_joints(self, link: str) -> int:
        n = 0
        while link != self.root:
            j = self._joint_of[link]
            if j.name in self._arm_index:
                n = max(n, self._arm_index[j.name] + 1)
            link = j.parent
        return n

    def _lever_arms(self) -> np.ndarray:
        """``R[b, j]``: bound on the distance of any point of body b from arm joint j's origin.

        Configuration independent (sum of the chain offsets from joint j to the body plus the
        body's extent), so ``sum_j |dq_j| R[b, j]`` bounds how far any point of the body moves
        when the joints move linearly by ``dq`` (used to certify clearance between samples).
        """
        R = np.zeros((len(self.bodies), 7))
        for b, body in enumerate(self.bodies):
            # Walk from the body's link up to the root, accumulating offsets.
            reach = float(np.linalg.norm(body.T_parent_body[:3, 3])) + body.primitive.extent()
            link = body.parent
            while link != self.root:
                j = self._joint_of[link]
                if j.name in self._arm_index:
                    R[b, self._arm_index[j.name]] = reach
                reach += float(np.linalg.norm(self._translation(j)))
                link = j.parent
        return R

    def _translation(self, j: UrdfJoint) -> np.ndarray:
        """Joint origin in its parent frame, including a fixed prismatic displacement (m)."""
        t = j.T_parent_joint[:3, 3].copy()
        if j.type == "prismatic" and j.name not in self._arm_index:
            t += j.T_parent_joint[:3, :3] @ j.axis * self._fixed.get(j.name, 0.0)
        return t

    def _build_chain(self) -> None:
        """Precompute per link: parent index, arm-joint column, fixed rotation/offset, K, K²."""
        chain = []
        for link in self.link_order[1:]:
            j = self._joint_of[link]
            a = j.axis
            K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
            chain.append(
                (
                    self._link_index[j.parent],
                    self._arm_index.get(j.name, -1),
                    j.T_parent_joint[:3, :3].copy(),
                    self._translation(j),
                    K,
                    K @ K,
                )
            )
        self._chain = chain

    def link_frames(self, q: np.ndarray) -> np.ndarray:
        """``T_base_link`` for every link in :attr:`link_order`: q (n, 7) rad -> (n, L, 4, 4)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = q.shape[0]
        T = np.zeros((n, len(self.link_order), 4, 4))
        T[:, :, 3, 3] = 1.0
        T[:, 0, :3, :3] = np.eye(3)
        for i, (pi, col, R_pj, t_pj, K, K2) in enumerate(self._chain, start=1):
            R_p = T[:, pi, :3, :3]
            T[:, i, :3, 3] = T[:, pi, :3, 3] + R_p @ t_pj
            if col >= 0:
                th = q[:, col]
                # Rodrigues about the joint axis (in the joint frame): I + sin K + (1 - cos) K².
                R_j = (
                    np.eye(3)
                    + np.sin(th)[:, None, None] * K
                    + (1.0 - np.cos(th))[:, None, None] * K2
                )
                T[:, i, :3, :3] = R_p @ (R_pj @ R_j)
            else:
                T[:, i, :3, :3] = R_p @ R_pj
        return T

    def body_poses(self, q: np.ndarray) -> np.ndarray:
        """``T_base_body`` for every collision body: q (n, 7) rad -> (n, B, 4, 4)."""
        return self.link_frames(q)[:, self._body_link] @ self._body_T

    def _build_arm_steps(self) -> None:
        """The serial chain root -> TCP folded into 7 (fixed offset, joint rotation) steps.

        Fixed joints between arm joints are composed into the next step's offset, and those
        after A7 into a tail, so the TCP pose and Jacobian cost 7 small matmuls (the IK hot loop).
        """
        path: list[UrdfJoint] = []
        link = self.robot.tcp_link
        while link != self.root:
            j = self._joint_of[link]
            path.append(j)
            link = j.parent
        path.reverse()
        R_acc, t_acc = np.eye(3), np.zeros(3)
        steps = []
        for j in path:
            t_acc = t_acc + R_acc @ self._translation(j)
            R_acc = R_acc @ j.T_parent_joint[:3, :3]
            if j.name in self._arm_index:
                if self._arm_index[j.name] != len(steps):
                    raise ValueError("arm joints must be in order A1..A7 on the path to the TCP")
                a = j.axis
                K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
                steps.append((R_acc.copy(), t_acc.copy(), R_acc @ K, R_acc @ K @ K, a))
                R_acc, t_acc = np.eye(3), np.zeros(3)
            elif j.type != "fixed":
                raise ValueError(f"movable joint {j.name} between the base and the TCP")
        if len(steps) != 7:
            raise ValueError("expected 7 arm joints on the path to the TCP")
        self._arm_steps = steps
        self._tail = (R_acc, t_acc)

    def joint_axes(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Axes (n, 7, 3) and a point on each (n, 7, 3) of the arm joints, base frame: the
        columns of any link point's Jacobian are ``axis x (point - origin)``."""
        _, _, Z, P = self._arm_forward(q)
        return Z, P

    def _arm_forward(self, q: np.ndarray) -> tuple[np.ndarray, ...]:
        """Forward pass along the arm: A7 link frame ``R`` (n, 3, 3), ``p`` (n, 3), and every
        joint's axis ``Z`` and origin ``P`` (n, 7, 3), base frame."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = q.shape[0]
        R = np.broadcast_to(np.eye(3), (n, 3, 3))
        p = np.zeros((n, 3))
        Z = np.empty((n, 7, 3))
        P = np.empty((n, 7, 3))
        s, c = np.sin(q)[:, :, None, None], 1.0 - np.cos(q)[:, :, None, None]
        for i, (R_pj, t_pj, RK, RK2, axis) in enumerate(self._arm_steps):
            p = p + R @ t_pj
            R = R @ (R_pj + s[:, i] * RK + c[:, i] * RK2)
            Z[:, i] = R @ axis
            P[:, i] = p
        return R, p, Z, P

    def tcp_pose(self, q: np.ndarray) -> np.ndarray:
        """``T_base_tcp``: q (n, 7) rad -> (n, 4, 4)."""
        T, _ = self.tcp_jacobian(q)
        return T

    def tcp_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP pose (n, 4, 4) and geometric Jacobian (n, 6, 7), base frame.

        Rows 0-2 are the TCP's linear velocity per joint rate (m/rad), rows 3-5 its angular
        velocity (rad/rad).
        """
        R, p, Z, P = self._arm_forward(q)
        n = len(p)
        R_t, t_t = self._tail
        T = np.zeros((n, 4, 4))
        T[:, 3, 3] = 1.0
        T[:, :3, 3] = p + R @ t_t
        T[:, :3, :3] = R @ R_t
        r = T[:, None, :3, 3] - P
        J = np.empty((n, 6, 7))
        J[:, 0] = Z[..., 1] * r[..., 2] - Z[..., 2] * r[..., 1]
        J[:, 1] = Z[..., 2] * r[..., 0] - Z[..., 0] * r[..., 2]
        J[:, 2] = Z[..., 0] * r[..., 1] - Z[..., 1] * r[..., 0]
        J[:, 3:] = np.swapaxes(Z, 1, 2)
        return T, J

    def segments(self, poses: np.ndarray) -> np.ndarray:
        """Bounding-capsule segments in the base frame: poses (..., B, 4, 4) -> (..., B, 2, 3)."""
        R = poses[..., None, :3, :3]
        return (R @ self.seg_local[..., None])[..., 0] + poses[..., None, :3, 3]

    def sweep_bound(self, dq: np.ndarray) -> np.ndarray:
        """Bound on any body point's travel for joint steps dq (k, 7) rad -> (k, B) m."""
        return np.abs(dq) @ self.lever_arms.T

    def fcl_objects(self) -> list[fcl.CollisionObject]:
        """One FCL collision object per body (poses set by the caller)."""
        return [fcl.CollisionObject(b.primitive.geometry(), fcl.Transform()) for b in self.bodies]
