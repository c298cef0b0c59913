"""Scene bodies: scenario obstacles at any pose, superquadric hulls, static body descriptions."""

from __future__ import annotations

from types import SimpleNamespace

import fcl
import numpy as np
import pytest

from lab.check.clearance import fcl_distance
from lab.check.scene import StaticBody, as_body, build_scene, superquadric_hull
from lab.scenario import Obstacle


def _sphere_at(p) -> fcl.CollisionObject:
    return fcl.CollisionObject(fcl.Sphere(0.01), fcl.Transform(np.asarray(p, float)))


def test_rotated_ellipsoid_obstacle_distance_along_its_axes(faucet) -> None:
    scene = build_scene(faucet)
    (lamp,) = scene.fcl_objects()
    T = faucet.obstacles[0].matrix()
    a = np.asarray(faucet.obstacles[0].semi_axes_m)
    for k in range(3):  # a sphere 0.1 m beyond the surface along each (rotated) axis
        p = T[:3, 3] + T[:3, k] * (a[k] + 0.1 + 0.01)
        assert fcl_distance(lamp, _sphere_at(p)) == pytest.approx(0.1, abs=1e-5)
    assert scene.names == ("lamp",) and scene.kinds == ("obstacle",)


@pytest.mark.parametrize("exponents", [(2, 2, 2), (4, 4, 4), (1, 3, 5)], ids=str)
def test_superquadric_hull_contains_the_surface_and_is_tight(exponents) -> None:
    a = np.array([0.05, 0.04, 0.06])
    prim = superquadric_hull(a, exponents)
    C = np.sum((prim.vertices / a) ** (2 * np.array(exponents)), axis=1) - 1.0
    assert C.min() >= 0.0  # every hull vertex on or outside the surface: conservative
    obj = fcl.CollisionObject(prim.geometry(), fcl.Transform())
    for k in range(3):
        p = np.zeros(3)
        p[k] = a[k] + 0.05 + 0.01
        d = fcl_distance(obj, _sphere_at(p))
        assert 0.05 - 1e-3 < d <= 0.05 + 1e-9  # within 1 mm, never more than the truth


def test_superquadric_box_mode_is_the_bounding_box() -> None:
    ob = Obstacle(
        name="crate", shape="superquadric", position_m=(0.5, 0.0, 0.3),
        semi_axes_m=(0.05, 0.1, 0.02), exponents=(4, 4, 4),
    )  # fmt: skip
    sc = SimpleNamespace(obstacles=(ob,))
    box = build_scene(sc, superquadric="box").bodies[0].primitive
    assert box.shape == "box" and box.size == pytest.approx((0.1, 0.2, 0.04))
    hull = build_scene(sc).bodies[0].primitive
    assert hull.shape == "convex"


def test_static_bodies_from_objects_mappings_and_meshes() -> None:
    T = np.eye(4)
    T[:3, 3] = (0.4, 0.1, 0.05)
    verts = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]], float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    items = [
        StaticBody("fixture", "box", (0.1, 0.1, 0.1), T),
        {"name": "pedestal", "shape": "cylinder", "size": (0.05, 0.2), "T_base": T},
        SimpleNamespace(name="tab", shape="convex", size=(0.1, 0.1, 0.1), T_base=T,
                        vertices=verts, faces=faces),
    ]  # fmt: skip
    sc = SimpleNamespace(obstacles=())
    scene = build_scene(sc, items)
    assert scene.names == ("fixture", "pedestal", "tab")
    assert scene.kinds == ("static",) * 3
    assert [b.primitive.shape for b in scene.bodies] == ["box", "cylinder", "convex"]


@pytest.mark.parametrize(
    "item",
    [
        {"name": "x", "shape": "box", "size": (0.1, 0.1)},
        {"name": "x", "shape": "cone", "size": (0.1, 0.1), "T_base": np.eye(4)},
        {"name": "x", "shape": "box", "size": (0.1, 0.1, -1), "T_base": np.eye(4)},
        {"name": "x", "shape": "box", "size": (0.1, 0.1, 0.1), "T_base": 2 * np.eye(4)},
    ],
    ids=["no_pose", "bad_shape", "negative_size", "not_rigid"],
)
def test_bad_static_bodies_are_rejected_with_a_message(item) -> None:
    with pytest.raises(ValueError):
        as_body(item)


def test_world_obstacle_copies_are_not_counted_twice(faucet) -> None:
    T = faucet.obstacles[0].matrix()
    dup = {"name": "obstacle:lamp", "shape": "ellipsoid", "size": (0.05, 0.04, 0.06), "T_base": T}
    scene = build_scene(faucet, [dup])
    assert scene.names == ("lamp",)
