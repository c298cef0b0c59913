"""Check every candidate approach path: IK, joint limits and speeds, clearance, self-collision.

Why a separate stage: the potential fields (paper Eq. 5) act on the TCP point only, while the
real robot sweeps a whole arm, a gripper and (after the grasp) the held object through the
scene. Each candidate (``none`` plus the five fields) is resampled to
``scenario.checks.waypoints`` waypoints in time, turned into a joint path by warm-started IK
(:mod:`lab.check.path_ik`), and then checked against the URDF's limits
(:mod:`lab.check.limits`) and the FCL scene (:mod:`lab.check.clearance`), with the result in
figures and plain-word reasons.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from lab.check.clearance import (
    SELF_MARGIN_M,
    TOL_M,
    ClearanceResult,
    self_collision_pairs,
    sweep_clearance,
)
from lab.check.collision_model import Body, Primitive, RobotCollisionModel
from lab.check.limits import (
    SPEED_FRACTION,
    JointLimits,
    LimitReport,
    check_limits,
    over_limit,
    speed_time_scale,
)
from lab.check.path_ik import ObstacleAvoidance, PathIK, solve_paths
from lab.check.scene import build_scene
from lab.learn.approach import VARIANTS
from lab.models.robot import robot_description

__all__ = ["CandidateCheck", "check_candidates", "resample_candidate"]

#: Share of time (vs arc length) in the progress measure that places the waypoints.
TIME_WEIGHT = 0.2
#: Orientation residual accepted as reached (rad); the position tolerance is the scenario's.
IK_ORIENTATION_TOL_RAD = 1e-3


@dataclass(frozen=True, eq=False)
class CandidateCheck:
    """The checks of one candidate approach path.

    Attributes
    ----------
    method : candidate name (``none``, ``point_static``, ...).
    t : (W,) s, resampled waypoint times; q : (W, 7) rad, the joint path.
    ik_max_residual_m : largest TCP position miss of ``q`` along the path (m).
    reachable : IK residuals within ``scenario.checks.ik_tolerance_m`` and 1 mrad everywhere.
    within_limits : joint positions inside the limits minus ``scenario.checks.joint_margin_deg``.
    within_speed_limits : joint speeds (from the timing ``t``) within the data sheet.
    retimed_by : factor by which ``t`` stretches the candidate's own (demonstration) timing so
        that no joint's peak speed exceeds ``SPEED_FRACTION`` of its data-sheet limit (1.0: not
        retimed); a uniform scaling of time, the joint path's shape is the checked one.
    reaches_goal : the candidate's planned, settled end error is within the scenario's
        ``expect.end_error_max_pct`` (a field that stops the DMP short of the pre-grasp makes
        the descent start from the wrong place).
    continuous : no IK jump between neighbouring waypoints.
    collision_free : clearance to every scene body >= ``scenario.checks.clearance_margin_m``.
    self_collision_free : no contact between non-adjacent links (or the held object).
    min_clearance_m : smallest distance robot/held object to scene (m; negative = penetration
        depth, a lower bound on it once in collision); ``None`` when the scene is empty.
    min_clearance_link, min_clearance_obstacle, min_clearance_time_s : where it happens.
    peak_speed_ratio : max ``|q̇| / q̇_max``; > 1 means too fast by that factor.
    feasible : passes every check; reasons : why not, in plain words (empty when feasible).
    error_m, max_error_m, end_error_pct : carried from the candidate (docs/method.md).
    start_branch : 0 for the preferred start posture, k for the k-th alternative branch tried
        because the path was infeasible from the preferred one.
    """

    method: str
    t: np.ndarray
    q: np.ndarray
    ik_max_residual_m: float
    within_limits: bool
    collision_free: bool
    self_collision_free: bool
    reachable: bool
    min_clearance_m: float | None
    min_clearance_link: str | None
    min_clearance_obstacle: str | None
    min_clearance_time_s: float | None
    peak_speed_ratio: float
    feasible: bool
    reasons: list[str]
    error_m: float
    max_error_m: float
    end_error_pct: float
    within_speed_limits: bool = True
    continuous: bool = True
    ik_max_orientation_residual_rad: float = 0.0
    ik_fallbacks: int = 0
    peak_accel_rad_s2: float = 0.0
    max_joint_step_deg: float = 0.0
    clearance_samples: int = 0
    distance_queries: int = 0
    start_branch: int = 0
    retimed_by: float = 1.0
    reaches_goal: bool = True
    #: What planned and solved this path: the candidate's gains, planning obstacles and detour
    #: variant (:class:`lab.learn.approach.Candidate` ``planner``), and how many waypoints the
    #: null-space obstacle push acted on.
    planner: dict[str, Any] = field(default_factory=dict)
    #: The candidate actually checked (a detour variant of the planned one when that was used).
    candidate: Any = None
    extra: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-able figures (no arrays) for the report (docs/architecture.md §Report contract)."""
        return {
            "method": self.method,
            "error_m": self.error_m,
            "max_error_m": self.max_error_m,
            "end_error_pct": self.end_error_pct,
            "min_clearance_m": self.min_clearance_m,
            "min_clearance_link": self.min_clearance_link,
            "min_clearance_obstacle": self.min_clearance_obstacle,
            "min_clearance_time_s": self.min_clearance_time_s,
            "within_limits": self.within_limits,
            "within_speed_limits": self.within_speed_limits,
            "peak_speed_ratio": self.peak_speed_ratio,
            "collision_free": self.collision_free,
            "self_collision_free": self.self_collision_free,
            "reachable": self.reachable,
            "continuous": self.continuous,
            "ik_max_residual_m": self.ik_max_residual_m,
            "feasible": self.feasible,
            "start_branch": self.start_branch,
            "retimed_by": self.retimed_by,
            "reaches_goal": self.reaches_goal,
            "planner": dict(self.planner),
            "reasons": list(self.reasons),
        }


def _orientations_for(
    orientations_xyzw: np.ndarray | Mapping[str, np.ndarray], method: str, n: int
) -> np.ndarray:
    if isinstance(orientations_xyzw, Mapping):
        if method not in orientations_xyzw:
            raise ValueError(
                f"orientations have no entry for {method!r} (got {sorted(orientations_xyzw)})"
            )
        o = orientations_xyzw[method]
    else:
        o = orientations_xyzw
    o = np.asarray(o, dtype=float)
    if o.ndim == 1:
        o = o[None]
    if o.ndim != 2 or o.shape[1] != 4 or len(o) == 0 or not np.all(np.isfinite(o)):
        raise ValueError(f"orientations for {method!r} must be (4,) or (n, 4) xyzw, got {o.shape}")
    norms = np.linalg.norm(o, axis=1)
    if np.any(norms < 1e-9):
        raise ValueError(f"orientations for {method!r} contain a zero quaternion")
    return o / norms[:, None]


def resample_candidate(
    t: np.ndarray, Y: np.ndarray, quat_xyzw: np.ndarray, waypoints: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Waypoints spread evenly in path progress: t (n,) s, Y (n, 3) m, quaternions (n, 4),
    (m, 4) or (1, 4) -> t_w (W,) s, P (W, 3) m, R (W, 3, 3).

    Why not uniform in time: a DMP rollout runs until it has settled (several times its
    duration) and a uniform grid would put most waypoints on the still tail. Progress blends
    arc length (weight ``1 - TIME_WEIGHT``) with time, so the moving part is resolved finely
    and the tail still gets a few waypoints. Positions are interpolated linearly, orientations
    by slerp (quaternions not matching ``t`` in length are spread uniformly over its span).
    """
    t = np.asarray(t, dtype=float)
    Y = np.asarray(Y, dtype=float)
    if t.ndim != 1 or Y.shape != (len(t), 3) or len(t) < 2:
        raise ValueError(f"candidate needs t (n,) and Y (n, 3), n >= 2; got {t.shape}, {Y.shape}")
    if not np.all(np.diff(t) > 0):
        raise ValueError("candidate times must increase strictly")
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Y, axis=0), axis=1))])
    tn = (t - t[0]) / (t[-1] - t[0])
    progress = TIME_WEIGHT * tn + (1.0 - TIME_WEIGHT) * (arc / arc[-1] if arc[-1] > 0 else tn)
    tw = np.interp(np.linspace(0.0, 1.0, waypoints), progress, t)
    tw[0], tw[-1] = t[0], t[-1]
    P = np.column_stack([np.interp(tw, t, Y[:, i]) for i in range(3)])
    if len(quat_xyzw) == 1:
        R = np.broadcast_to(Rotation.from_quat(quat_xyzw[0]).as_matrix(), (waypoints, 3, 3))
    else:
        tq = t if len(quat_xyzw) == len(t) else np.linspace(t[0], t[-1], len(quat_xyzw))
        R = Slerp(tq, Rotation.from_quat(quat_xyzw))(tw).as_matrix()
    return tw, P, np.ascontiguousarray(R)


def _held_body(item: Any) -> Body:
    if isinstance(item, Body):
        return item

    def get(key: str) -> Any:
        return item.get(key) if isinstance(item, Mapping) else getattr(item, key, None)

    T = next((get(k) for k in ("T_tcp_object", "T_tcp", "T_tcp_body") if get(k) is not None), None)
    if get("shape") is None or get("size") is None or T is None:
        raise ValueError("held_object needs shape, size and T_tcp_object (4x4, TCP frame)")
    size = get("size")
    size = (float(size),) if np.isscalar(size) else tuple(float(s) for s in size)
    return Body(
        name=str(get("name") or "held_object"),
        primitive=Primitive(str(get("shape")), size),
        T_parent_body=np.asarray(T, dtype=float),
    )


@functools.lru_cache(maxsize=8)
def _robot(finger_position_m: float | None) -> tuple[RobotCollisionModel, list[tuple[int, int]]]:
    model = RobotCollisionModel(finger_position_m=finger_position_m)
    return model, self_collision_pairs(model, SELF_MARGIN_M)[0]


def _clearance_reasons(cr: ClearanceResult, margin: float, kinds: Mapping[str, str]) -> list[str]:
    out: list[str] = []
    mm = margin * 1000.0
    by_obstacle: dict[str, list] = {}
    for p in cr.pairs:
        if p.distance_m < margin:
            by_obstacle.setdefault(p.b, []).append(p)
    for name, ps in by_obstacle.items():
        w = ps[0]
        what = f"obstacle '{name}'" if kinds.get(name) == "obstacle" else f"'{name}'"
        if w.distance_m < 0:
            text = (
                f"{w.a} penetrates {what} by ≥ {-w.distance_m * 1000:.1f} mm at t = {w.t_s:.2f} s"
            )
        else:
            text = (
                f"{w.a} {w.distance_m * 1000:.1f} mm from {what} (< {mm:g} mm margin) "
                f"at t = {w.t_s:.2f} s"
            )
        if len(ps) > 1:
            text += f" (also closer than {mm:g} mm: {', '.join(p.a for p in ps[1:])})"
        out.append(text)
    for p in cr.self_pairs[:3]:
        out.append(f"self-collision: {p.a} touches {p.b} at t = {p.t_s:.2f} s")
    return out


def check_candidates(
    scenario: Any,
    candidates: Mapping[str, Any],
    orientations_xyzw: np.ndarray | Mapping[str, np.ndarray],
    ik: Any,
    *,
    static_bodies: Iterable[Any] = (),
    held_object: Any = None,
    q_start: np.ndarray | None = None,
    finger_position_m: float | None = None,
    detours: bool = True,
) -> dict[str, CandidateCheck]:
    """Check each candidate TCP path of a scenario; never raises for an infeasible path.

    Parameters
    ----------
    scenario : :class:`lab.scenario.Scenario` (obstacles and ``checks`` margins).
    candidates : method -> candidate with ``t (n,) s`` and ``Y (n, 3) m`` (TCP, base frame)
        and ``error_m``, ``max_error_m``, ``end_error_pct`` (duck-typed
        :class:`lab.learn.approach.Candidate`).
    orientations_xyzw : TCP orientation along the paths, (4,) or (n, 4), or a dict per method.
    ik : :class:`lab.sim.ik.IKSolver` (seeds the first waypoint without ``q_start``, and is the
        fallback where the local solver misses).
    static_bodies : extra scene bodies, each with ``name, shape, size, T_base``.
    held_object : a body carried at the TCP (``name, shape, size, T_tcp_object``) or ``None``.
    q_start : (7,) rad, the preferred start posture (warm start); a path infeasible from it is
        retried from the other start branches (``CandidateCheck.start_branch``).
    finger_position_m : per-finger opening; ``None`` = fully open.
    detours : try the detour variants of infeasible field candidates (``False``: the
        candidates as planned only, e.g. to time the six of them).
    """
    checks = scenario.checks
    margin = float(checks.clearance_margin_m)
    base_model, pairs = _robot(finger_position_m)
    if held_object is not None:
        model = RobotCollisionModel(
            finger_position_m=finger_position_m, held_object=_held_body(held_object)
        )
        pairs = self_collision_pairs(model, SELF_MARGIN_M)[0]
    else:
        model = base_model
    scene = build_scene(scenario, static_bodies)
    kinds = dict(zip(scene.names, scene.kinds, strict=True))
    if not candidates:
        return {}
    ctx = _Context(scenario, model, scene, kinds, JointLimits.from_robot(), pairs, margin, ik)
    tool = set(TOOL_LINKS) | ({_held_body(held_object).name} if held_object is not None else set())
    out = _check_set(ctx, candidates, orientations_xyzw, q_start, tool)
    if detours:
        out = _check_detours(ctx, candidates, out, orientations_xyzw, q_start, tool)
    return out


def _check_detours(
    ctx: _Context,
    candidates: Mapping[str, Any],
    out: dict[str, CandidateCheck],
    orientations_xyzw: np.ndarray | Mapping[str, np.ndarray],
    q_start: np.ndarray | None,
    tool: set[str],
) -> dict[str, CandidateCheck]:
    """A field whose own candidate is infeasible gets its variants (the same field around the
    planning obstacles and a virtual copy beside each, so that it goes round one chosen side;
    then the field with its strength scaled; docs/method.md §Detour variants), side by side,
    each checked like a candidate; the first feasible one stands for the method. A variant
    whose mean error is not below the best feasible candidate's could never be selected and is
    not checked. A method with no feasible variant keeps its own check, with the variants'
    reasons added."""
    out = dict(out)
    pending = {
        m: list(VARIANTS)
        for m, c in candidates.items()
        if not out[m].feasible and getattr(c, "variants", None) is not None
    }
    notes: dict[str, list[str]] = {}
    while pending:
        best = min((c.error_m for c in out.values() if c.feasible), default=math.inf)
        batch: dict[str, Any] = {}
        asked: dict[str, str] = {}
        for m in list(pending):
            side = asked[m] = pending[m].pop(0)
            v = candidates[m].variants.rollout(side)
            if v is None:
                notes.setdefault(m, []).append(f"{side}: no room for the virtual copy")
            elif v.error_m >= best:
                notes.setdefault(m, []).append(
                    f"{side}: not checked, its mean error {v.error_m * 1000:.1f} mm is not "
                    f"below the feasible {best * 1000:.1f} mm"
                )
            else:
                batch[m] = v
            if not pending[m]:
                del pending[m]
        if not batch:
            continue
        for m, r in _check_set(ctx, batch, orientations_xyzw, q_start, tool).items():
            if r.feasible:
                out[m] = r
                pending.pop(m, None)
                notes.pop(m, None)
            else:
                why = r.reasons[0] if r.reasons else "failed a check"
                notes.setdefault(m, []).append(f"{asked[m]}: {why}")
    for m, parts in notes.items():
        if not out[m].feasible:
            reason = "detour variants infeasible too (" + "; ".join(parts) + ")"
            out[m] = dataclasses.replace(out[m], reasons=[*out[m].reasons, reason])
    return out


def _check_set(
    ctx: _Context,
    candidates: Mapping[str, Any],
    orientations_xyzw: np.ndarray | Mapping[str, np.ndarray],
    q_start: np.ndarray | None,
    tool: set[str],
) -> dict[str, CandidateCheck]:
    """Check a set of candidates from the preferred start posture, then retry the infeasible
    ones from the other start branches."""
    checks = ctx.scenario.checks
    W = int(checks.waypoints)
    ik = ctx.ik
    methods = list(candidates)
    tw, P, R = [], [], []
    for mth in methods:
        c = candidates[mth]
        quats = _orientations_for(orientations_xyzw, mth, len(np.asarray(c.t)))
        a, b, r = resample_candidate(np.asarray(c.t), np.asarray(c.Y), quats, W)
        tw.append(a)
        P.append(b)
        R.append(r)
    P_arr, R_arr = np.stack(P), np.stack(R)
    q0 = _start_configurations(ik, P_arr[:, 0], R_arr[:, 0], q_start, checks.ik_tolerance_m)
    out = _check_branch(ctx, methods, candidates, tw, P_arr, R_arr, q0, branch=0)
    # The start posture fixes the arm's branch for the whole warm-started path (elbow, A1
    # forwards or reaching backwards past 170°): a path that fails on one branch may pass on
    # another. Retry the infeasible candidates from the other distinct start postures and keep
    # a feasible answer; the executor starts from the path's first configuration.
    for b, q_alt in enumerate(_alternative_starts(ik, P_arr, R_arr, q0, checks.ik_tolerance_m), 1):
        retry = [k for k, m in enumerate(methods) if _branch_may_help(out[m], tool)]
        if not retry:
            break
        sub_methods = [methods[k] for k in retry]
        alt = _check_branch(
            ctx,
            sub_methods,
            candidates,
            [tw[k] for k in retry],
            P_arr[retry],
            R_arr[retry],
            np.tile(q_alt, (len(retry), 1)),
            branch=b,
        )
        for m in sub_methods:
            if alt[m].feasible:
                out[m] = alt[m]
    return out


#: Bodies whose pose the TCP path alone fixes (on every arm branch): the gripper's links.
TOOL_LINKS = robot_description().tool_links


def _branch_may_help(check: CandidateCheck, tool: set[str]) -> bool:
    """An infeasible path is worth retrying on another arm branch unless the tool itself
    collides or the path misses its goal: both are the TCP path's, the same on every branch."""
    if check.feasible or not check.reaches_goal:
        return False
    return check.collision_free or check.min_clearance_link not in tool


@dataclass(frozen=True)
class _Context:
    scenario: Any
    model: RobotCollisionModel
    scene: Any
    kinds: dict[str, str]
    limits: JointLimits
    pairs: list[tuple[int, int]]
    margin: float
    ik: Any


def _check_branch(
    ctx: _Context,
    methods: list[str],
    candidates: Mapping[str, Any],
    tw: list[np.ndarray],
    P_arr: np.ndarray,
    R_arr: np.ndarray,
    q0: np.ndarray,
    branch: int,
) -> dict[str, CandidateCheck]:
    """IK and every check of ``methods`` (rows of ``P_arr``) from the start postures ``q0``."""
    checks = ctx.scenario.checks
    avoid = ObstacleAvoidance.from_scene(ctx.scene)
    sol = solve_paths(
        ctx.model,
        P_arr,
        R_arr,
        q0,
        ik=ctx.ik,
        tol_m=checks.ik_tolerance_m,
        tol_rad=IK_ORIENTATION_TOL_RAD,
        avoid=avoid,
    )
    margin_rad = math.radians(checks.joint_margin_deg)
    out: dict[str, CandidateCheck] = {}
    for k, mth in enumerate(methods):
        c = candidates[mth]
        ck = _check_solved(ctx, mth, c, sol, k, tw[k], branch, margin_rad)
        planner = {**dict(getattr(c, "planner", None) or {})}
        if avoid.obstacles:
            planner["null_space_pushes"] = int(avoid.pushes[k])
        out[mth] = dataclasses.replace(ck, planner=planner, candidate=c)
    return out


def _reach_reason(
    checks: Any, pos_res: np.ndarray, ori_res: np.ndarray, t: np.ndarray
) -> tuple[bool, str | None]:
    """Whether IK met the TCP pose at every waypoint, and the reason naming the worst miss."""
    W = int(checks.waypoints)
    miss = (pos_res > checks.ik_tolerance_m) | (ori_res > IK_ORIENTATION_TOL_RAD)
    reachable = not bool(np.any(miss))
    if reachable:
        return True, None
    i = int(np.argmax(np.where(miss, pos_res + 0.1 * ori_res, -np.inf)))
    return False, (
        f"out of reach: IK misses the TCP pose by {pos_res[i] * 1000:.2f} mm / "
        f"{math.degrees(ori_res[i]):.2f}° at t = {t[i]:.2f} s (tolerance "
        f"{checks.ik_tolerance_m * 1000:g} mm, {math.degrees(IK_ORIENTATION_TOL_RAD):.2f}°;"
        f" {int(np.count_nonzero(miss))} of {W} waypoints)"
    )


def _goal_reason(ctx: _Context, c: Any) -> tuple[bool, str | None]:
    """Whether the planned path settles at the pre-grasp within the allowed end error."""
    end_max = float(ctx.scenario.expect.end_error_max_pct)
    if not over_limit(float(c.end_error_pct), end_max):
        return True, None
    return False, (
        f"does not reach its goal: the planned path settles "
        f"{float(c.end_error_pct):.2f} % of the approach length short of the pre-grasp "
        f"(> {end_max:g} % allowed, expect.end_error_max_pct)"
    )


def _sweep(ctx: _Context, t: np.ndarray, q: np.ndarray) -> ClearanceResult:
    """Certified clearance of one timed joint path against the scene and itself."""
    return sweep_clearance(
        ctx.model,
        ctx.scene,
        t,
        q,
        ctx.margin,
        self_pairs=ctx.pairs,
        self_margin_m=SELF_MARGIN_M,
        tol_m=TOL_M,
    )


def _check_solved(
    ctx: _Context,
    mth: str,
    c: Any,
    sol: PathIK,
    k: int,
    t: np.ndarray,
    branch: int,
    margin_rad: float,
) -> CandidateCheck:
    """Reach, limits, goal and clearance checks of one candidate's IK solution (row ``k``)."""
    checks = ctx.scenario.checks
    margin = ctx.margin
    q = sol.q[k]
    reasons: list[str] = []
    pos_res, ori_res = sol.position_residual_m[k], sol.orientation_residual_rad[k]
    reachable, why = _reach_reason(checks, pos_res, ori_res, t)
    if why is not None:
        reasons.append(why)
    t, lim, retimed_by = _timed_within_speeds(t, q, ctx.limits, margin_rad)
    reasons.extend(lim.reasons)
    reaches_goal, why = _goal_reason(ctx, c)
    if why is not None:
        reasons.append(why)
    cr = _sweep(ctx, t, q)
    collision_free = cr.min_clearance_m is None or cr.min_clearance_m >= margin
    self_free = not cr.self_pairs
    reasons.extend(_clearance_reasons(cr, margin, ctx.kinds))
    geometric = reachable and lim.within_limits and lim.continuous and collision_free and self_free
    feasible = geometric and reaches_goal and lim.within_speed_limits and lim.within_accel_limits
    return CandidateCheck(
        method=mth,
        t=t,
        q=q,
        ik_max_residual_m=float(pos_res.max()),
        within_limits=lim.within_limits,
        collision_free=collision_free,
        self_collision_free=self_free,
        reachable=reachable,
        min_clearance_m=cr.min_clearance_m,
        min_clearance_link=cr.min_body,
        min_clearance_obstacle=cr.min_obstacle,
        min_clearance_time_s=cr.min_time_s,
        peak_speed_ratio=lim.peak_speed_ratio,
        feasible=feasible,
        reasons=reasons,
        error_m=float(c.error_m),
        max_error_m=float(c.max_error_m),
        end_error_pct=float(c.end_error_pct),
        within_speed_limits=lim.within_speed_limits,
        continuous=lim.continuous,
        ik_max_orientation_residual_rad=float(ori_res.max()),
        ik_fallbacks=int(sol.fallbacks[k]),
        peak_accel_rad_s2=lim.peak_accel_rad_s2,
        max_joint_step_deg=math.degrees(lim.max_step_rad),
        clearance_samples=cr.samples,
        distance_queries=cr.queries,
        start_branch=branch,
        retimed_by=retimed_by,
        reaches_goal=reaches_goal,
    )


def _timed_within_speeds(
    t: np.ndarray, q: np.ndarray, limits: JointLimits, margin_rad: float
) -> tuple[np.ndarray, LimitReport, float]:
    """The limit checks of the path at its own timing, or (when a joint is faster than
    ``SPEED_FRACTION`` of its data-sheet speed) of the path slowed down uniformly in time until
    it fits, re-checked: ``(t, report, factor)``, ``factor`` >= 1 the stretch applied.

    A path with an IK jump is not retimed: no slowing makes a branch change followable, and
    the jump is its reason already.
    """
    lim = check_limits(t, q, limits, margin_rad)
    scale = speed_time_scale(lim.peak_speed_ratio, SPEED_FRACTION)
    if scale == 1.0 or not lim.continuous:
        return t, lim, 1.0
    t_slow = t[0] + (t - t[0]) * scale
    return t_slow, check_limits(t_slow, q, limits, margin_rad), scale


def _alternative_starts(
    ik: Any, P_arr: np.ndarray, R_arr: np.ndarray, q0: np.ndarray, tol_m: float
) -> list[np.ndarray]:
    """Other reached start postures of the first path's start pose, one per distinct branch
    (differing from ``q0`` and from each other by more than 0.5 rad in some joint)."""
    p, quat = P_arr[0, 0], Rotation.from_matrix(R_arr[0, 0]).as_quat()
    seen = [np.asarray(q, dtype=float) for q in q0[:1]]
    out: list[np.ndarray] = []
    for seed in getattr(ik, "SEEDS", ()):
        res = ik.solve(p, quat, seed=np.asarray(seed, dtype=float), tol_m=tol_m)
        q = np.asarray(res.q, dtype=float)
        if res.ok(tol_m) and all(np.max(np.abs(q - s)) > 0.5 for s in seen):
            seen.append(q)
            out.append(q)
    return out


def _start_configurations(
    ik: Any, P0: np.ndarray, R0: np.ndarray, q_start: np.ndarray | None, tol_m: float
) -> np.ndarray:
    """Warm starts (K, 7) of the first waypoints: ``q_start``, else one PyBullet IK solve per
    distinct start pose (the candidates of one plan share their start)."""
    K = len(P0)
    if q_start is not None:
        q = np.asarray(q_start, dtype=float)
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise ValueError(f"q_start must be (7,) finite joint angles in rad, got {q.shape}")
        return np.tile(q, (K, 1))
    out = np.empty((K, 7))
    cache: dict[bytes, np.ndarray] = {}
    for k in range(K):
        key = np.round(np.concatenate([P0[k], R0[k].ravel()]), 9).tobytes()
        if key not in cache:
            cache[key] = _best_start(ik, P0[k], Rotation.from_matrix(R0[k]).as_quat(), tol_m)
        out[k] = cache[key]
    return out


def _posture_score(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Distance (rad) to the nearest joint limit or to the iiwa's singular A2/A4/A6 = 0."""
    return float(min(np.min(q - lower), np.min(upper - q), *np.abs(q[[1, 3, 5]])))


def _best_start(ik: Any, p: np.ndarray, quat: np.ndarray, tol_m: float) -> np.ndarray:
    """Among IK answers from the solver's seed list, the best-conditioned reached posture.

    Why: the start posture fixes the arm's branch for the whole warm-started path, and one
    close to A2 = 0 (A1 and A3 aligned) makes the path swing A1/A3 at the singularity.
    """
    lower, upper = ik.robot.lower, ik.robot.upper
    best, best_score = None, -math.inf
    for seed in getattr(ik, "SEEDS", ()):
        res = ik.solve(p, quat, seed=np.asarray(seed, dtype=float), tol_m=tol_m)
        if not res.ok(tol_m):
            continue
        score = _posture_score(np.asarray(res.q), lower, upper)
        if score > best_score:
            best, best_score = np.asarray(res.q, dtype=float), score
    if best is None:
        best = np.asarray(ik.solve(p, quat, tol_m=tol_m).q, dtype=float)
    return best
