"""Points on a superquadric obstacle's surface, for every stage that needs its shape as points.

The obstacles are superquadrics ``sum_i |x_i / a_i|^(2 n_i) = 1`` in their own frame (semi-axes
``a_i`` > 0, integer exponents ``n_i`` >= 1: 1 is an ellipsoid, larger is box-like). The checker
turns them into convex hulls for FCL and the simulator into convex meshes for PyBullet; both
sample the surface here, so the two stages see one shape.

Why bisection along rays: with unequal exponents there is no closed form for where a ray from
the centre leaves the surface, but the left-hand side grows monotonically along every ray, so
bisection finds the crossing to machine precision for any exponents. The point returned is the
inner end of the final bracket: it never lies outside the surface.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["cube_directions", "surface_points"]

#: Bisection steps: the bracket shrinks below one ulp of the crossing well before this.
BISECTION_STEPS = 60


def surface_points(
    semi_axes: Sequence[float], exponents: Sequence[int], directions: np.ndarray
) -> np.ndarray:
    """Where the rays from the centre along ``directions`` (n, 3) (any length, non-zero) cross
    the surface: (n, 3) m in the obstacle frame, each ``r * directions[k]`` with the largest
    ``r`` found inside.
    """
    a = np.asarray(semi_axes, dtype=float)
    e = 2 * np.asarray(exponents, dtype=int)
    d = np.asarray(directions, dtype=float)
    if a.shape != (3,) or np.any(a <= 0) or e.shape != (3,) or np.any(e < 2):
        raise ValueError(
            f"a superquadric needs 3 semi-axes > 0 and 3 exponents >= 1, got {a}, {e // 2}"
        )
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"directions must be (n, 3), got {d.shape}")
    # Along d the point r d is outside once one coordinate alone reaches its semi-axis.
    lo = np.zeros(len(d))
    hi = 1.0 / np.max(np.abs(d) / a, axis=1)
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        inside = np.sum((mid[:, None] * d / a) ** e, axis=1) <= 1.0
        lo = np.where(inside, mid, lo)
        hi = np.where(inside, hi, mid)
    return lo[:, None] * d


def cube_directions(semi_axes: Sequence[float], grid: int) -> np.ndarray:
    """Directions through a ``grid`` x ``grid`` lattice on each face of the bounding box
    ``|x_i| <= a_i`` (each point once): dense where a box-like superquadric has its edges."""
    g = np.linspace(-1.0, 1.0, grid)
    A, B = np.meshgrid(g, g)
    faces = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            pts = np.empty((A.size, 3))
            others = [i for i in range(3) if i != axis]
            pts[:, axis] = sign
            pts[:, others[0]] = A.ravel()
            pts[:, others[1]] = B.ravel()
            faces.append(pts)
    return np.unique(np.vstack(faces), axis=0) * np.asarray(semi_axes, dtype=float)
