"""FCL distances (as the checker queries them) equal closed-form values."""

from __future__ import annotations

import fcl
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.check.clearance import fcl_distance, segment_distance


def _obj(geom: fcl.CollisionGeometry, p, R=None) -> fcl.CollisionObject:
    R = np.eye(3) if R is None else np.asarray(R, float)
    return fcl.CollisionObject(geom, fcl.Transform(R, np.asarray(p, float)))


def _capsule_sphere(seed: int) -> tuple[fcl.CollisionObject, fcl.CollisionObject, float]:
    rng = np.random.default_rng(seed)
    R = Rotation.random(random_state=seed).as_matrix()
    p = rng.normal(scale=0.2, size=3)
    r_c, lz, r_s = 0.05, 0.2, 0.03
    while True:
        c = rng.normal(scale=0.3, size=3)
        a, b = p - R[:, 2] * lz / 2, p + R[:, 2] * lz / 2
        u = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        d = float(np.linalg.norm(a + u * (b - a) - c) - r_c - r_s)
        if d > 1e-3:
            break
    return _obj(fcl.Capsule(r_c, lz), p, R), _obj(fcl.Sphere(r_s), c), d


@pytest.mark.parametrize("seed", range(6), ids=lambda s: f"pose{s}")
def test_capsule_sphere_distance_is_exact(seed: int) -> None:
    cap, sph, expected = _capsule_sphere(seed)
    assert fcl_distance(cap, sph) == pytest.approx(expected, abs=1e-9)
    assert fcl_distance(sph, cap) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize(
    ("offset", "expected"),
    [
        ((0.30, 0.01, 0.02), 0.30 - 0.05 - 0.04),  # face to face along x
        ((0.02, 0.40, -0.03), 0.40 - 0.10 - 0.06),  # face to face along y
        ((0.30, 0.30, 0.00), float(np.hypot(0.30 - 0.09, 0.30 - 0.16))),  # edge to edge
        ((0.30, 0.30, 0.40), float(np.linalg.norm([0.21, 0.14, 0.40 - 0.17]))),  # corner
    ],
    ids=["face_x", "face_y", "edge", "corner"],
)
@pytest.mark.parametrize("seed", [0, 1], ids=["rot0", "rot1"])
def test_box_box_distance_is_exact(offset, expected: float, seed: int) -> None:
    """Boxes with half sizes (0.05, 0.1, 0.15) and (0.04, 0.06, 0.02), both rotated by R."""
    R = Rotation.random(random_state=seed).as_matrix()
    a = _obj(fcl.Box(0.10, 0.20, 0.30), [0, 0, 0], R)
    b = _obj(fcl.Box(0.08, 0.12, 0.04), R @ np.asarray(offset), R)
    assert fcl_distance(a, b) == pytest.approx(expected, abs=1e-9)


def test_penetration_is_a_negative_depth() -> None:
    a = _obj(fcl.Sphere(0.05), [0, 0, 0])
    b = _obj(fcl.Sphere(0.03), [0.06, 0, 0])
    assert fcl_distance(a, b) == pytest.approx(0.06 - 0.08, abs=1e-5)


@pytest.mark.parametrize("seed", range(4), ids=lambda s: f"seed{s}")
def test_segment_distance_matches_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p1, q1, p2, q2 = rng.normal(size=(4, 50, 3))
    q2[:5] = p2[:5]  # degenerate second segments (points)
    q1[5:8] = p1[5:8]
    # Reference: sample the first segment densely, exact point-to-segment distance to the second.
    s = np.linspace(0, 1, 2001)
    A = p1[:, None] + s[None, :, None] * (q1 - p1)[:, None]  # (50, 2001, 3)
    d2 = (q2 - p2)[:, None]
    L2 = np.maximum(np.sum(d2 * d2, axis=-1), 1e-300)
    u = np.clip(np.sum((A - p2[:, None]) * d2, axis=-1) / L2, 0, 1)
    brute = np.linalg.norm(A - (p2[:, None] + u[..., None] * d2), axis=-1).min(axis=1)
    d = segment_distance(p1, q1, p2, q2)
    assert np.all(d <= brute + 1e-12)  # a true minimum is never above a sampled one
    assert np.allclose(d, brute, atol=1e-4)  # sampling error of the reference


@pytest.mark.parametrize("seed", range(4))
def test_overlapping_capsules_give_their_exact_depth(seed: int) -> None:
    """Penetration depth of two capsules is r1 + r2 minus their segments' distance; the
    checker's signed query must give it, parallel (the degenerate case) or not."""
    rng = np.random.default_rng(seed)
    r1, l1, r2, l2 = 0.05, 0.2, 0.04, 0.15
    for i in range(50):
        R1 = Rotation.random(random_state=rng.integers(1 << 30)).as_matrix()
        R2 = R1 if i % 2 else Rotation.random(random_state=rng.integers(1 << 30)).as_matrix()
        p1 = rng.normal(scale=0.01, size=3)
        p2 = p1 + R1[:, 2] * rng.uniform(-0.1, 0.1) + rng.normal(scale=0.02, size=3)
        seg = segment_distance(
            p1 - R1[:, 2] * l1 / 2,
            p1 + R1[:, 2] * l1 / 2,
            p2 - R2[:, 2] * l2 / 2,
            p2 + R2[:, 2] * l2 / 2,
        )
        exact = float(seg) - r1 - r2
        d = fcl_distance(_obj(fcl.Capsule(r1, l1), p1, R1), _obj(fcl.Capsule(r2, l2), p2, R2))
        assert d == pytest.approx(exact, abs=1e-4), (i, d, exact)
