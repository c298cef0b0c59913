"""Minimum clearance along a joint path, certified between waypoints (no thin obstacle skipped).

Why certification and not a fixed sub-step: between two samples ``a`` and ``b`` of a linear
joint motion, no point of a body moves further than ``M = sum_j |Δq_j| R[b, j]``
(:meth:`RobotCollisionModel.sweep_bound`). Distance is 1-Lipschitz in that motion, so inside the
interval it stays above ``(d_a + d_b - M) / 2``. Intervals whose bound could fall below the
margin (or below the smallest clearance found so far) are bisected until the bound clears them
or ``M`` is below the resolution ``tol_m``; everything else is certified without another query.
An obstacle thinner than the waypoint spacing therefore cannot hide between samples, and the
reported minimum is within ``tol_m / 2`` of the true one (for the linear joint interpolation the
executor also uses).

Distances: cheap bounding-capsule lower bounds in numpy for every pair and sample, then exact
FCL queries (``fcl.distance``, closed form for sphere-capsule, GJK otherwise) only where the
bound is close: near the margin or near the current minimum. Negative distance = penetration
depth (FCL signed distance).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np

from lab.check.collision_model import RobotCollisionModel
from lab.check.scene import Scene

__all__ = [
    "ClearanceResult",
    "PairMinimum",
    "fcl_distance",
    "segment_distance",
    "self_collision_pairs",
    "sweep_clearance",
]

#: Pairs whose lower bound is under margin + NEAR_M get exact distances at every sample.
NEAR_M = 0.02
#: Lower bounds queried exactly per round while making the minimum exact.
EXACT_BATCH = 32
#: Resolution of the certification (m): intervals moving less than this are not split.
TOL_M = 1e-3
#: Self-collision margin between non-adjacent links (m); the capsules already pad the links.
SELF_MARGIN_M = 0.0
_REQ = fcl.DistanceRequest()
#: Penetration depths come from FCL's own GJK/EPA, not libccd's: libccd's EPA throws a C++
#: ``std::logic_error`` ("the origin is outside of the polytope") on some overlapping pairs
#: (seen on two capsules of the arm), which the Python binding does not translate, so the
#: whole process aborted. FCL's solver answers the same pairs (within 0.03 mm of the exact
#: capsule depth on random overlaps, tested).
_REQ_SIGNED = fcl.DistanceRequest(
    enable_signed_distance=True, gjk_solver_type=fcl.GJKSolverType.GST_INDEP
)


def segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance between segments [p1, q1] and [p2, q2]: (..., 3) each -> (...) m.

    Closed form of Ericson, *Real-Time Collision Detection* 5.1.9, vectorised; degenerate
    segments (points) are allowed.
    """
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    f = np.einsum("...i,...i", d2, r)
    c = np.einsum("...i,...i", d1, r)
    b = np.einsum("...i,...i", d1, d2)
    eps = 1e-18
    denom = a * e - b * b
    s = np.where(
        denom > eps * np.maximum(a * e, eps), (b * f - c * e) / np.where(denom > 0, denom, 1), 0.0
    )
    s = np.clip(s, 0.0, 1.0)
    safe_e = np.where(e > eps, e, 1.0)
    safe_a = np.where(a > eps, a, 1.0)
    t = np.where(e > eps, (b * s + f) / safe_e, 0.0)
    # Clamp t to [0, 1] and recompute s for the clamped t.
    s = np.where(
        t < 0.0,
        np.clip(-c / safe_a, 0.0, 1.0),
        np.where(t > 1.0, np.clip((b - c) / safe_a, 0.0, 1.0), s),
    )
    t = np.clip(t, 0.0, 1.0)
    # Degenerate cases: second segment a point (t = 0), first a point (s = 0), both points.
    s = np.where(e <= eps, np.clip(-c / safe_a, 0.0, 1.0), s)
    s = np.where(a > eps, s, 0.0)
    t = np.where((a <= eps) & (e > eps), np.clip(f / safe_e, 0.0, 1.0), t)
    diff = p1 + s[..., None] * d1 - (p2 + t[..., None] * d2)
    return np.sqrt(np.einsum("...i,...i", diff, diff))


def _set_pose(obj: fcl.CollisionObject, T: np.ndarray) -> None:
    obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))


def fcl_distance(o1: fcl.CollisionObject, o2: fcl.CollisionObject) -> float:
    """Separation distance (m), or minus the penetration depth when the shapes overlap."""
    d = fcl.distance(o1, o2, _REQ)
    if d > 0.0:
        return float(d)
    return float(min(fcl.distance(o1, o2, _REQ_SIGNED), 0.0))


def self_collision_pairs(
    model: RobotCollisionModel, margin_m: float = SELF_MARGIN_M
) -> tuple[list[tuple[int, int]], list[tuple[str, str, str]]]:
    """Body pairs to check for self-collision, and the excluded pairs with the reason.

    Excluded: bodies that no joint moves apart (same rigid group, e.g. link_7, gripper body,
    fingers, held object), neighbours across one joint (their capsules overlap at the joint by
    design), and pairs already within ``margin_m`` at q = 0 (they always touch).
    """
    objs = model.fcl_objects()
    poses = model.body_poses(np.zeros((1, 7)))[0]
    for o, T in zip(objs, poses, strict=True):
        _set_pose(o, T)
    keep: list[tuple[int, int]] = []
    excluded: list[tuple[str, str, str]] = []
    names = model.body_names
    for i in range(len(objs)):
        for j in range(i + 1, len(objs)):
            gap = abs(int(model.n_moving[i]) - int(model.n_moving[j]))
            if gap == 0:
                excluded.append((names[i], names[j], "rigidly connected"))
            elif gap == 1:
                excluded.append((names[i], names[j], "adjacent"))
            elif fcl_distance(objs[i], objs[j]) <= margin_m:
                excluded.append((names[i], names[j], "touch at q = 0"))
            else:
                keep.append((i, j))
    return keep, excluded


@dataclass(frozen=True)
class PairMinimum:
    """Smallest distance of one pair along the path, where it occurs (sample index, time)."""

    a: str
    b: str
    distance_m: float
    s: float
    t_s: float


@dataclass(frozen=True)
class ClearanceResult:
    """Clearance figures of one joint path.

    ``pairs`` lists, per robot-body/scene-body pair whose minimum is below ``report_below_m``,
    that minimum; ``self_pairs`` the same for self-collision pairs below the self margin.
    """

    min_clearance_m: float | None
    min_body: str | None
    min_obstacle: str | None
    min_time_s: float | None
    pairs: tuple[PairMinimum, ...]
    self_pairs: tuple[PairMinimum, ...]
    samples: int
    queries: int


class _Evaluator:
    """Exact distances with one FCL object per robot and scene body (poses set per query)."""

    def __init__(self, model: RobotCollisionModel, scene: Scene) -> None:
        self.robot = model.fcl_objects()
        self.scene = scene.fcl_objects()
        self.queries = 0

    def obstacle(self, poses: np.ndarray, b: np.ndarray, o: np.ndarray) -> np.ndarray:
        out = np.empty(len(b))
        for k in range(len(b)):
            _set_pose(self.robot[b[k]], poses[k])
            out[k] = fcl_distance(self.robot[b[k]], self.scene[o[k]])
        self.queries += len(b)
        return out

    def self_pair(
        self, poses_a: np.ndarray, poses_b: np.ndarray, a: np.ndarray, b: np.ndarray
    ) -> np.ndarray:
        out = np.empty(len(a))
        for k in range(len(a)):
            _set_pose(self.robot[a[k]], poses_a[k])
            _set_pose(self.robot[b[k]], poses_b[k])
            out[k] = fcl_distance(self.robot[a[k]], self.robot[b[k]])
        self.queries += len(a)
        return out


def _obstacle_pairs(model: RobotCollisionModel, scene: Scene) -> np.ndarray:
    """(n, 2) robot-body/scene-body index pairs to check.

    Every robot body against every scene body, except bodies no joint moves against the static
    set-up (the base on its pedestal).
    """
    ob = [
        (b, o)
        for o, kind in enumerate(scene.kinds)
        for b in range(len(model.bodies))
        if not (kind == "static" and model.n_moving[b] == 0)
    ]
    return np.array(ob, dtype=int).reshape(-1, 2)


class _Sweep:
    """State of one clearance sweep: pairs, best exact obstacle distance, per-pair minima."""

    def __init__(
        self,
        model: RobotCollisionModel,
        scene: Scene,
        ob_arr: np.ndarray,
        sp: np.ndarray,
        margin_m: float,
        self_margin_m: float,
    ) -> None:
        self.model = model
        self.ev = _Evaluator(model, scene)
        self.rR = model.seg_radius
        self.segO, self.rO = scene.segments()
        self.pair_a = np.concatenate([ob_arr[:, 0], sp[:, 0]])
        self.pair_b = np.concatenate([ob_arr[:, 1], sp[:, 1]])
        self.n_ob, self.P = len(ob_arr), len(ob_arr) + len(sp)
        self.is_self = np.arange(self.P) >= self.n_ob
        self.margin_m = margin_m
        self.self_margin_m = self_margin_m
        self.near_self = self_margin_m + NEAR_M
        self.best = math.inf  # smallest exact obstacle distance so far
        self.pair_min = np.full(self.P, math.inf)
        self.pair_s = np.zeros(self.P)

    def _lower_bounds(
        self, seg: np.ndarray, row: np.ndarray, a: np.ndarray, b: np.ndarray, o: np.ndarray
    ) -> np.ndarray:
        """Bounding-capsule lower bounds; ``o`` marks obstacle items, the rest are self pairs."""
        rR, segO, rO = self.rR, self.segO, self.rO
        lb = np.empty(len(a))
        if np.any(o):
            sa, so = seg[row[o], a[o]], segO[b[o]]
            lb[o] = segment_distance(sa[:, 0], sa[:, 1], so[:, 0], so[:, 1]) - rR[a[o]] - rO[b[o]]
        m = ~o
        if np.any(m):
            sa, sb = seg[row[m], a[m]], seg[row[m], b[m]]
            lb[m] = segment_distance(sa[:, 0], sa[:, 1], sb[:, 0], sb[:, 1]) - rR[a[m]] - rR[b[m]]
        return lb

    def distances(
        self, qs: np.ndarray, row: np.ndarray, pidx: np.ndarray, s: np.ndarray, force: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """d̃ and exactness for (config row, pair) items; configs qs (n, 7) posed once."""
        poses = self.model.body_poses(qs)  # (n, B, 4, 4)
        seg = self.model.segments(poses)  # (n, B, 2, 3)
        a, b = self.pair_a[pidx], self.pair_b[pidx]
        o = ~self.is_self[pidx]
        m = ~o
        lb = self._lower_bounds(seg, row, a, b, o)
        best = self.best
        margin_m = self.margin_m
        th = margin_m + NEAR_M if not math.isfinite(best) else max(margin_m + NEAR_M, best)
        ex_o = o & (force | (lb < th))
        ex_s = m & (force | (lb < self.near_self))
        d = lb.copy()
        if np.any(ex_o):
            k = np.flatnonzero(ex_o)
            d[k] = self.ev.obstacle(poses[row[k], a[k]], a[k], b[k])
            self.best = min(best, float(d[k].min()))
        if np.any(ex_s):
            k = np.flatnonzero(ex_s)
            d[k] = self.ev.self_pair(poses[row[k], a[k]], poses[row[k], b[k]], a[k], b[k])
        exact = ex_o | ex_s
        for k in np.flatnonzero(exact):
            p = pidx[k]
            if d[k] < self.pair_min[p]:
                self.pair_min[p], self.pair_s[p] = d[k], s[k]
        return d, exact

    def sample_waypoints(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distances (W, P) and exactness at the waypoints, every pair, minimum made exact."""
        W, P, n_ob = len(q), self.P, self.n_ob
        row = np.repeat(np.arange(W), P)
        pidx = np.tile(np.arange(P), W)
        d_all, e_all = self.distances(q, row, pidx, row.astype(float))
        D, E = d_all.reshape(W, P), e_all.reshape(W, P)
        # Make the minimum exact: mere lower bounds below the best exact value get queried, the
        # smallest first, in small batches (usually one or two rounds).
        while n_ob:
            cand = ~E[:, :n_ob] & (D[:, :n_ob] < self.best)
            if not np.any(cand):
                break
            r, c = np.nonzero(cand)
            pick = np.argsort(D[r, c], kind="stable")[:EXACT_BATCH]
            r, c = r[pick], c[pick]
            rows_u, inv = np.unique(r, return_inverse=True)
            dd, _ = self.distances(q[rows_u], inv, c, r.astype(float), True)
            D[r, c], E[r, c] = dd, True
        return D, E

    def _obstacle_threshold(self, tol_m: float) -> float:
        """Lower bound an obstacle interval must clear to count as decided."""
        best = self.best
        if best < 0.0:  # in collision already: decided, depth reported from the samples
            return -math.inf
        if best < self.margin_m:  # too close: only the exact minimum is still open
            return best - tol_m
        # decide the margin and find the exact minimum
        return max(self.margin_m, best - tol_m)

    def bisect_intervals(self, q: np.ndarray, D: np.ndarray, tol_m: float) -> int:
        """Bisect waypoint intervals the bound cannot certify; returns the samples taken."""
        W, P = len(q), self.P
        is_self, pair_a, pair_b = self.is_self, self.pair_a, self.pair_b
        k0 = np.repeat(np.arange(W - 1), P)
        ip = np.tile(np.arange(P), W - 1)
        s0, s1 = k0.astype(float), k0 + 1.0
        q0, q1 = q[k0], q[k0 + 1]
        d0, d1 = D[k0, ip], D[k0 + 1, ip]
        Mw = self.model.sweep_bound(np.diff(q, axis=0))  # (W - 1, B): bound per interval
        Mp = Mw[k0, pair_a[ip]] + np.where(
            is_self[ip], Mw[k0, np.where(is_self[ip], pair_b[ip], 0)], 0
        )
        samples = W
        while len(ip):
            lo = 0.5 * (d0 + d1 - Mp)
            th_ob = self._obstacle_threshold(tol_m)
            th = np.where(is_self[ip], self.self_margin_m, th_ob)
            need = (lo < th) & (Mp > tol_m)
            if not np.any(need):
                break
            ip, s0, s1, q0, q1, d0, d1 = (x[need] for x in (ip, s0, s1, q0, q1, d0, d1))
            Mp = np.tile(0.5 * Mp[need], 2)  # linear motion: each half moves half as far
            sm = 0.5 * (s0 + s1)
            qm = 0.5 * (q0 + q1)
            uniq, inv = np.unique(sm, return_inverse=True)
            first = np.zeros(len(uniq), dtype=int)
            first[inv[::-1]] = np.arange(len(sm))[::-1]
            dm, _ = self.distances(qm[first], inv, ip, sm)
            samples += len(uniq)
            ip = np.concatenate([ip, ip])
            s0, s1 = np.concatenate([s0, sm]), np.concatenate([sm, s1])
            q0, q1 = np.concatenate([q0, qm]), np.concatenate([qm, q1])
            d0, d1 = np.concatenate([d0, dm]), np.concatenate([dm, d1])
        return samples

    def result(self, t: np.ndarray, scene: Scene, samples: int) -> ClearanceResult:
        """Per-pair minima sorted by distance, and the overall obstacle minimum."""
        W = len(t)
        n_ob, P = self.n_ob, self.P
        pair_a, pair_b, pair_min, pair_s = self.pair_a, self.pair_b, self.pair_min, self.pair_s
        grid = np.arange(W, dtype=float)
        names_r, names_s = self.model.body_names, scene.names

        def pm(p: int, other: str) -> PairMinimum:
            return PairMinimum(
                names_r[pair_a[p]],
                other,
                float(pair_min[p]),
                float(pair_s[p]),
                float(np.interp(pair_s[p], grid, t)),
            )

        ob_pairs = sorted(
            (pm(p, names_s[pair_b[p]]) for p in range(n_ob) if np.isfinite(pair_min[p])),
            key=lambda x: x.distance_m,
        )
        self_found = sorted(
            (
                pm(p, names_r[pair_b[p]])
                for p in range(n_ob, P)
                if pair_min[p] <= self.self_margin_m
            ),
            key=lambda x: x.distance_m,
        )
        queries = self.ev.queries
        if ob_pairs:
            m0 = ob_pairs[0]
            return ClearanceResult(
                m0.distance_m,
                m0.a,
                m0.b,
                m0.t_s,
                tuple(ob_pairs),
                tuple(self_found),
                samples,
                queries,
            )
        return ClearanceResult(None, None, None, None, (), tuple(self_found), samples, queries)


def sweep_clearance(
    model: RobotCollisionModel,
    scene: Scene,
    t: np.ndarray,
    q: np.ndarray,
    margin_m: float,
    *,
    self_pairs: Sequence[tuple[int, int]] = (),
    self_margin_m: float = SELF_MARGIN_M,
    tol_m: float = TOL_M,
) -> ClearanceResult:
    """Certified minimum clearance of a joint path against the scene, and self-collisions.

    Parameters
    ----------
    model, scene : robot bodies and static bodies (base frame).
    t : (W,) s, waypoint times; q : (W, 7) rad, joint waypoints (linear in between).
    margin_m : clearance the robot must keep from scene bodies; intervals that could come
        closer are refined until decided to ``tol_m``.
    self_pairs : body index pairs checked for self-collision (see :func:`self_collision_pairs`).
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    W = len(q)
    ob_arr = _obstacle_pairs(model, scene)
    sp = np.array(self_pairs, dtype=int).reshape(-1, 2)
    if len(ob_arr) + len(sp) == 0 or W == 0:
        return ClearanceResult(None, None, None, None, (), (), W, 0)
    sweep = _Sweep(model, scene, ob_arr, sp, margin_m, self_margin_m)
    D, _ = sweep.sample_waypoints(q)
    samples = sweep.bisect_intervals(q, D, tol_m)
    return sweep.result(t, scene, samples)
