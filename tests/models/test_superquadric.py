"""The one superquadric surface sampler: points on the surface, never outside, along the rays."""

from __future__ import annotations

import numpy as np
import pytest

from lab.models.superquadric import cube_directions, surface_points


def _gauge(p: np.ndarray, a: np.ndarray, n: np.ndarray) -> np.ndarray:
    return np.sum(np.abs(p / a) ** (2 * n), axis=1)


@pytest.mark.parametrize(
    ("a", "n"),
    [((0.1, 0.2, 0.15), (1, 1, 1)), ((0.08, 0.12, 0.3), (2, 3, 1)), ((0.3, 0.3, 0.05), (4, 4, 4))],
    ids=["ellipsoid", "mixed", "box-like"],
)
def test_points_lie_on_the_surface_along_their_rays(a, n) -> None:
    a, n = np.asarray(a), np.asarray(n)
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500, 3)) * rng.uniform(0.01, 5.0, size=(500, 1))  # any ray length
    p = surface_points(a, n, d)
    g = _gauge(p, a, n)
    assert np.all(g <= 1.0) and np.all(g > 1.0 - 1e-12)
    cos = np.sum(p * d, axis=1) / (np.linalg.norm(p, axis=1) * np.linalg.norm(d, axis=1))
    np.testing.assert_allclose(cos, 1.0, atol=1e-12)


def test_an_ellipsoid_is_reached_in_closed_form() -> None:
    a = np.array([0.1, 0.2, 0.3])
    d = np.eye(3)
    np.testing.assert_allclose(surface_points(a, (1, 1, 1), d), np.diag(a), rtol=1e-15)


def test_cube_directions_cover_each_face_lattice_once() -> None:
    d = cube_directions((0.1, 0.2, 0.3), 5)
    assert len(d) == 5**3 - 3**3  # the lattice points on the box's surface
    assert np.allclose(np.max(np.abs(d) / [0.1, 0.2, 0.3], axis=1), 1.0)


def test_bad_shapes_are_named() -> None:
    with pytest.raises(ValueError, match="3 semi-axes > 0 and 3 exponents >= 1"):
        surface_points((0.1, 0.0, 0.1), (1, 1, 1), np.eye(3))
    with pytest.raises(ValueError, match=r"directions must be \(n, 3\)"):
        surface_points((0.1, 0.1, 0.1), (1, 1, 1), np.ones(3))
