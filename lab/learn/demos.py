"""What the learner needs from the demonstrations and the scenario, in the learner's form.

- :func:`approach_demo`: the approach demonstrations cleaned of sensor glitches (they would
  wreck a DMP fit) and, when there are several, averaged into one on a normalised time grid.
- :func:`superquadrics`: the scenario's obstacles as the potential fields see them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
from scipy.spatial.transform import Rotation

from lab.learn.potentials import Superquadric
from lab.learn.preprocess import remove_spikes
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
