"""Object, fixture, pedestal and obstacle bodies, built from a scenario and the catalog.

The URDF templates live in ``urdf/*.urdf.in``; this module fills them with the scenario's sizes,
material mass and inertia (inertias clamped up, DESIGN.md section 6), writes the meshes the
templates need (hex heads, obstacle surfaces) as ``.obj`` files into a temporary directory and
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
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from lab import catalog
from lab.paths import URDF_DIR
from lab.scenario import Obstacle, Scenario

#: Smallest principal inertia of a moving object link [kg m^2]; lighter heads misbehave with
#: motors in PyBullet (DESIGN.md section 6), so their inertias are clamped up to this.
MIN_INERTIA = 5e-5
#: Mass of the massless-in-spirit carriage link between the advance and turn joints [kg].
CARRIAGE_MASS = 0.01
#: Force limit of the prismatic thread joint [N]: far above any push the arm can make.
AXIAL_FORCE_N = 5000.0
#: Joint speed cap of the object [rad/s, m/s]. PyBullet clamps joint speeds to 100 by default
#: *before* the constraint solve, which silently caps the torque a light head can take at about
#: I * 100 / dt (~2 Nm here): an end stop or a thread would never see a larger push.
MAX_JOINT_VELOCITY = 500.0
#: Fixture block height [m] and the smallest footprint side [m].
FIXTURE_HEIGHT_M = 0.05
FIXTURE_MIN_SIDE_M = 0.08
#: Pedestal (screw base / table column) footprint side [m]; it reaches down to the floor z = 0.
PEDESTAL_SIDE_M = 0.08
#: Thread engagement of a bolt's shank inside the fixture, in bolt diameters.
SHANK_ENGAGEMENT_D = 1.2
#: Bottle body below the object origin (the neck's base) [m], and the faucet's valve body [m].
BOTTLE_BODY_HEIGHT_M = 0.15
VALVE_BODY_SIZE_M = (0.08, 0.06, 0.05)
FAUCET_STEM_RADIUS_M = 0.006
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


def hex_prism_mesh(across_flats: float, height: float) -> tuple[np.ndarray, np.ndarray]:
    """Regular hexagonal prism centred at the origin, flats facing ±y (vertices on ±x).

    With ``grasp_yaw_deg = 0`` the pads close along the object's y axis, so they land on two
    opposite flats. Returns vertices (12, 3) m and triangles (20, 3).
    """
    r = across_flats / math.sqrt(3.0)  # circumradius
    ang = np.arange(6) * math.pi / 3.0
    ring = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    v = np.vstack(
        [
            np.hstack([ring, np.full((6, 1), -height / 2)]),
            np.hstack([ring, np.full((6, 1), height / 2)]),
        ]
    )
    return v, _hull_faces(v)


def superquadric_mesh(
    semi_axes: tuple[float, float, float],
    exponents: tuple[int, int, int] = (1, 1, 1),
    resolution: tuple[int, int] = OBSTACLE_MESH_RES,
) -> tuple[np.ndarray, np.ndarray]:
    """Points on ``sum_i (x_i / a_i)^(2 n_i) = 1`` (DESIGN.md section 4 isopotential C = 0).

    Rays from a latitude/longitude grid on the unit sphere are cut with the surface by
    bisection (C is monotone along a ray), so any exponents >= 1 work; the surface is convex,
    so its convex hull (what PyBullet collides with) lies just inside it.
    """
    n_lat, n_lon = resolution
    lat = np.linspace(0.0, math.pi, n_lat + 1)
    lon = np.linspace(0.0, 2.0 * math.pi, n_lon, endpoint=False)
    la, lo = np.meshgrid(lat[1:-1], lon, indexing="ij")
    dirs = np.stack(
        [np.sin(la) * np.cos(lo), np.sin(la) * np.sin(lo), np.cos(la)], axis=-1
    ).reshape(-1, 3)
    dirs = np.vstack([dirs, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    a = np.asarray(semi_axes, dtype=float)
    n2 = 2.0 * np.asarray(exponents, dtype=float)
    lo_t = np.zeros(len(dirs))
    hi_t = np.full(len(dirs), float(a.max()) * 2.0)
    for _ in range(60):
        mid = 0.5 * (lo_t + hi_t)
        c = np.sum(np.abs(mid[:, None] * dirs / a) ** n2, axis=1)
        inside = c < 1.0
        lo_t = np.where(inside, mid, lo_t)
        hi_t = np.where(inside, hi_t, mid)
    v = 0.5 * (lo_t + hi_t)[:, None] * dirs
    return v, _hull_faces(v)


def _hull_faces(v: np.ndarray) -> np.ndarray:
    hull = ConvexHull(v)
    faces = hull.simplices.copy()
    # Orient every triangle outwards (for visuals; PyBullet takes the hull of the vertices).
    centre = v.mean(axis=0)
    for k, (i, j, m) in enumerate(faces):
        n = np.cross(v[j] - v[i], v[m] - v[i])
        if np.dot(n, v[i] - centre) < 0:
            faces[k] = (i, m, j)
    return faces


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


def _cylinder_inertia(m: float, r: float, length: float) -> tuple[float, float]:
    """(I_xx = I_yy, I_zz) of a solid cylinder about its centre [kg m^2]."""
    return m * (3 * r * r + length * length) / 12.0, m * r * r / 2.0


# ---------------------------------------------------------------------------------------------
# The screwed object
# ---------------------------------------------------------------------------------------------


def _lead(scenario: Scenario) -> float:
    if scenario.thread is None:
        return 0.0
    hand = 1.0 if scenario.thread.hand == "right" else -1.0
    return hand * scenario.pitch_m / (2.0 * math.pi)


def load_object(scenario: Scenario, client: int, tmpdir: Path) -> ObjectBodies:
    """Fill the object's template, load it at ``scenario.T_base_object()`` with a fixed base."""
    obj = scenario.object
    mat = catalog.MATERIALS[obj.material]
    rho = mat.density
    grip_z = scenario.grip_height_m
    clamps: dict[str, tuple[float, float]] = {}
    T_obj = scenario.T_base_object()
    common = {
        "material": obj.material,
        "rgba": _RGBA[obj.material],
        "carriage_mass": CARRIAGE_MASS,
        "carriage_i": MIN_INERTIA,
        "axial_force": AXIAL_FORCE_N,
    }
    # (link name, shape, size, z of the shape centre, vertices, faces) for BodyGeometry
    shapes: list[tuple[str, str, tuple[float, ...], float, np.ndarray | None, np.ndarray | None]]
    if obj.kind == "bolt":
        spec = catalog.BOLTS[obj.size]
        f, h = spec.across_flats, spec.head_height
        v, fc = hex_prism_mesh(f, h)
        mesh = write_obj(tmpdir / f"hex_{obj.size}.obj", v, fc)
        m_head = rho * (math.sqrt(3.0) / 2.0) * f * f * h
        ixx, izz = _clamp(
            "bolt_head", (m_head * (5 * f * f / 72 + h * h / 12), m_head * 5 * f * f / 36), clamps
        )
        r_s = spec.diameter / 2.0
        z_bottom = -SHANK_ENGAGEMENT_D * spec.diameter
        z_top = grip_z - h / 2.0
        length = z_top - z_bottom
        m_shank = rho * math.pi * r_s * r_s * length
        s_ixx, s_izz = _clamp("bolt_shank", _cylinder_inertia(m_shank, r_s, length), clamps)
        urdf = _fill(
            "bolt.urdf.in",
            tmpdir / "object.urdf",
            **common,
            size=obj.size,
            head_z=grip_z,
            head_mass=m_head,
            head_ixx=ixx,
            head_izz=izz,
            head_mesh=mesh.name,
            shank_z=0.5 * (z_top + z_bottom),
            shank_mass=m_shank,
            shank_ixx=s_ixx,
            shank_izz=s_izz,
            shank_radius=r_s,
            shank_length=length,
        )
        part = "bolt_head"
        shapes = [
            ("bolt_head", "convex", (2 * f / math.sqrt(3.0), f, h), grip_z, v, fc),
            ("bolt_shank", "cylinder", (r_s, length), 0.5 * (z_top + z_bottom), None, None),
        ]
    elif obj.kind == "bottle_cap":
        r, h = catalog.CAP_DIAMETER_M / 2.0, catalog.CAP_HEIGHT_M
        m_cap = rho * math.pi * r * r * h  # a solid cap: heavier than a shell, still light
        ixx, izz = _clamp("cap", _cylinder_inertia(m_cap, r, h), clamps)
        urdf = _fill(
            "bottle_cap.urdf.in",
            tmpdir / "object.urdf",
            **common,
            cap_z=grip_z,
            cap_mass=m_cap,
            cap_ixx=ixx,
            cap_izz=izz,
            cap_radius=r,
            cap_height=h,
        )
        part = "cap"
        shapes = [("cap", "cylinder", (r, h), grip_z, None, None)]
    else:
        tx, ty, tz = catalog.FAUCET_TAB_SIZE_M
        stem_h = grip_z - tz / 2.0
        r_s = FAUCET_STEM_RADIUS_M
        m_stem = rho * math.pi * r_s * r_s * stem_h
        s_ixx, s_izz = _clamp("faucet_stem", _cylinder_inertia(m_stem, r_s, stem_h), clamps)
        m_tab = rho * tx * ty * tz
        t_ixx, t_iyy, t_izz = _clamp(
            "faucet_tab",
            (
                m_tab * (ty * ty + tz * tz) / 12,
                m_tab * (tx * tx + tz * tz) / 12,
                m_tab * (tx * tx + ty * ty) / 12,
            ),
            clamps,
        )
        urdf = _fill(
            "faucet.urdf.in",
            tmpdir / "object.urdf",
            **common,
            stem_z=stem_h / 2.0,
            stem_mass=m_stem,
            stem_ixx=s_ixx,
            stem_izz=s_izz,
            stem_radius=r_s,
            stem_height=stem_h,
            tab_z=grip_z,
            tab_mass=m_tab,
            tab_ixx=t_ixx,
            tab_iyy=t_iyy,
            tab_izz=t_izz,
            tab_x=tx,
            tab_y=ty,
            tab_zsize=tz,
            stop_lower=math.radians(obj.end_stop_deg) * min(0.0, scenario.turn_sign),
            stop_upper=math.radians(obj.end_stop_deg) * max(0.0, scenario.turn_sign),
        )
        part = "faucet_tab"
        shapes = [
            ("faucet_stem", "cylinder", (r_s, stem_h), stem_h / 2.0, None, None),
            ("faucet_tab", "box", (tx, ty, tz), grip_z, None, None),
        ]

    pos, orn = _pose(T_obj)
    body = pb.loadURDF(
        str(urdf),
        basePosition=pos,
        baseOrientation=orn,
        useFixedBase=True,
        # Implicit cylinders: the default tessellated hull makes a "round" cap a polygon whose
        # edges wedge the pads (inverted contact normals on release) - found by the executor.
        flags=pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_IMPLICIT_CYLINDER,
        physicsClientId=client,
    )
    joints: dict[str, int] = {}
    link_names: dict[int, str] = {-1: "object_base"}
    for j in range(pb.getNumJoints(body, physicsClientId=client)):
        info = pb.getJointInfo(body, j, physicsClientId=client)
        joints[info[1].decode()] = j
        link_names[j] = info[12].decode()
    by_link = {n: j for j, n in link_names.items()}
    pb.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
    for j in link_names:
        if j >= 0:
            # Separate calls: combined with maxJointVelocity, the friction is not applied.
            pb.changeDynamics(
                body, j, lateralFriction=mat.friction, jointDamping=0.0, physicsClientId=client
            )
            pb.changeDynamics(body, j, maxJointVelocity=MAX_JOINT_VELOCITY, physicsClientId=client)
    geometry = [
        BodyGeometry(
            name=name,
            shape=shape,
            size=size,
            T_base=_offset(T_obj, z),
            body=body,
            link=by_link[name],
            moving=True,
            vertices=verts,
            faces=faces,
        )
        for name, shape, size, z, verts, faces in shapes
    ]
    if obj.kind == "faucet":
        friction = obj.friction_torque_nm
    else:
        assert scenario.thread is not None  # guaranteed by the scenario validator
        friction = scenario.thread.friction_torque_nm
    return ObjectBodies(
        body=body,
        advance_joint=joints["advance"],
        turn_joint=joints["turn"],
        part_link=by_link[part],
        part_name=part,
        link_names=link_names,
        lead_m_per_rad=_lead(scenario),
        friction_torque_nm=friction,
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
    """Fixture (bolt block, bottle body + neck, or valve body) and the pedestal to the floor."""
    obj = scenario.object
    T_obj = scenario.T_base_object()
    grey = "0.55 0.57 0.60 1"
    out: list[StaticBody] = []
    if obj.kind == "bolt":
        spec = catalog.BOLTS[obj.size]
        side = max(FIXTURE_MIN_SIDE_M, 2.5 * spec.across_flats)
        size: tuple[float, ...] = (side, side, FIXTURE_HEIGHT_M)
        out.append(
            _load_static(client, tmpdir, "fixture", "box", size, _offset(T_obj, -size[2] / 2), grey)
        )
        depth = FIXTURE_HEIGHT_M
    elif obj.kind == "bottle_cap":
        r = catalog.BOTTLE_DIAMETER_M / 2.0
        h = BOTTLE_BODY_HEIGHT_M
        out.append(
            _load_static(
                client,
                tmpdir,
                "fixture",
                "cylinder",
                (r, h),
                _offset(T_obj, -h / 2),
                "0.7 0.85 0.9 1",
            )
        )
        # Only the neck's support ring is a shape: the threaded neck inside the cap is what the
        # thread joint replaces, and a full neck would sit 1 mm beside the closed pads.
        top = 0.5 * catalog.FINGER_TIP_CLEARANCE_M
        rn = catalog.NECK_DIAMETER_M / 2.0
        out.append(
            _load_static(
                client,
                tmpdir,
                "bottle_neck",
                "cylinder",
                (rn, top),
                _offset(T_obj, top / 2),
                "0.7 0.85 0.9 1",
            )
        )
        depth = h
    else:
        size = VALVE_BODY_SIZE_M
        out.append(
            _load_static(client, tmpdir, "fixture", "box", size, _offset(T_obj, -size[2] / 2), grey)
        )
        depth = size[2]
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
