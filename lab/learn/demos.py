"""What the learner needs from the demonstrations and the scenario, in the learner's form.

- :func:`approach_demo`: the approach demonstrations cleaned of sensor glitches (they would
  wreck a DMP fit) and, when there are several, averaged into one on a normalised time grid.
- :func:`superquadrics`: the scenario's obstacles as superquadrics, optionally grown.
- :func:`tool_column_obstacles`: the obstacles as the potential fields see them, configuration-
  space obstacles of the TCP for the tool column (below).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.spatial.transform import Rotation

from lab.learn.potentials import Superquadric
from lab.learn.preprocess import remove_spikes
from lab.models.superquadric import cube_directions, surface_points
from lab.scenario import Scenario


class PoseDemo(Protocol):
    """A demonstration as the learner reads it (``lab.demo.data.Demonstration`` is one)."""

    t: np.ndarray

    def pose6(self) -> np.ndarray: ...


def clean_pose6(X: np.ndarray) -> tuple[np.ndarray, int]:
    """Remove sensor glitches from a (n, 6) pose sequence; returns it and how many were replaced."""
    res = remove_spikes(X)
    return res.X, int(res.n_replaced)


def approach_demo(demos: Sequence[PoseDemo]) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One approach demonstration to fit: t (n,) s from 0, positions (n, 3), quats (n, 4), outliers.

    Several demonstrations are averaged on a common normalised time grid (their mean duration,
    the median length), after spike removal each.
    """
    cleaned, outliers = [], 0
    for d in demos:
        X, n = clean_pose6(d.pose6())
        cleaned.append((np.asarray(d.t, dtype=float), X))
        outliers += n
    if len(cleaned) == 1:
        t, X = cleaned[0]
    else:
        n = int(np.median([len(t) for t, _ in cleaned]))
        u = np.linspace(0.0, 1.0, n)
        X = np.mean(
            [
                np.column_stack([np.interp(u, (ti - ti[0]) / (ti[-1] - ti[0]), c) for c in Xi.T])
                for ti, Xi in cleaned
            ],
            axis=0,
        )
        t = u * float(np.mean([ti[-1] - ti[0] for ti, _ in cleaned]))
    Q = Rotation.from_euler("xyz", X[:, 3:6]).as_quat()
    return t - t[0], X[:, :3], Q, outliers


def superquadrics(scenario: Scenario, grow_m: float = 0.0) -> list[Superquadric]:
    """The scenario's obstacles as superquadrics (rotated, base frame).

    ``grow_m`` adds to every semi-axis. The potential fields steer the TCP, a point, while the
    open gripper sweeps around it; the planner therefore sees each obstacle grown by
    ``learner.obstacle_inflation_m`` (the tool envelope). The checker and the executor measure
    clearance on the real shapes.
    """
    return [
        Superquadric(
            center=np.asarray(o.position_m, dtype=float),
            semi_axes=np.asarray(o.semi_axes_m, dtype=float) + grow_m,
            exponents=np.asarray(o.exponents),
            rotation=Rotation.from_euler("xyz", o.rpy_deg, degrees=True).as_matrix(),
        )
        for o in scenario.obstacles
    ]


#: What rides on the TCP at a fixed height, tool pointing down, m along the tool axis: the
#: fingertips 25 mm below the TCP up to the top of link 6, 0.32 m above it (the wrist; link 6
#: turns about the tool axis only with A7, so the column is a solid of revolution). Within the
#: radius ``learner.obstacle_inflation_m`` of the tool axis (the gripper body's corners, 78 mm;
#: links 6 and 7, 60 mm). ``tests/learn/test_approach.py`` checks both against the robot model.
TOOL_COLUMN_ABOVE_M = 0.32
TOOL_COLUMN_BELOW_M = 0.025
#: Box-like exponent of the grown shape along the column: its cross-section stays full over
#: the column's length instead of narrowing as an ellipsoid's would.
COLUMN_EXPONENT = 4
#: Fractions of the column tried, longest first, when the full column would swallow the start or
#: the goal (the TCP must be able to leave and reach them).
COLUMN_FRACTIONS = (1.0, 0.75, 0.5, 0.25, 0.0)
_VERTICAL_COS = math.cos(math.radians(1.0))


@dataclass(frozen=True)
class ColumnObstacle:
    """One obstacle as the fields see it: ``shape`` and the column length used, m."""

    shape: Superquadric
    column_m: float


def _column_shape(
    center: np.ndarray, R: np.ndarray, a: np.ndarray, n: np.ndarray, radius: float, column: float
) -> Superquadric:
    """``(R, a, n)`` grown by ``radius`` sideways and stretched down by ``column`` (R's z axis
    vertical, so its local x, y are horizontal)."""
    above = radius + TOOL_COLUMN_BELOW_M  # the fingertips reach below the TCP
    below = radius + column
    c = center + np.array([0.0, 0.0, 0.5 * (above - below)])
    round_ = circumscribing_ellipse_scale(int(n[0]), int(n[1]))
    semi = np.array([a[0] * round_ + radius, a[1] * round_ + radius, a[2] + 0.5 * (above + below)])
    expo = np.array([1, 1, max(int(n[2]), COLUMN_EXPONENT) if column > 0 else n[2]])
    return Superquadric(center=c, semi_axes=semi, exponents=expo, rotation=R)


def circumscribing_ellipse_scale(n0: int, n1: int) -> float:
    """Factor on the semi-axes of the ellipse ``(x/s a)^2 + (y/s b)^2 = 1`` that encloses the
    superquadric cross-section ``|x/a|^(2 n0) + |y/b|^(2 n1) <= 1`` (1 for an ellipse).

    Why: a flat face square to the approach is a trap for the potential fields (the gradient
    is antiparallel to the motion, with no sideways part, so the DMP stalls in front of it
    instead of going round); the ellipse through the box's corners has no flat face and still
    holds the whole box, so the fields see a rounded, slightly larger cross-section.
    """
    if n0 == 1 and n1 == 1:
        return 1.0
    u = np.linspace(0.0, 0.5 * math.pi, 721)
    x = np.cos(u) ** (1.0 / n0)  # the boundary |x|^(2 n0) + |y|^(2 n1) = 1 in its quadrant
    y = np.sin(u) ** (1.0 / n1)
    return float(np.sqrt(np.max(x**2 + y**2)))


def tool_column_obstacles(
    scenario: Scenario, start: np.ndarray, goal: np.ndarray
) -> list[ColumnObstacle]:
    """The configuration-space obstacles of the TCP for the tool column, tool pointing down.

    The fields steer the TCP, a point, but the gripper and the wrist above it sweep a column: the
    TCP is in collision when the column is, i.e. when it lies in the obstacle grown sideways by
    the column's radius (``learner.obstacle_inflation_m``) and stretched DOWN by the column's
    height above the TCP (a TCP that ducks under an obstacle drives the wrist into it) and up by
    the fingertips' reach below it. An obstacle whose own z axis is vertical keeps its frame
    (any yaw); a tilted one is first replaced by its upright bounding box (the one surface
    sampler). When the full column would put the start or the goal inside, the longest of
    ``COLUMN_FRACTIONS`` that does not is used (the arm links above the column are the checker's
    and the null-space IK's business).
    """
    radius = scenario.learner.obstacle_inflation_m
    out = []
    for o in scenario.obstacles:
        R = Rotation.from_euler("xyz", o.rpy_deg, degrees=True).as_matrix()
        a = np.asarray(o.semi_axes_m, dtype=float)
        n = np.asarray(o.exponents)
        c = np.asarray(o.position_m, dtype=float)
        if abs(R[2, 2]) < _VERTICAL_COS:  # tilted: its upright bounding box
            pts = surface_points(a, n, cube_directions(a, 9)) @ R.T
            c = c + 0.5 * (pts.max(axis=0) + pts.min(axis=0))
            a = 0.5 * (pts.max(axis=0) - pts.min(axis=0))
            n, R = np.full(3, COLUMN_EXPONENT), np.eye(3)
        for f in COLUMN_FRACTIONS:
            sq = _column_shape(c, R, a, n, radius, f * TOOL_COLUMN_ABOVE_M)
            if f == 0.0 or min(sq.C(start), sq.C(goal)) > 0.0:
                break
        out.append(ColumnObstacle(sq, f * TOOL_COLUMN_ABOVE_M))
    return out
