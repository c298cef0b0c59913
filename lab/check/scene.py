"""The static scene for the checker: the scenario's obstacles plus fixture, pedestal, table.

Obstacles come from ``scenario.obstacles``: an ellipsoid is an ``fcl.Ellipsoid`` (exact), a
box-like superquadric ``sum ((x_i / a_i)^(2 n_i)) = 1`` is the convex hull of points on its
surface (``fcl.Convex``, µs a query; a BVH mesh would cost ~300x more, docs/traps.md),
inflated so it contains the true surface (the check errs on the safe side), or on request the
bounding box ``|x_i| <= a_i`` (coarser, also containing it). Other static bodies arrive as
simple ``(name, shape, size, T_base)`` descriptions, e.g. from ``lab.sim.world``.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import fcl
import numpy as np
from scipy.spatial import ConvexHull

from lab.check.collision_model import Body, Primitive
from lab.models.superquadric import cube_directions, surface_points

__all__ = [
    "Scene",
    "StaticBody",
    "as_body",
    "build_scene",
    "obstacle_body",
    "superquadric_hull",
]

#: Lattice points per bounding-box edge used to sample a superquadric surface for its hull.
HULL_GRID = 14


@dataclass(frozen=True, eq=False)
class StaticBody:
    """A static body in the base frame.

    Parameters
    ----------
    name : semantic name used in reasons (``"fixture"``, ``"pedestal"``).
    shape : ``box`` (size = full extents, m), ``cylinder`` / ``capsule`` (radius, length),
        ``sphere`` (radius,), ``ellipsoid`` (semi-axes).
    T_base : (4, 4) pose of the shape's centre frame in the base frame.
    """

    name: str
    shape: str
    size: tuple[float, ...]
    T_base: np.ndarray


def as_body(item: Any) -> Body:
    """A :class:`Body` from a Body, a StaticBody, or any object / mapping with ``name``,
    ``shape``, ``size`` and ``T_base`` (or ``T_base_body``)."""
    if isinstance(item, Body):
        return item

    def get(key: str) -> Any:
        if isinstance(item, Mapping):
            return item.get(key)
        return getattr(item, key, None)

    name, shape, size = get("name"), get("shape"), get("size")
    T = get("T_base")
    if T is None:
        T = get("T_base_body")
    if name is None or shape is None or size is None or T is None:
        raise ValueError(
            f"static body {item!r} needs name, shape, size and T_base (4x4 pose in the base frame)"
        )
    T = np.asarray(T, dtype=float)
    if str(shape) in ("convex", "mesh"):
        verts, faces = get("vertices"), get("faces")
        if verts is None or faces is None:
            raise ValueError(f"static body {name!r}: a {shape} needs vertices and faces")
        prim = Primitive(str(shape), vertices=np.asarray(verts), faces=np.asarray(faces))
    if T.shape != (4, 4) or not np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-6):
        raise ValueError(f"static body {name!r}: T_base must be a 4x4 rigid transform")
    if str(shape) not in ("convex", "mesh"):
        size = (float(size),) if np.isscalar(size) else tuple(float(s) for s in size)
        prim = Primitive(str(shape), size)
    return Body(name=str(name), primitive=prim, T_parent_body=T)


def superquadric_hull(
    semi_axes: Sequence[float], exponents: Sequence[int], grid: int = HULL_GRID
) -> Primitive:
    """Convex hull (obstacle frame) containing the superquadric surface; cached per shape."""
    key = (tuple(float(v) for v in semi_axes), tuple(int(v) for v in exponents), int(grid))
    return _hull_cached(*key)


@functools.lru_cache(maxsize=64)
def _hull_cached(semi_axes: tuple[float, ...], exponents: tuple[int, ...], grid: int) -> Primitive:
    """The hull of surface samples lies inside the surface; it is scaled about the centre by the
    largest gauge excess found on a twice finer sampling, so the true surface is inside it
    (to sampling accuracy) and the check never reports more clearance than there is.
    """
    a = np.asarray(semi_axes, dtype=float)
    n = np.asarray(exponents, dtype=int)
    pts = surface_points(a, n, cube_directions(a, grid))
    hull = ConvexHull(pts)
    eq = hull.equations  # n . x + c <= 0 inside; c < 0 because the centre is inside
    # A twice finer lattice adds the cell and edge midpoints.
    dense = surface_points(a, n, cube_directions(a, 2 * grid - 1))
    E = eq[:, :3] / -eq[:, 3:4]
    gauge = max(float((dense[i : i + 512] @ E.T).max()) for i in range(0, len(dense), 512))
    scale = max(1.0, gauge) * (1.0 + 1e-9)
    return Primitive("convex", vertices=pts * scale, faces=hull.simplices)


def obstacle_body(obstacle: Any, superquadric: Literal["convex", "box"] = "convex") -> Body:
    """A :class:`Body` for one :class:`lab.scenario.Obstacle` (any pose)."""
    a = np.asarray(obstacle.semi_axes_m, dtype=float)
    n = np.asarray(obstacle.exponents, dtype=int)
    if obstacle.shape == "ellipsoid" or np.all(n == 1):
        prim = Primitive("ellipsoid", tuple(a))
    elif superquadric == "box":
        prim = Primitive("box", tuple(2.0 * a))
    else:
        prim = superquadric_hull(a, n)
    return Body(name=obstacle.name, primitive=prim, T_parent_body=obstacle.matrix())


@dataclass(frozen=True, eq=False)
class Scene:
    """Static bodies in the base frame; ``kinds[i]`` is ``"obstacle"`` or ``"static"``."""

    bodies: tuple[Body, ...]
    kinds: tuple[str, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.bodies)

    def fcl_objects(self) -> list[fcl.CollisionObject]:
        """One posed FCL object per body."""
        out = []
        for b in self.bodies:
            T = b.T_parent_body
            out.append(
                fcl.CollisionObject(b.primitive.geometry(), fcl.Transform(T[:3, :3], T[:3, 3]))
            )
        return out

    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding capsules in the base frame: endpoints (O, 2, 3) m and radii (O,) m."""
        if not self.bodies:
            return np.zeros((0, 2, 3)), np.zeros(0)
        seg, rad = [], []
        for b in self.bodies:
            s, r = b.primitive.bounding_segment()
            T = b.T_parent_body
            seg.append(s @ T[:3, :3].T + T[:3, 3])
            rad.append(r)
        return np.stack(seg), np.asarray(rad)


def build_scene(
    scenario: Any,
    static_bodies: Iterable[Any] = (),
    *,
    superquadric: Literal["convex", "box"] = "convex",
) -> Scene:
    """The checker's scene: every scenario obstacle, then the extra static bodies."""
    bodies = [obstacle_body(o, superquadric) for o in scenario.obstacles]
    kinds = ["obstacle"] * len(bodies)
    copies = {f"obstacle:{o.name}" for o in scenario.obstacles}
    for item in static_bodies:
        body = as_body(item)
        if body.name in copies:  # lab.sim.world lists the scenario's obstacles too
            continue
        bodies.append(body)
        kinds.append("static")
    names = [b.name for b in bodies]
    if len(set(names)) != len(names):
        raise ValueError(f"scene body names must be unique, got {names}")
    return Scene(tuple(bodies), tuple(kinds))
