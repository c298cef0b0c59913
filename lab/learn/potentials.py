"""Obstacle shapes and the five DMP coupling terms (docs/method.md, paper Table 2).

The terms take their hyperparameters explicitly: the paper's Table 2 values are the scenario
schema's defaults (``lab.scenario.Potentials``), the one place they are written.

Every coupling term ``phi(y, v)`` returns the acceleration added unscaled to the DMP
transformation system ``tau z' = ... + phi(y, z)`` (paper Eq. 5). ``v`` is the DMP velocity
state ``z`` (``= tau * dy/dt``), ``y`` the position, both in the base frame (m, m/s).

Each term is a tiny frozen object with

- ``phi(y, v)``: ``(d,)`` or ``(n, d)`` acceleration,
- ``potential(y, v)``: the potential ``U`` whose negative position gradient is ``phi``
  (``nan`` for the steering angle term, which is not a gradient field),
- ``kernel()``: a closure over plain floats ``(y0, y1, y2, v0, v1, v2) -> (a0, a1, a2, C)``
  used in the DMP hot loop (``C`` = isopotential value of the shape, ``inf`` for point terms).

2-D problems are embedded in 3-D with a zero third coordinate: every formula below then stays
in the plane and the steering term turns towards the correct side (the axis ``(o - y) x v``
flips sign with the side of the obstacle).
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from lab.learn.arrays import as_array
from lab.learner_needs import METHODS as LEARNER_METHODS
from lab.models.superquadric import cube_directions, surface_points

__all__ = [
    "FIELD_METHODS",
    "METHODS",
    "Coupling",
    "FieldSum",
    "PointDynamic",
    "PointStatic",
    "Steering",
    "Superquadric",
    "VolumeDynamic",
    "VolumeStatic",
    "boundary_points",
    "field_parameters",
    "make_field",
]

#: The approach methods, in the paper's order: the plain DMP and the five fields (the one list;
#: it lives in the import-free lab.learner_needs so that the scenario schema can use it cheaply).
METHODS: tuple[str, ...] = LEARNER_METHODS
#: Every method but the plain DMP: the ones with a potential field and its hyperparameters.
FIELD_METHODS: tuple[str, ...] = METHODS[1:]

Kernel = Callable[[float, float, float, float, float, float], tuple[float, float, float, float]]

_EPS = 1e-12
#: Floor on the isopotential value used inside the volume fields (the state is then already
#: in collision; the floor only keeps the acceleration finite).
C_FLOOR = 1e-3


#: The point methods see an obstacle as points on its boundary (the paper "extracts the features
#: of obstacles into points"; the reference implementation of its Table 2 sums the point field
#: over the boundary): in 3-D the 26 points where the rays through a 3 x 3 lattice on each face of
#: the bounding box (centres, edge midpoints, corners) cross the surface; in 2-D the 16 points
#: at equal angles around the curve. Their fields sum, so the gains of Table 2 act per point.
BOUNDARY_GRID_3D = 3
BOUNDARY_POINTS_2D = 16


def _as_vec(x: object, name: str, dims: tuple[int, ...] = (2, 3)) -> np.ndarray:
    return as_array(x, name, (dims,))


@dataclass(frozen=True, eq=False)
class Superquadric:
    """Superquadric isopotential ``C(y) = sum_i ((R^T (y - c))_i / a_i)^(2 n_i) - 1``.

    ``C = 0`` on the surface, ``C < 0`` inside (a collision), ``C > 0`` outside
    (Ginesi 2019; docs/method.md §Volume static).

    Parameters
    ----------
    center : (d,) m, base frame, d = 2 or 3.
    semi_axes : (d,) m, all > 0.
    exponents : (d,) ints ``n_i >= 1`` (1 = ellipsoid, larger = box-like).
    rotation : (d, d) rotation matrix ``R_base_obstacle`` (columns = obstacle axes in base).
    """

    center: np.ndarray
    semi_axes: np.ndarray
    exponents: np.ndarray = field(default=None)  # type: ignore[assignment]
    rotation: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        c = _as_vec(self.center, "Superquadric.center")
        d = c.shape[0]
        a = _as_vec(self.semi_axes, "Superquadric.semi_axes", (d,))
        if np.any(a <= 0):
            raise ValueError(f"Superquadric.semi_axes must be > 0, got {a}")
        n_raw = np.ones(d) if self.exponents is None else np.asarray(self.exponents)
        if n_raw.shape != (d,) or np.any(n_raw < 1) or np.any(n_raw != np.round(n_raw)):
            raise ValueError(f"Superquadric.exponents must be {d} integers >= 1, got {n_raw}")
        R = np.eye(d) if self.rotation is None else np.asarray(self.rotation, dtype=float)
        if R.shape != (d, d) or not np.allclose(R.T @ R, np.eye(d), atol=1e-9):
            raise ValueError(f"Superquadric.rotation must be a ({d},{d}) rotation matrix")
        if np.linalg.det(R) < 0:
            raise ValueError("Superquadric.rotation must have det +1 (a rotation)")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "semi_axes", a)
        object.__setattr__(self, "exponents", n_raw.astype(int))
        object.__setattr__(self, "rotation", R)

    @property
    def dim(self) -> int:
        """Number of spatial dimensions d."""
        return int(self.center.shape[0])

    def _local(self, y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        if y.shape[-1] != self.dim:
            raise ValueError(f"points must have last dimension {self.dim}, got {y.shape}")
        return (y - self.center) @ self.rotation  # R^T (y - c), row-vector form

    def C(self, y: np.ndarray) -> np.ndarray | float:
        """Isopotential value, ``(...,d) -> (...)`` (dimensionless)."""
        s = self._local(y) / self.semi_axes
        out = np.sum(s ** (2 * self.exponents), axis=-1) - 1.0
        return float(out) if out.ndim == 0 else out

    def grad_C(self, y: np.ndarray) -> np.ndarray:
        """Gradient ``dC/dy``, ``(..., d) -> (..., d)`` in 1/m, base frame."""
        s = self._local(y) / self.semi_axes
        e = 2 * self.exponents
        g_local = e * s ** (e - 1) / self.semi_axes
        return g_local @ self.rotation.T

    def embedded3(self) -> tuple[list[float], list[float], list[int], list[list[float]]]:
        """Centre, semi-axes, exponents and rotation embedded in 3-D (plain Python lists)."""
        d = self.dim
        c = [*self.center.tolist(), *([0.0] * (3 - d))]
        a = [*self.semi_axes.tolist(), *([1.0] * (3 - d))]
        n = [*self.exponents.tolist(), *([1] * (3 - d))]
        R = np.eye(3)
        R[:d, :d] = self.rotation
        return c, a, n, R.tolist()

    def to_dict(self) -> dict:
        """JSON-able description."""
        return {
            "center": self.center.tolist(),
            "semi_axes": self.semi_axes.tolist(),
            "exponents": self.exponents.tolist(),
            "rotation": self.rotation.tolist(),
        }


def boundary_points(shape: Superquadric) -> np.ndarray:
    """Points on ``shape``'s surface as the point methods see it, (n, d) m in the base frame:
    26 in 3-D, 16 in 2-D (``BOUNDARY_GRID_3D``, ``BOUNDARY_POINTS_2D``)."""
    if shape.dim == 3:
        d = cube_directions(shape.semi_axes, BOUNDARY_GRID_3D)
        local = surface_points(shape.semi_axes, shape.exponents, d)
    else:
        ang = np.linspace(0.0, 2.0 * np.pi, BOUNDARY_POINTS_2D, endpoint=False)
        d = np.column_stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)])
        a3 = [*shape.semi_axes.tolist(), 1.0]
        n3 = [*shape.exponents.tolist(), 1]
        local = surface_points(a3, n3, d)[:, :2]
    return shape.center + local @ shape.rotation.T


def _sq_kernel(shape: Superquadric, local: bool = False):
    """Float closure ``(y0,y1,y2,v0,v1,v2) -> (C, g(3), Hv(3), Hg(3))`` for a superquadric.

    With ``local=True`` the arguments are in the shape's own frame (centre 0, axes aligned).
    """
    c, a, n, R = shape.embedded3()
    if local:
        c, R = [0.0, 0.0, 0.0], np.eye(3).tolist()
    c0, c1, c2 = c
    ia0, ia1, ia2 = 1.0 / a[0], 1.0 / a[1], 1.0 / a[2]
    e0, e1, e2 = 2 * n[0], 2 * n[1], 2 * n[2]
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R

    def ev(y0, y1, y2, v0, v1, v2):
        d0, d1, d2 = y0 - c0, y1 - c1, y2 - c2
        s0 = (r00 * d0 + r10 * d1 + r20 * d2) * ia0
        s1 = (r01 * d0 + r11 * d1 + r21 * d2) * ia1
        s2 = (r02 * d0 + r12 * d1 + r22 * d2) * ia2
        p0, p1, p2 = s0 ** (e0 - 2), s1 ** (e1 - 2), s2 ** (e2 - 2)
        C = p0 * s0 * s0 + p1 * s1 * s1 + p2 * s2 * s2 - 1.0
        gl0, gl1, gl2 = e0 * p0 * s0 * ia0, e1 * p1 * s1 * ia1, e2 * p2 * s2 * ia2
        h0 = e0 * (e0 - 1) * p0 * ia0 * ia0
        h1 = e1 * (e1 - 1) * p1 * ia1 * ia1
        h2 = e2 * (e2 - 1) * p2 * ia2 * ia2
        g0 = r00 * gl0 + r01 * gl1 + r02 * gl2
        g1 = r10 * gl0 + r11 * gl1 + r12 * gl2
        g2 = r20 * gl0 + r21 * gl1 + r22 * gl2
        vl0 = (r00 * v0 + r10 * v1 + r20 * v2) * h0
        vl1 = (r01 * v0 + r11 * v1 + r21 * v2) * h1
        vl2 = (r02 * v0 + r12 * v1 + r22 * v2) * h2
        hv0 = r00 * vl0 + r01 * vl1 + r02 * vl2
        hv1 = r10 * vl0 + r11 * vl1 + r12 * vl2
        hv2 = r20 * vl0 + r21 * vl1 + r22 * vl2
        gl0, gl1, gl2 = gl0 * h0, gl1 * h1, gl2 * h2
        hg0 = r00 * gl0 + r01 * gl1 + r02 * gl2
        hg1 = r10 * gl0 + r11 * gl1 + r12 * gl2
        hg2 = r20 * gl0 + r21 * gl1 + r22 * gl2
        return C, g0, g1, g2, hv0, hv1, hv2, hg0, hg1, hg2

    return ev


class Coupling:
    """Shared interface of the coupling terms (see module docstring)."""

    dim: int

    def kernel(self, local: bool = False) -> Kernel:  # pragma: no cover - interface
        """Float kernel; ``local=True``: arguments and result in :meth:`frame` coordinates."""
        raise NotImplementedError

    def frame(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(R (3, 3), c (3,))`` of a frame ``y = R y_local + c`` (embedded in 3-D) in which
        the kernel is cheapest, or None. The DMP is isotropic (same K, D on every axis), so it
        can be integrated in this frame exactly and rotated back."""
        return None

    def shapes(self) -> list[Superquadric]:
        """Volume shapes whose isopotential the kernel reports (empty for point terms)."""
        return []

    def phi(self, y: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Acceleration ``(d,)`` (or ``(n, d)`` for a batch) at position y, velocity v."""
        y = np.asarray(y, dtype=float)
        v = np.asarray(v, dtype=float)
        if y.shape != v.shape or y.shape[-1] != self.dim:
            raise ValueError(f"y and v must both have shape (..., {self.dim}), got {y.shape}")
        k = self.kernel()
        d = self.dim
        Y = np.zeros((int(np.prod(y.shape[:-1], dtype=int)), 3))
        Vv = np.zeros_like(Y)
        Y[:, :d] = y.reshape(-1, d)
        Vv[:, :d] = v.reshape(-1, d)
        out = np.array([k(*yy, *vv)[:3] for yy, vv in zip(Y.tolist(), Vv.tolist(), strict=True)])
        return out[:, :d].reshape(y.shape)

    def potential(self, y: np.ndarray, v: np.ndarray) -> float:  # pragma: no cover
        raise NotImplementedError


def _check_point(center: object, name: str) -> np.ndarray:
    return _as_vec(center, name)


def _check_pos(value: float, name: str, allow_zero: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ValueError(f"{name} must be a positive finite number, got {value}")
    return value


class PointStatic(Coupling):
    """Khatib's static point potential (field 1).

    ``U = eta/2 (1/p - 1/p0)^2`` for ``p <= p0``; ``phi = eta (1/p - 1/p0)(y - o)/p^3``.

    Parameters
    ----------
    obstacle_center : (d,) m. p0 : influence radius, m. eta : gain, m^3/s^2.
    """

    def __init__(self, obstacle_center: np.ndarray, p0: float, eta: float) -> None:
        self.o = _check_point(obstacle_center, "PointStatic.obstacle_center")
        self.dim = self.o.shape[0]
        self.p0 = _check_pos(p0, "PointStatic.p0")
        self.eta = _check_pos(eta, "PointStatic.eta", allow_zero=True)

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        return np.eye(3), np.array([*self.o.tolist(), 0.0][:3])

    def kernel(self, local: bool = False) -> Kernel:
        o0, o1, o2 = (0.0, 0.0, 0.0) if local else [*self.o.tolist(), 0.0][:3]
        p0sq, ip0, eta, inf = self.p0**2, 1.0 / self.p0, self.eta, math.inf

        def k(y0, y1, y2, v0, v1, v2):
            d0, d1, d2 = y0 - o0, y1 - o1, y2 - o2
            p2 = d0 * d0 + d1 * d1 + d2 * d2
            if p2 >= p0sq:
                return 0.0, 0.0, 0.0, inf
            p = math.sqrt(p2) if p2 > 1e-18 else 1e-9
            s = eta * (1.0 / p - ip0) / (p * p * p)
            return s * d0, s * d1, s * d2, inf

        return k

    def potential(self, y: np.ndarray, v: np.ndarray) -> float:
        """``U = eta/2 (1/p - 1/p0)^2`` inside the influence radius, else 0."""
        p = float(np.linalg.norm(np.asarray(y, float) - self.o))
        return 0.5 * self.eta * (1.0 / p - 1.0 / self.p0) ** 2 if p <= self.p0 else 0.0


class PointDynamic(Coupling):
    """Park 2008 dynamic point potential (field 2).

    ``cos(theta) = <v, y - o>/(|v| p)``; ``U = lam (-cos)^beta |v| / p`` when ``cos < 0``;
    ``phi = lam (-cos)^(beta-1) |v|/p [beta grad(cos) - cos grad(p)/p]``.
    """

    def __init__(self, center: np.ndarray, lam: float, beta: float) -> None:
        self.o = _check_point(center, "PointDynamic.center")
        self.dim = self.o.shape[0]
        self.lam = _check_pos(lam, "PointDynamic.lam", allow_zero=True)
        self.beta = float(beta)
        if not self.beta >= 1.0:
            raise ValueError(f"PointDynamic.beta must be >= 1, got {beta}")

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        return np.eye(3), np.array([*self.o.tolist(), 0.0][:3])

    def kernel(self, local: bool = False) -> Kernel:
        o0, o1, o2 = (0.0, 0.0, 0.0) if local else [*self.o.tolist(), 0.0][:3]
        lam, beta, bm1, inf = self.lam, self.beta, self.beta - 1.0, math.inf

        def k(y0, y1, y2, v0, v1, v2):
            d0, d1, d2 = y0 - o0, y1 - o1, y2 - o2
            p = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            vn = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
            if vn < _EPS or p < _EPS:
                return 0.0, 0.0, 0.0, inf
            cos = (v0 * d0 + v1 * d1 + v2 * d2) / (vn * p)
            if cos >= 0.0:
                return 0.0, 0.0, 0.0, inf
            pref = lam * (-cos) ** bm1 * vn / p
            a = beta / (vn * p)
            b = -(beta + 1.0) * cos / (p * p)  # beta*(-cos d/p^2) - cos d/p^2
            return (
                pref * (a * v0 + b * d0),
                pref * (a * v1 + b * d1),
                pref * (a * v2 + b * d2),
                inf,
            )

        return k

    def potential(self, y: np.ndarray, v: np.ndarray) -> float:
        """``U = lam (-cos theta)^beta |v| / p`` for ``cos theta < 0``, else 0."""
        d = np.asarray(y, float) - self.o
        v = np.asarray(v, float)
        p, vn = np.linalg.norm(d), np.linalg.norm(v)
        cos = float(v @ d / (vn * p))
        return self.lam * (-cos) ** self.beta * vn / p if cos < 0 else 0.0


class Steering(Coupling):
    """Hoffmann 2009 steering angle term (field 3); not a gradient field.

    ``phi = gamma R v varphi exp(-beta varphi)``, ``varphi`` = angle between ``o - y`` and
    ``v``, ``R`` the +90 deg rotation about ``(o - y) x v`` (so ``R v = k x v``, k the unit
    axis); zero when ``varphi >= pi/2``. ``phi`` is orthogonal to ``v`` (does no work).
    """

    def __init__(self, center: np.ndarray, gamma: float, beta: float) -> None:
        self.o = _check_point(center, "Steering.center")
        self.dim = self.o.shape[0]
        self.gamma = _check_pos(gamma, "Steering.gamma", allow_zero=True)
        self.beta = _check_pos(beta, "Steering.beta", allow_zero=True)

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        return np.eye(3), np.array([*self.o.tolist(), 0.0][:3])

    def kernel(self, local: bool = False) -> Kernel:
        o0, o1, o2 = (0.0, 0.0, 0.0) if local else [*self.o.tolist(), 0.0][:3]
        gamma, beta, half_pi, inf = self.gamma, self.beta, 0.5 * math.pi, math.inf

        def k(y0, y1, y2, v0, v1, v2):
            d0, d1, d2 = o0 - y0, o1 - y1, o2 - y2
            r0, r1, r2 = d1 * v2 - d2 * v1, d2 * v0 - d0 * v2, d0 * v1 - d1 * v0
            rn = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
            dot = d0 * v0 + d1 * v1 + d2 * v2
            if rn < _EPS or dot <= 0.0:  # straight at it (angle 0) or moving away
                return 0.0, 0.0, 0.0, inf
            ang = math.atan2(rn, dot)  # exact angle between o - y and v
            if ang >= half_pi:
                return 0.0, 0.0, 0.0, inf
            s = gamma * ang * math.exp(-beta * ang) / rn
            # R v = k x v with k = r / |r|
            return s * (r1 * v2 - r2 * v1), s * (r2 * v0 - r0 * v2), s * (r0 * v1 - r1 * v0), inf

        return k

    def potential(self, y: np.ndarray, v: np.ndarray) -> float:
        """Not defined (the steering term is not the gradient of a potential): nan."""
        return math.nan


class VolumeStatic(Coupling):
    """Ginesi 2019 static volume potential (field 4).

    ``U = A exp(-eta C)/C``; ``phi = A exp(-eta C)(eta/C + 1/C^2) grad C``.
    """

    def __init__(self, shape: Superquadric, A: float, eta: float) -> None:
        if not isinstance(shape, Superquadric):
            raise ValueError(f"VolumeStatic.shape must be a Superquadric, got {type(shape)}")
        self.shape = shape
        self.dim = shape.dim
        self.A = _check_pos(A, "VolumeStatic.A", allow_zero=True)
        self.eta = _check_pos(eta, "VolumeStatic.eta", allow_zero=True)

    def shapes(self) -> list[Superquadric]:
        return [self.shape]

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        c, _, _, R = self.shape.embedded3()
        return np.asarray(R), np.asarray(c)

    def kernel(self, local: bool = False) -> Kernel:
        A, eta, exp = self.A, self.eta, math.exp
        if local and np.all(self.shape.exponents == 1):
            k0, k1, k2 = (2.0 / a**2 for a in self.shape.embedded3()[1])

            def ke(y0, y1, y2, v0, v1, v2):
                C = 0.5 * (k0 * y0 * y0 + k1 * y1 * y1 + k2 * y2 * y2) - 1.0
                Cc = C if C > C_FLOOR else C_FLOOR
                s = A * exp(-eta * Cc) * (eta / Cc + 1.0 / (Cc * Cc))
                return s * k0 * y0, s * k1 * y1, s * k2 * y2, C

            return ke
        ev = _sq_kernel(self.shape, local)

        def k(y0, y1, y2, v0, v1, v2):
            C, g0, g1, g2 = ev(y0, y1, y2, v0, v1, v2)[:4]
            Cc = C if C > C_FLOOR else C_FLOOR
            s = A * exp(-eta * Cc) * (eta / Cc + 1.0 / (Cc * Cc))
            return s * g0, s * g1, s * g2, C

        return k

    def potential(self, y: np.ndarray, v: np.ndarray) -> float:
        """``U = A exp(-eta C) / C`` (outside the shape)."""
        C = float(self.shape.C(np.asarray(y, float)))
        return self.A * math.exp(-self.eta * C) / C


class VolumeDynamic(Coupling):
    """Ginesi 2021 dynamic volume potential (field 5), with the exact eta factor.

    ``cos = <grad C, v>/(|grad C||v|)``; ``U = lam (-cos)^beta |v| / C^eta`` when ``cos < 0``;
    ``phi = lam |v| (-cos)^(beta-1) C^(-eta) [beta grad(cos) - eta cos grad C / C]``.
    """

    def __init__(self, shape: Superquadric, lam: float, beta: float, eta: float) -> None:
        if not isinstance(shape, Superquadric):
            raise ValueError(f"VolumeDynamic.shape must be a Superquadric, got {type(shape)}")
        self.shape = shape
        self.dim = shape.dim
        self.lam = _check_pos(lam, "VolumeDynamic.lam", allow_zero=True)
        self.beta = float(beta)
        if not self.beta >= 1.0:
            raise ValueError(f"VolumeDynamic.beta must be >= 1, got {beta}")
        self.eta = _check_pos(eta, "VolumeDynamic.eta", allow_zero=True)

    def shapes(self) -> list[Superquadric]:
        return [self.shape]

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        c, _, _, R = self.shape.embedded3()
        return np.asarray(R), np.asarray(c)

    def kernel(self, local: bool = False) -> Kernel:
        lam, beta, bm1, eta = self.lam, self.beta, self.beta - 1.0, self.eta
        sqrt = math.sqrt
        if local and np.all(self.shape.exponents == 1):
            k0, k1, k2 = (2.0 / a**2 for a in self.shape.embedded3()[1])

            def ke(y0, y1, y2, v0, v1, v2):
                g0, g1, g2 = k0 * y0, k1 * y1, k2 * y2
                C = 0.5 * (g0 * y0 + g1 * y1 + g2 * y2) - 1.0
                gv = g0 * v0 + g1 * v1 + g2 * v2
                if gv >= 0.0:
                    return 0.0, 0.0, 0.0, C
                vn = sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                gn = sqrt(g0 * g0 + g1 * g1 + g2 * g2)
                if vn < _EPS or gn < _EPS:
                    return 0.0, 0.0, 0.0, C
                cos = gv / (gn * vn)
                Cc = C if C > C_FLOOR else C_FLOOR
                pref = lam * vn * (-cos) ** bm1 * Cc**-eta
                a = beta / (vn * gn)
                b = -beta * gv / (vn * gn * gn * gn)
                c = -eta * cos / Cc
                return (
                    pref * k0 * (a * v0 + b * g0) + pref * c * g0,
                    pref * k1 * (a * v1 + b * g1) + pref * c * g1,
                    pref * k2 * (a * v2 + b * g2) + pref * c * g2,
                    C,
                )

            return ke
        ev = _sq_kernel(self.shape, local)

        def k(y0, y1, y2, v0, v1, v2):
            C, g0, g1, g2, hv0, hv1, hv2, hg0, hg1, hg2 = ev(y0, y1, y2, v0, v1, v2)
            vn = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
            gn = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
            if vn < _EPS or gn < _EPS:
                return 0.0, 0.0, 0.0, C
            gv = g0 * v0 + g1 * v1 + g2 * v2
            cos = gv / (gn * vn)
            if cos >= 0.0:
                return 0.0, 0.0, 0.0, C
            Cc = C if C > C_FLOOR else C_FLOOR
            pref = lam * vn * (-cos) ** bm1 * Cc**-eta
            a = beta / (vn * gn)  # grad cos = (Hv |g| - gv Hg/|g|)/(|v||g|^2)
            b = -beta * gv / (vn * gn * gn * gn)
            c = -eta * cos / Cc
            return (
                pref * (a * hv0 + b * hg0 + c * g0),
                pref * (a * hv1 + b * hg1 + c * g1),
                pref * (a * hv2 + b * hg2 + c * g2),
                C,
            )

        return k

    def potential(self, y: np.ndarray, v: np.ndarray) -> float:
        """``U = lam (-cos theta)^beta |v| / C^eta`` for ``cos theta < 0``, else 0."""
        y = np.asarray(y, float)
        v = np.asarray(v, float)
        g = self.shape.grad_C(y)
        C = float(self.shape.C(y))
        vn = np.linalg.norm(v)
        cos = float(g @ v / (np.linalg.norm(g) * vn))
        return self.lam * (-cos) ** self.beta * vn / C**self.eta if cos < 0 else 0.0


class FieldSum(Coupling):
    """Sum of several coupling terms (several obstacles); reports the smallest C."""

    def __init__(self, terms: Sequence[Coupling]) -> None:
        terms = list(terms)
        if not terms:
            raise ValueError("FieldSum needs at least one term")
        dims = {t.dim for t in terms}
        if len(dims) != 1:
            raise ValueError(f"FieldSum terms must share one dimension, got {sorted(dims)}")
        self.terms = terms
        self.dim = dims.pop()

    def shapes(self) -> list[Superquadric]:
        return [s for t in self.terms for s in t.shapes()]

    def kernel(self, local: bool = False) -> Kernel:
        if local:
            raise ValueError("FieldSum has no local frame")
        ks = [t.kernel() for t in self.terms]
        if len(ks) == 1:
            return ks[0]

        def k(y0, y1, y2, v0, v1, v2):
            a0 = a1 = a2 = 0.0
            cmin = math.inf
            for kk in ks:
                b0, b1, b2, c = kk(y0, y1, y2, v0, v1, v2)
                a0 += b0
                a1 += b1
                a2 += b2
                if c < cmin:
                    cmin = c
            return a0, a1, a2, cmin

        return k

    def potential(self, y: np.ndarray, v: np.ndarray) -> float:
        """Sum of the terms' potentials."""
        return float(sum(t.potential(y, v) for t in self.terms))


class PointSetSum(FieldSum):
    """The sum of one point term over many points (an obstacle's boundary points), with one
    vectorised kernel: the same field as :class:`FieldSum` of the terms, at a fraction of the
    cost of calling one closure per point in the DMP's hot loop."""

    def __init__(self, terms: Sequence[Coupling]) -> None:
        super().__init__(terms)
        kinds = {type(t) for t in self.terms}
        if len(kinds) != 1 or not kinds <= {PointStatic, PointDynamic, Steering}:
            raise ValueError("PointSetSum sums terms of one point class")
        self.cls = kinds.pop()
        self.points = np.array([[*t.o.tolist(), 0.0][:3] for t in self.terms])
        first = self.terms[0]
        names = field_parameters_of(self.cls)
        if any(getattr(t, n) != getattr(first, n) for t in self.terms for n in names):
            raise ValueError("PointSetSum terms must share their parameters")
        self.params = {n: getattr(first, n) for n in names}

    def kernel(self, local: bool = False) -> Kernel:
        if local:
            raise ValueError("PointSetSum has no local frame")
        pts = [tuple(p) for p in self.points.tolist()]
        inf = math.inf
        if self.cls is PointStatic:
            p0sq, ip0, eta = self.params["p0"] ** 2, 1.0 / self.params["p0"], self.params["eta"]
            # No point is within p0 when the centre of the points is farther than p0 + spread.
            c = self.points.mean(axis=0)
            reach_sq = (
                self.params["p0"] + float(np.linalg.norm(self.points - c, axis=1).max())
            ) ** 2
            c0, c1, c2 = c.tolist()

            def k(y0, y1, y2, v0, v1, v2):
                if (y0 - c0) ** 2 + (y1 - c1) ** 2 + (y2 - c2) ** 2 >= reach_sq:
                    return 0.0, 0.0, 0.0, inf
                a0 = a1 = a2 = 0.0
                for o0, o1, o2 in pts:
                    d0, d1, d2 = y0 - o0, y1 - o1, y2 - o2
                    p2 = d0 * d0 + d1 * d1 + d2 * d2
                    if p2 >= p0sq:
                        continue
                    p = math.sqrt(p2) if p2 > 1e-18 else 1e-9
                    s = eta * (1.0 / p - ip0) / (p * p * p)
                    a0 += s * d0
                    a1 += s * d1
                    a2 += s * d2
                return a0, a1, a2, inf

        elif self.cls is PointDynamic:
            lam, beta = self.params["lam"], self.params["beta"]
            bm1 = beta - 1.0

            def k(y0, y1, y2, v0, v1, v2):
                vn = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                if vn < _EPS:
                    return 0.0, 0.0, 0.0, inf
                a0 = a1 = a2 = 0.0
                for o0, o1, o2 in pts:
                    d0, d1, d2 = y0 - o0, y1 - o1, y2 - o2
                    p = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                    if p < _EPS:
                        continue
                    cos = (v0 * d0 + v1 * d1 + v2 * d2) / (vn * p)
                    if cos >= 0.0:
                        continue
                    pref = lam * (-cos) ** bm1 * vn / p
                    a = pref * beta / (vn * p)
                    b = -pref * (beta + 1.0) * cos / (p * p)
                    a0 += a * v0 + b * d0
                    a1 += a * v1 + b * d1
                    a2 += a * v2 + b * d2
                return a0, a1, a2, inf

        else:
            gamma, beta, half_pi = self.params["gamma"], self.params["beta"], 0.5 * math.pi

            def k(y0, y1, y2, v0, v1, v2):
                r0 = r1 = r2 = 0.0  # the sum of s * (o - y) x v; the term is (that) x v
                for o0, o1, o2 in pts:
                    d0, d1, d2 = o0 - y0, o1 - y1, o2 - y2
                    c0, c1, c2 = d1 * v2 - d2 * v1, d2 * v0 - d0 * v2, d0 * v1 - d1 * v0
                    rn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
                    dot = d0 * v0 + d1 * v1 + d2 * v2
                    if rn < _EPS or dot <= 0.0:
                        continue
                    ang = math.atan2(rn, dot)
                    if ang >= half_pi:
                        continue
                    s = gamma * ang * math.exp(-beta * ang) / rn
                    r0 += s * c0
                    r1 += s * c1
                    r2 += s * c2
                return r1 * v2 - r2 * v1, r2 * v0 - r0 * v2, r0 * v1 - r1 * v0, inf

        return k


def field_parameters_of(cls: type) -> tuple[str, ...]:
    """The hyperparameter names of a term class (its keyword arguments after the first)."""
    return tuple(inspect.signature(cls).parameters)[1:]


_FACTORY: dict[str, tuple[type, bool]] = {
    "point_static": (PointStatic, False),
    "point_dynamic": (PointDynamic, False),
    "steering": (Steering, False),
    "volume_static": (VolumeStatic, True),
    "volume_dynamic": (VolumeDynamic, True),
}


@functools.cache
def field_parameters(method: str) -> tuple[str, ...]:
    """The hyperparameter names of one field method (its term's keyword arguments)."""
    cls, _ = _FACTORY[method]
    return tuple(inspect.signature(cls).parameters)[1:]


def make_field(
    method: str, obstacles: Sequence[Superquadric], params: Mapping[str, float] | None
) -> Coupling | None:
    """Build the coupling term of one method for all obstacles (their fields sum).

    Parameters
    ----------
    method : one of ``METHODS``; ``"none"`` returns None (and takes ``params=None``).
    obstacles : superquadrics; the point methods use the points of :func:`boundary_points`.
    params : every hyperparameter of the method, e.g. ``{"p0": 0.1, "eta": 1.0}``
        (:func:`field_parameters`; the scenario schema holds the paper's values).
    """
    if method not in METHODS:
        raise ValueError(f"unknown field method {method!r}; expected one of {METHODS}")
    if method == "none":
        return None
    names = field_parameters(method)
    given = dict(params or {})
    if set(given) != set(names):
        raise ValueError(f"{method!r} takes the parameters {names}, got {sorted(given)}")
    obstacles = list(obstacles)
    if not obstacles:
        return None
    cls, volume = _FACTORY[method]
    if volume:
        terms = [cls(ob, **given) for ob in obstacles]
    else:
        terms = [cls(p, **given) for ob in obstacles for p in boundary_points(ob)]
        return PointSetSum(terms)
    return terms[0] if len(terms) == 1 else FieldSum(terms)
