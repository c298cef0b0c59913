"""The screwed object kinds: one class per kind, owning its data-sheet facts and its body.

Every question that depends on what is being screwed (how high the pads grip, how wide they
close, how far the open pads must clear, which grip yaws are equivalent, whether there is an
end stop, how the part advances per turn, which URDF template and fixture it has) is answered
by the kind's class, so no other module branches on ``object.kind``. A new kind is one new
subclass of :class:`ObjectModel` here (it registers itself by its ``kind``) plus its URDF
template in ``urdf/``; the schema's object block names the kind.

Object frame (``lab/catalog.py``): origin on the axis at the fixture's top face, z out of it.
Pure data and arithmetic (no PyBullet): ``lab/sim/objects.py`` loads what :meth:`ObjectModel.body`
and :meth:`ObjectModel.fixture` describe, the checker and the executor read the facts.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from lab import catalog

#: Fixture block height of a bolt [m] and the smallest footprint side [m].
FIXTURE_HEIGHT_M = 0.05
FIXTURE_MIN_SIDE_M = 0.08
#: Thread engagement of a bolt's shank inside the fixture, in bolt diameters.
SHANK_ENGAGEMENT_D = 1.2
#: Bottle body below the object origin (the neck's base) [m], and the faucet's valve body [m].
BOTTLE_BODY_HEIGHT_M = 0.15
VALVE_BODY_SIZE_M = (0.08, 0.06, 0.05)
FAUCET_STEM_RADIUS_M = 0.006
#: A turn that ends within this of a hard end stop is at the stop, not past it [deg]; the
#: simulated stop (``lab/sim/screw_thread.py``) counts an overshoot beyond it as passed.
END_STOP_TOLERANCE_DEG = 0.5
#: A stated grip yaw within this of a valid grip (a flat-on equivalent) is that grip [deg]:
#: the squeezing pads turn the part onto its flats by that little; further off they close on
#: corners or edges.
GRIP_YAW_TOLERANCE_DEG = 2.0
#: Fixture colours (RGBA strings as the URDF templates take them).
GREY = "0.55 0.57 0.60 1"
GLASS = "0.7 0.85 0.9 1"

#: ``clamp(link name, principal inertias) -> inertias used``: how the simulator keeps light
#: links stable (``lab/sim/objects.py``); the models compute the physical values.
Clamp = Callable[[str, tuple[float, ...]], list[float]]


@dataclass(frozen=True)
class LinkShape:
    """One collision shape of the object: ``link`` name, ``shape`` and ``size`` as in
    ``lab.sim.objects.BodyGeometry``, centred on the axis at height ``z`` m in the object frame.
    """

    link: str
    shape: str
    size: tuple[float, ...]
    z: float
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass(frozen=True)
class ObjectBody:
    """What to load: the URDF ``template`` (in ``urdf/``) and its kind-specific ``values``,
    the meshes it names (file name -> vertices (n,3) m, triangles (m,3)), the collision shapes
    and the gripped ``part`` link.
    """

    template: str
    values: dict[str, object]
    shapes: tuple[LinkShape, ...]
    part: str
    meshes: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


@dataclass(frozen=True)
class FixturePart:
    """One static fixture shape, centred on the axis at height ``z`` m in the object frame."""

    name: str
    shape: str
    size: tuple[float, ...]
    z: float
    rgba: str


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
    return v, hull_faces(v)


def hull_faces(v: np.ndarray) -> np.ndarray:
    """Triangles of the convex hull of ``v`` (n, 3), each oriented outwards."""
    from scipy.spatial import ConvexHull  # here: loading a scenario must not import SciPy

    hull = ConvexHull(v)
    faces = hull.simplices.copy()
    centre = v.mean(axis=0)
    for k, (i, j, m) in enumerate(faces):
        n = np.cross(v[j] - v[i], v[m] - v[i])
        if np.dot(n, v[i] - centre) < 0:
            faces[k] = (i, m, j)
    return faces


def cylinder_inertia(m: float, r: float, length: float) -> tuple[float, float]:
    """(I_xx = I_yy, I_zz) of a solid cylinder about its centre [kg m^2]."""
    return m * (3 * r * r + length * length) / 12.0, m * r * r / 2.0


class ObjectModel(ABC):
    """One object kind: its data-sheet facts and the body the simulator loads.

    Built from the scenario's ``object`` block (``spec``); the methods that depend on the
    thread or the task take those blocks as arguments.
    """

    #: The schema's ``object.kind`` tag; subclasses register themselves under it.
    kind: ClassVar[str]
    #: Link name of the gripped part in the URDF template.
    part_name: ClassVar[str]
    #: Rotation that maps the gripped part onto itself between the pads [rad] (0: round).
    symmetry_rad: ClassVar[float]
    #: Whether the part turns on a thread (a ``thread`` block is required) or on a bare stem.
    threaded: ClassVar[bool] = True
    #: What the pads close on at grip yaw 0 and its equivalents (named in bad-input messages).
    grip_faces: ClassVar[str] = "the part"

    _registry: ClassVar[dict[str, type[ObjectModel]]] = {}

    def __init_subclass__(cls, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        ObjectModel._registry[cls.kind] = cls

    def __init__(self, spec: Any) -> None:
        self.spec = spec

    # -- grip yaws ----------------------------------------------------------------------------
    def grip_yaw_problem(self, yaw_deg: float) -> str | None:
        """Why a stated grip yaw puts the pads on no valid grip, or None.

        Yaw 0 puts the pads on two faces (hex flats, the tab's sides); its symmetric
        equivalents (every ``symmetry_rad``) are as good, anything else lands them on corners
        or edges. A round part (``symmetry_rad == 0``) takes any yaw.
        """
        if self.symmetry_rad == 0.0:
            return None
        sym = math.degrees(self.symmetry_rad)
        off = (yaw_deg + 0.5 * sym) % sym - 0.5 * sym
        if abs(off) <= GRIP_YAW_TOLERANCE_DEG:
            return None
        half = round(180 / sym)
        valid = ", ".join(f"{k * sym:g}" for k in range(1 - half, half + 1))
        return (
            f"a yaw that puts the pads on {self.grip_faces}: {valid} deg "
            f"(each within {GRIP_YAW_TOLERANCE_DEG:g} deg), or none to let the lab choose"
        )

    # -- data-sheet facts ---------------------------------------------------------------------
    @property
    @abstractmethod
    def part_height_m(self) -> float:
        """Height of the gripped part along the axis [m]."""

    @property
    @abstractmethod
    def grip_width_m(self) -> float:
        """Width between the pads when gripping [m]."""

    @property
    @abstractmethod
    def part_radius_m(self) -> float:
        """Largest radius of the gripped part about the axis (what the open pads clear) [m]."""

    @property
    def face_half_length_m(self) -> float:
        """Half the length of the flat face the part turns a pad with [m] (lab.models.grip_hold);
        0 for a round part, which holds by friction alone."""
        return 0.0

    #: Lowest the gripped part's bottom may sit above the object origin [m].
    min_grip_bottom_m: ClassVar[float] = 0.0

    def grip_height_m(self, advance_m: float) -> float:
        """Height of the TCP above the object origin at the grasp, before turning.

        The gripped part is raised so that the finger tips still clear the fixture by
        ``catalog.FINGER_TIP_CLEARANCE_M`` after the object has advanced ``advance_m`` into it.
        """
        h = self.part_height_m
        bottom = (
            abs(advance_m)
            + catalog.FINGER_TIP_CLEARANCE_M
            + max(0.0, catalog.TCP_ABOVE_FINGER_TIPS_M - h / 2)
        )
        return max(bottom, self.min_grip_bottom_m) + h / 2

    @property
    def end_stop_deg(self) -> float | None:
        """Hard end stop of the turn [deg] from the start angle, or None (free turning)."""
        return None

    def stop_range_rad(self, turn_sign: float) -> tuple[float, float] | None:
        """Allowed turn range (low, high) [rad] about +z for a task turning in ``turn_sign``."""
        stop = self.end_stop_deg
        if stop is None:
            return None
        end = math.radians(stop)
        return (0.0, end) if turn_sign > 0 else (-end, 0.0)

    def lead_m_per_rad(self, thread: Any) -> float:
        """Signed advance along +z per rad of turn about +z [m/rad] (``thread`` block or None)."""
        if not self.threaded or thread is None:
            return 0.0
        hand = 1.0 if thread.hand == "right" else -1.0
        return hand * (thread.pitch_mm / 1000.0) / (2.0 * math.pi)

    def friction_torque_nm(self, thread: Any) -> float:
        """Torque that must be exceeded to turn the part [Nm]."""
        if thread is None:
            raise ValueError(f"a {self.kind} needs a 'thread' block (friction_torque_nm)")
        return float(thread.friction_torque_nm)

    # -- bodies -------------------------------------------------------------------------------
    @abstractmethod
    def body(self, grip_z: float, density: float, clamp: Clamp, turn_sign: float) -> ObjectBody:
        """The moving object with its gripped part centred at ``grip_z`` m above the origin."""

    @abstractmethod
    def fixture(self) -> tuple[tuple[FixturePart, ...], float]:
        """The static fixture shapes and how deep the fixture reaches below the origin [m]."""


class Bolt(ObjectModel):
    """ISO 4017 hex head bolt in a threaded block; the pads grip two opposite flats."""

    kind = "bolt"
    part_name = "bolt_head"
    symmetry_rad = math.pi / 3.0
    grip_faces = "two opposite hex flats"

    @property
    def iso(self) -> catalog.BoltSpec:
        return catalog.BOLTS[self.spec.size]

    @property
    def part_height_m(self) -> float:
        return self.iso.head_height

    @property
    def grip_width_m(self) -> float:
        return self.iso.across_flats

    @property
    def face_half_length_m(self) -> float:
        return self.iso.across_flats / (2.0 * math.sqrt(3.0))  # a hexagon's side is s / √3

    @property
    def part_radius_m(self) -> float:
        return self.iso.across_flats / math.sqrt(3.0)

    def pitch_problem(self, pitch_mm: float) -> str | None:
        """Why ``pitch_mm`` is not this size's catalogue pitch, or None when it is."""
        coarse = self.iso.pitch * 1000.0
        if math.isclose(pitch_mm, coarse, rel_tol=0.0, abs_tol=1e-9):
            return None
        return f"an ISO {self.iso.size} bolt has a {coarse:g} mm pitch, got {pitch_mm:g} mm"

    def body(self, grip_z: float, density: float, clamp: Clamp, turn_sign: float) -> ObjectBody:
        spec = self.iso
        f, h = spec.across_flats, spec.head_height
        v, fc = hex_prism_mesh(f, h)
        mesh = f"hex_{spec.size}.obj"
        m_head = density * (math.sqrt(3.0) / 2.0) * f * f * h
        ixx, izz = clamp(
            "bolt_head", (m_head * (5 * f * f / 72 + h * h / 12), m_head * 5 * f * f / 36)
        )
        r_s = spec.diameter / 2.0
        z_bottom = -SHANK_ENGAGEMENT_D * spec.diameter
        z_top = grip_z - h / 2.0
        length = z_top - z_bottom
        m_shank = density * math.pi * r_s * r_s * length
        s_ixx, s_izz = clamp("bolt_shank", cylinder_inertia(m_shank, r_s, length))
        z_shank = 0.5 * (z_top + z_bottom)
        values: dict[str, object] = {
            "size": spec.size,
            "head_z": grip_z,
            "head_mass": m_head,
            "head_ixx": ixx,
            "head_izz": izz,
            "head_mesh": mesh,
            "shank_z": z_shank,
            "shank_mass": m_shank,
            "shank_ixx": s_ixx,
            "shank_izz": s_izz,
            "shank_radius": r_s,
            "shank_length": length,
        }
        shapes = (
            LinkShape("bolt_head", "convex", (2 * f / math.sqrt(3.0), f, h), grip_z, v, fc),
            LinkShape("bolt_shank", "cylinder", (r_s, length), z_shank),
        )
        return ObjectBody("bolt.urdf.in", values, shapes, self.part_name, {mesh: (v, fc)})

    def fixture(self) -> tuple[tuple[FixturePart, ...], float]:
        side = max(FIXTURE_MIN_SIDE_M, 2.5 * self.iso.across_flats)
        block = FixturePart(
            "fixture", "box", (side, side, FIXTURE_HEIGHT_M), -FIXTURE_HEIGHT_M / 2, GREY
        )
        return (block,), FIXTURE_HEIGHT_M


class BottleCap(ObjectModel):
    """A round screw cap on a bottle with a 28 mm PCO neck; any grip yaw is as good."""

    kind = "bottle_cap"
    part_name = "cap"
    symmetry_rad = 0.0

    @property
    def part_height_m(self) -> float:
        return catalog.CAP_HEIGHT_M

    @property
    def grip_width_m(self) -> float:
        return catalog.CAP_DIAMETER_M

    @property
    def part_radius_m(self) -> float:
        return catalog.CAP_DIAMETER_M / 2.0

    def body(self, grip_z: float, density: float, clamp: Clamp, turn_sign: float) -> ObjectBody:
        r, h = catalog.CAP_DIAMETER_M / 2.0, catalog.CAP_HEIGHT_M
        m_cap = density * math.pi * r * r * h  # a solid cap: heavier than a shell, still light
        ixx, izz = clamp("cap", cylinder_inertia(m_cap, r, h))
        values: dict[str, object] = {
            "cap_z": grip_z,
            "cap_mass": m_cap,
            "cap_ixx": ixx,
            "cap_izz": izz,
            "cap_radius": r,
            "cap_height": h,
        }
        shapes = (LinkShape("cap", "cylinder", (r, h), grip_z),)
        return ObjectBody("bottle_cap.urdf.in", values, shapes, self.part_name)

    def fixture(self) -> tuple[tuple[FixturePart, ...], float]:
        r, h = catalog.BOTTLE_DIAMETER_M / 2.0, BOTTLE_BODY_HEIGHT_M
        # Only the neck's support ring is a shape: the threaded neck inside the cap is what the
        # thread joint replaces, and a full neck would sit 1 mm beside the closed pads.
        top = 0.5 * catalog.FINGER_TIP_CLEARANCE_M
        rn = catalog.NECK_DIAMETER_M / 2.0
        return (
            FixturePart("fixture", "cylinder", (r, h), -h / 2, GLASS),
            FixturePart("bottle_neck", "cylinder", (rn, top), top / 2, GLASS),
        ), h


class Faucet(ObjectModel):
    """A quarter-turn faucet handle: a flat tab on a stem, gripped across its thickness, with a
    hard end stop and no thread (it does not advance)."""

    kind = "faucet"
    part_name = "faucet_tab"
    symmetry_rad = math.pi
    grip_faces = "the tab's two sides"
    threaded = False
    min_grip_bottom_m = catalog.FAUCET_STEM_HEIGHT_M

    @property
    def part_height_m(self) -> float:
        return catalog.FAUCET_TAB_SIZE_M[2]

    @property
    def grip_width_m(self) -> float:
        return catalog.FAUCET_TAB_SIZE_M[1]

    @property
    def face_half_length_m(self) -> float:
        return catalog.FAUCET_TAB_SIZE_M[0] / 2.0

    @property
    def part_radius_m(self) -> float:
        tx, ty, _ = catalog.FAUCET_TAB_SIZE_M
        return 0.5 * math.hypot(tx, ty)

    @property
    def end_stop_deg(self) -> float | None:
        return float(self.spec.end_stop_deg)

    def friction_torque_nm(self, thread: Any) -> float:
        return float(self.spec.friction_torque_nm)

    def body(self, grip_z: float, density: float, clamp: Clamp, turn_sign: float) -> ObjectBody:
        tx, ty, tz = catalog.FAUCET_TAB_SIZE_M
        stem_h = grip_z - tz / 2.0
        r_s = FAUCET_STEM_RADIUS_M
        m_stem = density * math.pi * r_s * r_s * stem_h
        s_ixx, s_izz = clamp("faucet_stem", cylinder_inertia(m_stem, r_s, stem_h))
        m_tab = density * tx * ty * tz
        t_ixx, t_iyy, t_izz = clamp(
            "faucet_tab",
            (
                m_tab * (ty * ty + tz * tz) / 12,
                m_tab * (tx * tx + tz * tz) / 12,
                m_tab * (tx * tx + ty * ty) / 12,
            ),
        )
        lower, upper = self.stop_range_rad(turn_sign) or (0.0, 0.0)
        values: dict[str, object] = {
            "stem_z": stem_h / 2.0,
            "stem_mass": m_stem,
            "stem_ixx": s_ixx,
            "stem_izz": s_izz,
            "stem_radius": r_s,
            "stem_height": stem_h,
            "tab_z": grip_z,
            "tab_mass": m_tab,
            "tab_ixx": t_ixx,
            "tab_iyy": t_iyy,
            "tab_izz": t_izz,
            "tab_x": tx,
            "tab_y": ty,
            "tab_zsize": tz,
            "stop_lower": lower,
            "stop_upper": upper,
        }
        shapes = (
            LinkShape("faucet_stem", "cylinder", (r_s, stem_h), stem_h / 2.0),
            LinkShape("faucet_tab", "box", (tx, ty, tz), grip_z),
        )
        return ObjectBody("faucet.urdf.in", values, shapes, self.part_name)

    def fixture(self) -> tuple[tuple[FixturePart, ...], float]:
        size = VALVE_BODY_SIZE_M
        return (FixturePart("fixture", "box", size, -size[2] / 2, GREY),), size[2]


def model_for(spec: Any) -> ObjectModel:
    """The model of an ``object`` block (anything with a ``kind`` the registry knows)."""
    try:
        cls = ObjectModel._registry[spec.kind]
    except KeyError:
        known = ", ".join(sorted(ObjectModel._registry))
        raise ValueError(f"unknown object kind {spec.kind!r}; expected one of {known}") from None
    return cls(spec)


def object_model(scenario: Any) -> ObjectModel:
    """The model of the scenario's object: the one lookup the rest of the lab calls."""
    return model_for(scenario.object)


def object_kinds() -> tuple[str, ...]:
    """Every registered object kind, sorted."""
    return tuple(sorted(ObjectModel._registry))
