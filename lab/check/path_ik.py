"""Joint paths for TCP paths: warm-started damped least squares on the numpy kinematics.

Why not call :class:`lab.sim.ik.IKSolver` at every waypoint: its refine loop costs ~1-2 ms a
waypoint (docs/traps.md), ~2 s for six candidates at 200 waypoints. Here the paths of all
candidates advance in lockstep: a predictor pass takes one Newton step per waypoint from the
previous waypoint's answer (so neighbours stay on one branch; a minimum-norm step does not wander
in the null space), then all waypoints are polished together in one batch. The PyBullet IK is
kept as the fallback for a waypoint the local solver cannot reach (and seeds the first waypoint
when no start configuration is given), so a branch change shows up as a jump the checker names.

Redundancy resolution: the iiwa has one degree of freedom more than the TCP task. The predictor
spends it, in the task's null space (so the TCP path is untouched), on two objectives: keep the
joints off their limits, and, given an :class:`ObstacleAvoidance`, keep the upper arm (links
2-5, which the elbow's self-motion moves; the wrist and the tool are fixed by the TCP pose) away
from the obstacles: each body within ``influence_m`` of an obstacle (FCL distance and nearest
points) is pushed along the separating direction through its point Jacobian's transpose.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import fcl
import numpy as np
from scipy.spatial.transform import Rotation

from lab.check.clearance import segment_distance
from lab.check.collision_model import RobotCollisionModel

__all__ = ["ObstacleAvoidance", "PathIK", "orientation_log", "solve_paths"]

#: Damping of the least-squares step (rad-equivalent); negligible away from singularities.
DAMPING = 1e-3
#: Largest joint step of one Newton iteration (rad); keeps far starts stable.
MAX_STEP_RAD = 0.5
#: Null-space push away from a joint limit, per waypoint, as a fraction of the intrusion into
#: the band LIMIT_BAND_RAD before the limit (small, so neighbours stay close).
LIMIT_GAIN = 0.1
LIMIT_BAND_RAD = np.radians(15.0)
#: TCP motion between waypoints (m) at and above which the null-space push acts in full.
NULL_PUSH_STEP_M = 1e-3
#: Obstacle avoidance in the null space: distance below which a body is pushed (m), the push's
#: gain (rad per m of intrusion, per waypoint) and its largest joint step per waypoint (rad).
AVOID_INFLUENCE_M = 0.10
AVOID_GAIN = 1.0
AVOID_MAX_STEP_RAD = 0.03
#: The bodies the elbow's self-motion moves: those moved by A1..A2 up to A1..A5.
AVOID_MOVING_JOINTS = (2, 3, 4, 5)
#: Newton iterations for the first waypoint (it may start far from a given q_start).
FIRST_ITERATIONS = 30
#: Batch polishing iterations after the predictor pass.
POLISH_ITERATIONS = 8
#: Converged when both residuals are below these (far below every tolerance in use).
CONVERGED_M = 1e-10
CONVERGED_RAD = 1e-9


class IKLike(Protocol):
    """What is used of :class:`lab.sim.ik.IKSolver` (duck-typed for tests)."""

    def solve(
        self,
        position: np.ndarray,
        orientation_xyzw: np.ndarray,
        seed: np.ndarray | None = None,
        tol_m: float = 1e-4,
    ) -> object: ...


@dataclass(eq=False)
class ObstacleAvoidance:
    """The obstacles the null-space objective keeps the upper arm away from.

    ``obstacles``: posed FCL objects (e.g. the ``"obstacle"`` bodies of
    :class:`lab.check.scene.Scene`). ``pushes`` counts the waypoints where the push acted, per
    path, after :func:`solve_paths` (the report's "what was used").
    """

    obstacles: list[fcl.CollisionObject]
    #: Bounding capsules of the obstacles, endpoints (O, 2, 3) m and radii (O,) m: only pairs
    #: whose capsules come within ``influence_m`` are measured with FCL.
    segments: np.ndarray
    radii: np.ndarray
    influence_m: float = AVOID_INFLUENCE_M
    pushes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @classmethod
    def from_scene(cls, scene: object) -> ObstacleAvoidance:
        objs = scene.fcl_objects()  # type: ignore[attr-defined]
        keep = np.array([k == "obstacle" for k in scene.kinds], dtype=bool)  # type: ignore[attr-defined]
        seg, rad = scene.segments()  # type: ignore[attr-defined]
        return cls(
            [o for o, k in zip(objs, keep, strict=True) if k],
            seg[keep] if len(keep) else np.zeros((0, 2, 3)),
            rad[keep] if len(keep) else np.zeros(0),
        )


class _Avoider:
    """FCL distances from the upper-arm bodies to the obstacles, and the null-space push."""

    def __init__(self, model: RobotCollisionModel, avoid: ObstacleAvoidance, K: int) -> None:
        self.model, self.avoid = model, avoid
        self.bodies = np.flatnonzero(np.isin(model.n_moving, AVOID_MOVING_JOINTS))
        self.robot = model.fcl_objects()
        self.request = fcl.DistanceRequest(enable_nearest_points=True)
        avoid.pushes = np.zeros(K, dtype=int)

    def push(self, q: np.ndarray) -> np.ndarray:
        """(K, 7) joint motion away from the obstacles (zero where nothing is near)."""
        out = np.zeros_like(q)
        if not self.avoid.obstacles or len(self.bodies) == 0:
            return out
        full = self.model.body_poses(q)
        poses = full[:, self.bodies]  # (K, b, 4, 4)
        infl = self.avoid.influence_m
        segs = self.model.segments(full)[:, self.bodies]  # (K, b, 2, 3)
        ob = self.avoid.segments
        lower = segment_distance(
            segs[:, :, None, 0], segs[:, :, None, 1], ob[None, None, :, 0], ob[None, None, :, 1]
        ) - (self.model.seg_radius[self.bodies][None, :, None] + self.avoid.radii[None, None])
        near = lower < infl  # (K, b, O)
        if not near.any():
            return out
        Z, origins = self.model.joint_axes(q)
        for k in np.flatnonzero(near.any(axis=(1, 2))):
            g = np.zeros(7)
            for j, b in enumerate(self.bodies):
                if not near[k, j].any():
                    continue
                T = poses[k, j]
                rob = self.robot[b]
                rob.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
                for i in np.flatnonzero(near[k, j]):
                    obs = self.avoid.obstacles[i]
                    res = fcl.DistanceResult()
                    d = fcl.distance(rob, obs, self.request, res)
                    if d >= infl:
                        continue
                    p_rob, p_obs = (np.asarray(x, dtype=float) for x in res.nearest_points)
                    sep = p_rob - p_obs
                    if d <= 1e-6 or np.linalg.norm(sep) < 1e-9:  # touching: push off the centre
                        sep = T[:3, 3] - np.asarray(obs.getTranslation(), dtype=float)
                    n = sep / max(float(np.linalg.norm(sep)), 1e-12)
                    m = int(self.model.n_moving[b])
                    cols = np.cross(Z[k, :m], p_rob - origins[k, :m])  # (m, 3) point Jacobian
                    g[:m] += AVOID_GAIN * (infl - max(d, 0.0)) * (cols @ n)
            big = float(np.abs(g).max())
            if big > 0.0:
                out[k] = g * min(1.0, AVOID_MAX_STEP_RAD / big)
                self.avoid.pushes[k] += 1
        return out


@dataclass(frozen=True)
class PathIK:
    """Joint paths and residuals of K candidate paths at W waypoints.

    Attributes
    ----------
    q : (K, W, 7) rad.
    position_residual_m : (K, W) TCP position error of ``q`` (numpy FK), m.
    orientation_residual_rad : (K, W) TCP orientation error, rad.
    fallbacks : (K,) waypoints whose answer came from the PyBullet IK fallback.
    """

    q: np.ndarray
    position_residual_m: np.ndarray
    orientation_residual_rad: np.ndarray
    fallbacks: np.ndarray


def orientation_log(R_err: np.ndarray) -> np.ndarray:
    """Rotation vector of rotation matrices: (..., 3, 3) -> (..., 3) rad (axis times angle)."""
    v = 0.5 * np.stack(
        [
            R_err[..., 2, 1] - R_err[..., 1, 2],
            R_err[..., 0, 2] - R_err[..., 2, 0],
            R_err[..., 1, 0] - R_err[..., 0, 1],
        ],
        axis=-1,
    )
    s = np.linalg.norm(v, axis=-1)
    c = 0.5 * (R_err[..., 0, 0] + R_err[..., 1, 1] + R_err[..., 2, 2] - 1.0)
    theta = np.arctan2(s, c)
    scale = np.where(s > 1e-12, theta / np.maximum(s, 1e-300), 1.0)
    out = v * scale[..., None]
    near_pi = (s <= 1e-6) & (c < 0)
    if np.any(near_pi):  # rare: a half-turn error; let scipy resolve the axis.
        out[near_pi] = Rotation.from_matrix(R_err[near_pi]).as_rotvec()
    return out


def _errors(
    model: RobotCollisionModel, q: np.ndarray, p: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    T, J = model.tcp_jacobian(q)
    e = np.empty((q.shape[0], 6))
    e[:, :3] = p - T[:, :3, 3]
    e[:, 3:] = orientation_log(R @ np.swapaxes(T[:, :3, :3], -1, -2))
    return e, J


def _step(J: np.ndarray, e: np.ndarray, null: np.ndarray | None = None) -> np.ndarray:
    """Damped least-squares step for task error e (n, 6); ``null`` (n, 7) is a joint-space
    motion projected into the Jacobian's null space (it does not move the TCP)."""
    Jt = np.swapaxes(J, -1, -2)
    A = J @ Jt + (DAMPING**2) * np.eye(6)
    dq = (Jt @ np.linalg.solve(A, e[..., None]))[..., 0]
    if null is not None:
        dq = dq + null - (Jt @ np.linalg.solve(A, (J @ null[..., None])))[..., 0]
    big = np.abs(dq).max(axis=-1, keepdims=True)
    return dq * np.minimum(1.0, MAX_STEP_RAD / np.maximum(big, 1e-300))


def _newton(
    model: RobotCollisionModel, q: np.ndarray, p: np.ndarray, R: np.ndarray, iterations: int
) -> np.ndarray:
    q = q.copy()
    for _ in range(iterations):
        e, J = _errors(model, q, p, R)
        if (
            np.abs(e[:, :3]).max(initial=0.0) < CONVERGED_M
            and np.abs(e[:, 3:]).max(initial=0.0) < CONVERGED_RAD
        ):
            break
        q += _step(J, e)
    return q


def solve_paths(
    model: RobotCollisionModel,
    positions: np.ndarray,
    rotations: np.ndarray,
    q0: np.ndarray,
    *,
    ik: IKLike | None = None,
    tol_m: float = 1e-4,
    tol_rad: float = 1e-3,
    max_fallbacks: int = 5,
    avoid: ObstacleAvoidance | None = None,
) -> PathIK:
    """IK along K TCP paths at once, warm-started waypoint to waypoint.

    Parameters
    ----------
    model : robot kinematics.
    positions : (K, W, 3) TCP positions, m, base frame.
    rotations : (K, W, 3, 3) TCP orientations ``R_base_tcp``.
    q0 : (K, 7) rad, the warm start of each path's first waypoint.
    ik : PyBullet IK service used as fallback where the local solver misses ``tol_m`` /
        ``tol_rad`` (at most ``max_fallbacks`` waypoints a path, each seeded with the previous
        waypoint's answer); ``None`` disables the fallback.
    avoid : obstacles the upper arm is pushed away from in the null space (module docstring);
        ``None``: only the joint-limit objective.
    """
    P = np.asarray(positions, dtype=float)
    Rt = np.asarray(rotations, dtype=float)
    K, W = P.shape[:2]
    Q = np.empty((K, W, 7))
    q = _newton(
        model, np.asarray(q0, dtype=float).reshape(K, 7), P[:, 0], Rt[:, 0], FIRST_ITERATIONS
    )
    Q[:, 0] = q
    mid = 0.5 * (model.lower + model.upper)
    half = 0.5 * (model.upper - model.lower)
    avoider = _Avoider(model, avoid, K) if avoid is not None else None
    for i in range(1, W):  # predictor: one Newton step from the previous waypoint's answer
        e, J = _errors(model, q, P[:, i], Rt[:, i])
        # Redundancy: inside LIMIT_BAND_RAD of a limit, move away from it in the null space
        # (gradient projection), so the seventh degree of freedom keeps the joints off limits.
        excess = np.maximum(np.abs(q - mid) - (half - LIMIT_BAND_RAD), 0.0)
        # The push moves with the path: where the TCP stands still (the DMP's settling tail)
        # it fades out, so the arm does not creep in the null space while the tool is at rest.
        moved = np.linalg.norm(P[:, i] - P[:, i - 1], axis=1) / NULL_PUSH_STEP_M
        fade = np.minimum(1.0, moved)[:, None]
        null = -LIMIT_GAIN * fade * np.sign(q - mid) * excess
        if avoider is not None:
            null = null + fade * avoider.push(q)
        q = q + _step(J, e, null)
        Q[:, i] = q
    flat = _newton(
        model, Q.reshape(K * W, 7), P.reshape(-1, 3), Rt.reshape(-1, 3, 3), POLISH_ITERATIONS
    )
    Q = flat.reshape(K, W, 7)
    e, _ = _errors(model, flat, P.reshape(-1, 3), Rt.reshape(-1, 3, 3))
    pos = np.linalg.norm(e[:, :3], axis=1).reshape(K, W)
    ori = np.linalg.norm(e[:, 3:], axis=1).reshape(K, W)
    fallbacks = np.zeros(K, dtype=int)
    if ik is not None:
        for k in range(K):
            for i in np.flatnonzero((pos[k] > tol_m) | (ori[k] > tol_rad)):
                if fallbacks[k] >= max_fallbacks:
                    break
                fallbacks[k] += 1
                seed = Q[k, i - 1] if i > 0 else Q[k, i]
                quat = Rotation.from_matrix(Rt[k, i]).as_quat()
                res = ik.solve(P[k, i], quat, seed=seed, tol_m=tol_m)
                qi = _newton(
                    model,
                    np.asarray(res.q, dtype=float)[None],
                    P[k, i][None],
                    Rt[k, i][None],
                    POLISH_ITERATIONS,
                )
                ei, _ = _errors(model, qi, P[k, i][None], Rt[k, i][None])
                pi, oi = float(np.linalg.norm(ei[0, :3])), float(np.linalg.norm(ei[0, 3:]))
                if pi + 0.1 * oi < pos[k, i] + 0.1 * ori[k, i]:
                    Q[k, i], pos[k, i], ori[k, i] = qi[0], pi, oi
    return PathIK(Q, pos, ori, fallbacks)
