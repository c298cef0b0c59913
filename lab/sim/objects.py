"""Object, fixture, pedestal and obstacle bodies, loaded into PyBullet from the object model.

What the object and its fixture are (template values, shapes, masses) comes from the kind's class
in ``lab/models/objects.py``; this module fills the URDF template (``urdf/*.urdf.in``) with them
(inertias clamped up, see ``MIN_INERTIA``), writes the meshes the templates need (hex heads,
obstacle surfaces) as ``.obj`` files into a temporary directory and
loads everything into one PyBullet client. Every collision shape is also described as a
:class:`BodyGeometry` (primitive or convex mesh in the base frame) so the FCL checker can rebuild
the same scene without PyBullet.

Object frame (lab/catalog.py): origin on the axis at the fixture's top face, z out of it. The
gripped part's centre sits at ``scenario.grip_height_m`` above the origin at the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from string import Template

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from lab import catalog
from lab.models.objects import hull_faces, object_model
from lab.models.superquadric import surface_points
from lab.paths import URDF_DIR
from lab.scenario import Obstacle, Scenario

#: Smallest principal inertia of a moving object link [kg m^2]; lighter heads misbehave with
#: motors in PyBullet, so their inertias are clamped up to this.
MIN_INERTIA = 5e-5
#: Mass of the carriage link between the advance and turn joints [kg]. Not negligible on
#: purpose: a 0.01 kg carriage between the fixed base and the head left the contact solve
#: ill-conditioned, and on a tilted axis (15 deg) the pads' friction pushed the head 0.3-0.45 mm
#: off the thread within 200 solver iterations (1000 iterations: 0.1 mm; a 1 kg carriage:
#: 0.014 mm). It only ever moves along the axis, driven by the thread's 5000 N motor.
CARRIAGE_MASS = 1.0
#: Force limit of the prismatic thread joint [N]: far above any push the arm can make.
AXIAL_FORCE_N = 5000.0
#: Joint speed cap of the object [rad/s, m/s]. PyBullet clamps joint speeds to 100 by default
#: *before* the constraint solve, which silently caps the torque a light head can take at about
#: I * 100 / dt (~2 Nm here): an end stop or a thread would never see a larger push.
MAX_JOINT_VELOCITY = 500.0
#: Pedestal (screw base / table column) footprint side [m]; it reaches down to the floor z = 0.
PEDESTAL_SIDE_M = 0.08
#: Friction of the static scene (painted steel fixture, pedestal, obstacles).
SCENE_FRICTION = 0.6
#: Obstacle surface mesh resolution (latitude x longitude samples on the unit sphere).
OBSTACLE_MESH_RES = (24, 48)

_RGBA = {
    "nylon": "0.93 0.92 0.85 1",
    "steel": "0.62 0.64 0.68 1",
    "pp": "0.15 0.35 0.85 1",
    "brass": "0.80 0.65 0.25 1",
}


@dataclass(frozen=True)
class BodyGeometry:
    """One collision shape of the scene, readable by the FCL checker.

    ``shape`` and ``size``: ``"box"`` full extents (x, y, z) m; ``"cylinder"`` (radius, length)
    m along the shape's z; ``"ellipsoid"`` semi-axes m; ``"convex"`` a convex mesh given by
    ``vertices`` (n, 3) m and triangle ``faces`` (m, 3) in the shape frame, ``size`` its
    bounding-box extents. ``T_base`` (4, 4) is the shape frame in the base frame at build time;
    ``moving`` marks object links whose pose changes (see ``World.geometry_now``). ``exponents``
    keeps a superquadric's exponents (the mesh approximates it).
    """

    name: str
    shape: str
    size: tuple[float, ...]
    T_base: np.ndarray
    body: int
    link: int
    moving: bool = False
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    exponents: tuple[int, int, int] | None = None


@dataclass
class ObjectBodies:
    """The loaded screwed object: one multibody with the advance and turn joints."""

    body: int
    advance_joint: int
    turn_joint: int
    part_link: int
    part_name: str
    link_names: dict[int, str]
    #: Signed advance along +z per rad of turn about +z [m/rad] (0 for the faucet).
    lead_m_per_rad: float
    friction_torque_nm: float
    geometry: list[BodyGeometry] = field(default_factory=list)
    #: Clamped principal inertias: link name -> (physical, used) smallest value [kg m^2].
    inertia_clamps: dict[str, tuple[float, float]] = field(default_factory=dict)


@dataclass
class StaticBody:
    """One static scene body (mass 0): fixture, bottle neck, pedestal, obstacle."""

    name: str
    body: int
    geometry: BodyGeometry


# ---------------------------------------------------------------------------------------------
# Meshes
# ---------------------------------------------------------------------------------------------


def superquadric_mesh(
    semi_axes: tuple[float, float, float],
    exponents: tuple[int, int, int] = (1, 1, 1),
    resolution: tuple[int, int] = OBSTACLE_MESH_RES,
) -> tuple[np.ndarray, np.ndarray]:
    """Points on ``sum_i (x_i / a_i)^(2 n_i) = 1`` (the isopotential C = 0 of the obstacle field).

    Rays from a latitude/longitude grid on the unit sphere are cut with the surface by the lab's
    one sampler (:func:`lab.models.superquadric.surface_points`), so PyBullet and the checker see
    one shape; the surface is convex, so its convex hull (what PyBullet collides with) lies just
    inside it.
    """
    n_lat, n_lon = resolution
    lat = np.linspace(0.0, math.pi, n_lat + 1)
    lon = np.linspace(0.0, 2.0 * math.pi, n_lon, endpoint=False)
    la, lo = np.meshgrid(lat[1:-1], lon, indexing="ij")
    dirs = np.stack(
        [np.sin(la) * np.cos(lo), np.sin(la) * np.sin(lo), np.cos(la)], axis=-1
    ).reshape(-1, 3)
    dirs = np.vstack([dirs, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    v = surface_points(semi_axes, exponents, dirs)
    return v, hull_faces(v)


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    """Write a Wavefront .obj (1-based faces) that PyBullet can load."""
    lines = [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in vertices]
    lines += [f"f {i + 1} {j + 1} {k + 1}" for i, j, k in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


# ---------------------------------------------------------------------------------------------
# Template filling
# ---------------------------------------------------------------------------------------------


def _fill(template: str, out: Path, **values: object) -> Path:
    text = (URDF_DIR / template).read_text()
    try:
        filled = Template(text).substitute(
            {k: (f"{v:.9g}" if isinstance(v, float) else str(v)) for k, v in values.items()}
        )
    except KeyError as exc:
        raise ValueError(f"{URDF_DIR / template}: placeholder {exc} has no value") from exc
    out.write_text(filled)
    return out


def _clamp(
    name: str, values: tuple[float, ...], clamps: dict[str, tuple[float, float]]
) -> list[float]:
    lowest = min(values)
    if lowest < MIN_INERTIA:
        clamps[name] = (lowest, MIN_INERTIA)
    return [max(v, MIN_INERTIA) for v in values]


def _pose(T: np.ndarray) -> tuple[list[float], list[float]]:
    return T[:3, 3].tolist(), Rotation.from_matrix(T[:3, :3]).as_quat().tolist()


def _offset(T: np.ndarray, z: float) -> np.ndarray:
    out = T.copy()
    out[:3, 3] = T[:3, :3] @ np.array([0.0, 0.0, z]) + T[:3, 3]
    return out


# ---------------------------------------------------------------------------------------------
# The screwed object
# ---------------------------------------------------------------------------------------------


def _load_articulated(
    urdf: Path, T_obj: np.ndarray, friction: float, client: int
) -> tuple[int, dict[str, int], dict[int, str]]:
    """Load the filled object URDF with a fixed base; returns body, joints and link names."""
    pos, orn = _pose(T_obj)
    body = pb.loadURDF(
        str(urdf),
        basePosition=pos,
        baseOrientation=orn,
        useFixedBase=True,
        # Implicit cylinders: the default tessellated hull makes a "round" cap a polygon whose
        # edges wedge the pads (inverted contact normals on release) - found by the executor.
        # SAT features: a hex head's or a tab's contact with a pad is clipped from the face
        # polygons every step, so no stale point survives (docs/traps.md).
        flags=pb.URDF_USE_INERTIA_FROM_FILE
        | pb.URDF_USE_IMPLICIT_CYLINDER
        | pb.URDF_INITIALIZE_SAT_FEATURES,
        physicsClientId=client,
    )
    joints: dict[str, int] = {}
    link_names: dict[int, str] = {-1: "object_base"}
    for j in range(pb.getNumJoints(body, physicsClientId=client)):
        info = pb.getJointInfo(body, j, physicsClientId=client)
        joints[info[1].decode()] = j
        link_names[j] = info[12].decode()
    pb.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
    for j in link_names:
        if j >= 0:
            # Separate calls: combined with maxJointVelocity, the friction is not applied.
            pb.changeDynamics(
                body, j, lateralFriction=friction, jointDamping=0.0, physicsClientId=client
            )
            pb.changeDynamics(body, j, maxJointVelocity=MAX_JOINT_VELOCITY, physicsClientId=client)
    return body, joints, link_names


def load_object(scenario: Scenario, client: int, tmpdir: Path) -> ObjectBodies:
    """Fill the object's template, load it at ``scenario.T_base_object()`` with a fixed base."""
    obj = scenario.object
    model = object_model(scenario)
    mat = catalog.MATERIALS[obj.material]
    clamps: dict[str, tuple[float, float]] = {}
    T_obj = scenario.T_base_object()
    desc = model.body(
        scenario.grip_height_m,
        mat.density,
        lambda name, values: _clamp(name, values, clamps),
        scenario.turn_sign,
    )
    for name, (v, fc) in desc.meshes.items():
        write_obj(tmpdir / name, v, fc)
    urdf = _fill(
        desc.template,
        tmpdir / "object.urdf",
        material=obj.material,
        rgba=_RGBA[obj.material],
        carriage_mass=CARRIAGE_MASS,
        carriage_i=MIN_INERTIA,
        axial_force=AXIAL_FORCE_N,
        **desc.values,
    )
    body, joints, link_names = _load_articulated(urdf, T_obj, mat.friction, client)
    by_link = {n: j for j, n in link_names.items()}
    geometry = [
        BodyGeometry(
            name=sh.link,
            shape=sh.shape,
            size=sh.size,
            T_base=_offset(T_obj, sh.z),
            body=body,
            link=by_link[sh.link],
            moving=True,
            vertices=sh.vertices,
            faces=sh.faces,
        )
        for sh in desc.shapes
    ]
    return ObjectBodies(
        body=body,
        advance_joint=joints["advance"],
        turn_joint=joints["turn"],
        part_link=by_link[desc.part],
        part_name=desc.part,
        link_names=link_names,
        lead_m_per_rad=model.lead_m_per_rad(scenario.thread),
        friction_torque_nm=model.friction_torque_nm(scenario.thread),
        geometry=geometry,
        inertia_clamps=clamps,
    )


# ---------------------------------------------------------------------------------------------
# The static scene
# ---------------------------------------------------------------------------------------------


def _load_static(
    client: int,
    tmpdir: Path,
    name: str,
    shape: str,
    size: tuple[float, ...],
    T_base: np.ndarray,
    rgba: str,
    vertices: np.ndarray | None = None,
    faces: np.ndarray | None = None,
    exponents: tuple[int, int, int] | None = None,
) -> StaticBody:
    """Fill ``static_body.urdf.in`` with one shape and load it at ``T_base`` (mass 0)."""
    safe = name.replace(":", "_")
    if shape == "box":
        geom = f'<box size="{size[0]:.9g} {size[1]:.9g} {size[2]:.9g}"/>'
    elif shape == "cylinder":
        geom = f'<cylinder radius="{size[0]:.9g}" length="{size[1]:.9g}"/>'
    elif shape in ("convex", "ellipsoid"):
        assert vertices is not None and faces is not None
        mesh = write_obj(tmpdir / f"{safe}.obj", vertices, faces)
        geom = f'<mesh filename="{mesh.name}"/>'
    else:
        raise ValueError(f"static body {name!r}: unknown shape {shape!r}")
    urdf = _fill(
        "static_body.urdf.in", tmpdir / f"{safe}.urdf", name=safe, geometry=geom, rgba=rgba
    )
    pos, orn = _pose(T_base)
    body = pb.loadURDF(
        str(urdf), basePosition=pos, baseOrientation=orn, useFixedBase=True, physicsClientId=client
    )
    pb.changeDynamics(body, -1, lateralFriction=SCENE_FRICTION, physicsClientId=client)
    g = BodyGeometry(
        name=name,
        shape=shape,
        size=tuple(float(s) for s in size),
        T_base=T_base,
        body=body,
        link=-1,
        vertices=vertices,
        faces=faces,
        exponents=exponents,
    )
    return StaticBody(name, body, g)


def _pedestal(client: int, tmpdir: Path, T_bottom: np.ndarray, side: float) -> StaticBody:
    """A vertical column from the floor z = 0 up to the point ``T_bottom`` (yaw kept)."""
    top = float(T_bottom[2, 3])
    if top <= 0.0:
        raise ValueError(
            f"object pose puts the fixture's bottom at z = {top:.3f} m, below the floor"
        )
    yaw = math.atan2(T_bottom[1, 0], T_bottom[0, 0])
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("z", yaw).as_matrix()
    T[:3, 3] = (T_bottom[0, 3], T_bottom[1, 3], top / 2.0)
    return _load_static(client, tmpdir, "pedestal", "box", (side, side, top), T, "0.35 0.35 0.38 1")


def load_scene(scenario: Scenario, client: int, tmpdir: Path) -> list[StaticBody]:
    """The object kind's fixture (bolt block, bottle body + neck, valve body) and the pedestal."""
    T_obj = scenario.T_base_object()
    parts, depth = object_model(scenario).fixture()
    out = [
        _load_static(client, tmpdir, p.name, p.shape, p.size, _offset(T_obj, p.z), p.rgba)
        for p in parts
    ]
    out.append(_pedestal(client, tmpdir, _offset(T_obj, -depth), PEDESTAL_SIDE_M))
    return out


def load_obstacle(obstacle: Obstacle, client: int, tmpdir: Path) -> StaticBody:
    """An ellipsoid or box-like superquadric as a convex mesh at the obstacle's pose."""
    v, f = superquadric_mesh(obstacle.semi_axes_m, obstacle.exponents)
    shape = "ellipsoid" if obstacle.shape == "ellipsoid" else "convex"
    return _load_static(
        client,
        tmpdir,
        f"obstacle:{obstacle.name}",
        shape,
        tuple(obstacle.semi_axes_m) if shape == "ellipsoid" else tuple(np.ptp(v, axis=0)),
        obstacle.matrix(),
        "0.85 0.3 0.25 0.8",
        vertices=v,
        faces=f,
        exponents=tuple(obstacle.exponents),  # type: ignore[arg-type]
    )
