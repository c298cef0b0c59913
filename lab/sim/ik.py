"""Inverse kinematics on a shadow robot in a second DIRECT client.

Why a shadow: PyBullet's IK reads the robot's current joint state, and resetting the simulated
robot mid-episode to seed IK would teleport it. One IK call misses by up to ~17 mm, so each solve
refines (reset the shadow to the answer, call again), wraps answers by 2π into the limits, tries
several seeds, and reports the residual; docs/traps.md §IK lists the traps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

from lab.sim.robot import RobotModel, load_robot

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class IKResult:
    """One IK answer: arm joints (rad), TCP residuals, and whether it is inside the limits."""

    q: np.ndarray
    position_error_m: float
    orientation_error_rad: float
    within_limits: bool

    def ok(self, tol_m: float = 1e-4, tol_rad: float = 1e-3) -> bool:
        return (
            self.within_limits
            and self.position_error_m <= tol_m
            and self.orientation_error_rad <= tol_rad
        )


def _wrap_into_limits(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    q = q.copy()
    for i in range(q.size):
        while q[i] > upper[i] and q[i] - TWO_PI >= lower[i]:
            q[i] -= TWO_PI
        while q[i] < lower[i] and q[i] + TWO_PI <= upper[i]:
            q[i] += TWO_PI
    return q


def orientation_error(q_xyzw_a: np.ndarray, q_xyzw_b: np.ndarray) -> float:
    """Angle (rad) of the rotation between two orientations."""
    d = abs(
        float(np.dot(q_xyzw_a, q_xyzw_b)) / (np.linalg.norm(q_xyzw_a) * np.linalg.norm(q_xyzw_b))
    )
    return 2.0 * float(np.arccos(min(1.0, d)))


class IKSolver:
    """IK service for the robot URDF on its own DIRECT client (create one per process)."""

    #: Seeds tried when no warm start is given or the warm start fails: the home posture, a
    #: posture reaching backwards (the paper's targets sit near 174° azimuth), and elbow variants.
    SEEDS = (
        (0.0, 0.5, 0.0, -1.4, 0.0, 1.2, 0.0),
        (0.0, -0.6, 0.0, 1.4, 0.0, -1.0, 0.0),
        (np.pi / 2, 0.5, 0.0, -1.4, 0.0, 1.2, 0.0),
        (-np.pi / 2, 0.5, 0.0, -1.4, 0.0, 1.2, 0.0),
        (0.0, 0.9, 0.0, -0.8, 0.0, 1.0, 0.0),
    )

    def __init__(self, refine_iterations: int = 12, max_ik_iterations: int = 200) -> None:
        self.client = pb.connect(pb.DIRECT)
        self.robot: RobotModel = load_robot(self.client)
        self.refine_iterations = refine_iterations
        self.max_ik_iterations = max_ik_iterations

    def close(self) -> None:
        if pb.isConnected(self.client):
            pb.disconnect(self.client)

    def __enter__(self) -> IKSolver:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (m) and orientation (xyzw) in the base frame at arm joints ``q``."""
        self.robot.set_arm(q)
        return self.robot.tcp_pose()

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Linear and angular TCP Jacobians (3, 7) in the base frame at arm joints ``q`` (7,)."""
        r = self.robot
        n = len(r.arm) + len(r.fingers)
        lin, ang = pb.calculateJacobian(
            r.body,
            r.tcp,
            [0.0, 0.0, 0.0],
            [*np.asarray(q, dtype=float).tolist(), *([0.0] * len(r.fingers))],
            [0.0] * n,
            [0.0] * n,
            physicsClientId=self.client,
        )
        return np.asarray(lin)[:, : len(r.arm)], np.asarray(ang)[:, : len(r.arm)]

    def _refine(self, seed: np.ndarray, p: np.ndarray, q_xyzw: np.ndarray) -> np.ndarray:
        r = self.robot
        q = seed.copy()
        r.set_arm(q)
        for _ in range(self.refine_iterations):
            sol = pb.calculateInverseKinematics(
                r.body,
                r.tcp,
                p.tolist(),
                q_xyzw.tolist(),
                maxNumIterations=self.max_ik_iterations,
                residualThreshold=1e-9,
                physicsClientId=self.client,
            )
            q = np.asarray(sol[:7])
            r.set_arm(q)
            pos, _ = r.tcp_pose()
            if np.linalg.norm(pos - p) < 1e-7:
                break
        return q

    def _evaluate(self, q: np.ndarray, p: np.ndarray, q_xyzw: np.ndarray) -> IKResult:
        r = self.robot
        q = _wrap_into_limits(q, r.lower, r.upper)
        pos, orn = self.fk(q)
        inside = bool(np.all(q >= r.lower) and np.all(q <= r.upper))
        return IKResult(q, float(np.linalg.norm(pos - p)), orientation_error(orn, q_xyzw), inside)

    def solve(
        self,
        position: np.ndarray,
        orientation_xyzw: np.ndarray,
        seed: np.ndarray | None = None,
        tol_m: float = 1e-4,
    ) -> IKResult:
        """Best IK answer for a TCP pose; tries ``seed`` first, then the fixed seed list."""
        p = np.asarray(position, dtype=float)
        o = np.asarray(orientation_xyzw, dtype=float)
        o = o / np.linalg.norm(o)
        seeds = ([np.asarray(seed, dtype=float)] if seed is not None else []) + [
            np.asarray(s) for s in self.SEEDS
        ]
        best: IKResult | None = None
        for s in seeds:
            res = self._evaluate(self._refine(s, p, o), p, o)
            if best is None or _score(res) < _score(best):
                best = res
            if res.ok(tol_m):
                break
        assert best is not None
        return best

    def solve_path(
        self,
        positions: np.ndarray,
        orientations_xyzw: np.ndarray,
        q_start: np.ndarray | None = None,
    ) -> list[IKResult]:
        """IK along a path with warm starts, so neighbouring waypoints stay on one branch."""
        out: list[IKResult] = []
        seed = q_start
        for p, o in zip(positions, orientations_xyzw, strict=True):
            res = self.solve(p, o, seed=seed)
            out.append(res)
            seed = res.q
        return out


def _score(res: IKResult) -> float:
    return (
        res.position_error_m + 0.1 * res.orientation_error_rad + (0.0 if res.within_limits else 1.0)
    )
