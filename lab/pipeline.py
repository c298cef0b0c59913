"""Wires the stages of one run (DESIGN.md section 2) and times each; the only place they meet.

scenario -> demonstrate (or load ``--demos``) -> learn (DMP + candidates, twist GMR + transfer)
-> world -> check + select (IK, limits, FCL against the world's shapes) -> execute -> verdict
-> report (+ recording).

Why it is written this way:

- One ``numpy.random.Generator`` per run, ``default_rng(scenario.seed)``; the children for the
  stages are spawned up front in a fixed order (demonstrate, learn, check, execute; the last two
  draw nothing today and are reserved), so loading demonstrations from files or skipping a
  stage never shifts another stage's random stream.
- The pipeline owns the PyBullet client of the run (connect/disconnect only; everything else
  that touches pybullet lives in ``lab/sim/`` and ``lab/execute.py``).
- A stage that cannot run (no feasible candidate to execute, an earlier stage that did not
  run) is skipped and the report says so under ``stages``; its figures stay ``null``. Nothing is
  faked: a run that could not be judged is not a pass (``passed`` false, the reason under
  ``failures``).
- The recorder is an observer: it gets a copy of what the stages produced, after the fact.
"""

from __future__ import annotations

import contextlib
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from lab import report as rep
from lab.check import check_candidates, select
from lab.demo.demonstrator import demonstrate
from lab.execute import ExecutionPlan, execute
from lab.learn import (
    DMP,
    QuaternionDMP,
    Superquadric,
    learn_twist,
    plan_candidates,
    poses_to_matrices,
    remove_spikes,
    transfer_rigid,
)
from lab.scenario import Scenario
from lab.sim.world import build_world
from lab.verdict import judge

#: ``on_stage(scenario_name, stage, event)`` with event "start" | "done" | "skip" | "fail".
StageCallback = Callable[[str, str, str], None]

#: Order in which the run's child generators are spawned (fixed; see the module docstring).
RNG_ORDER = ("demonstrate", "learn", "check", "execute")


class StageMissing(Exception):
    """A stage cannot run (its input is missing): reported as "did not run" with the reason."""


def demo_rng(scenario: Scenario) -> np.random.Generator:
    """The demonstrator's child generator of a run (``lab demos`` then ``--demos`` reproduces
    the scripted run's demonstrations exactly)."""
    return np.random.default_rng(scenario.seed).spawn(len(RNG_ORDER))[0]


@dataclass
class RunOutcome:
    """What one scenario run produced (the report dict is exactly what was written)."""

    scenario: str
    report: dict[str, Any]
    json_path: Path | None
    rrd_path: Path | None

    @property
    def passed(self) -> bool:
        return bool(self.report["passed"])


@dataclass
class _State:
    """Everything the stages produced so far (the recorder reads it at the end)."""

    scenario: Scenario
    rngs: dict[str, np.random.Generator]
    report: dict[str, Any]
    timings: dict[str, float] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    q_start: np.ndarray | None = None
    demos: Any = None
    learned: Any = None
    checks: Any = None
    selection: Any = None
    world_geometry: list[Any] = field(default_factory=list)
    object_links: list[Any] = field(default_factory=list)
    execution: Any = None
    verdict: Any = None


class _Stages:
    """Runs named stages with timing, progress events and "did not run" bookkeeping."""

    def __init__(self, st: _State, on_stage: StageCallback | None) -> None:
        self.st = st
        self.on_stage = on_stage

    def _emit(self, stage: str, event: str) -> None:
        if self.on_stage is not None:
            self.on_stage(self.st.scenario.name, stage, event)

    @contextlib.contextmanager
    def run(self, stage: str, timing: str | None = None) -> Iterator[dict[str, Any]]:
        """Run a stage; a :class:`StageMissing` inside marks it "did not run" and is swallowed."""
        info: dict[str, Any] = {"ran": False}
        self._emit(stage, "start")
        t0 = time.perf_counter()
        try:
            yield info
            info["ran"] = True
            info.pop("reason", None)
            self._emit(stage, "done")
        except StageMissing as exc:
            info["reason"] = str(exc)
            self._emit(stage, "skip")
        except BaseException:
            self._emit(stage, "fail")
            raise
        finally:
            key = timing or stage
            self.st.timings[key] = self.st.timings.get(key, 0.0) + time.perf_counter() - t0
            self.st.report["stages"][stage] = info


# -- stages -------------------------------------------------------------------------------------


def _reachability(st: _State, ik: Any) -> None:
    """IK of the start, pre-grasp and grasp poses (figures the later stages build on)."""
    sc = st.scenario
    tol = sc.checks.ik_tolerance_m
    out: dict[str, Any] = {}
    seed = None
    for name, T in (
        ("start", sc.T_base_start()),
        ("pregrasp", sc.T_base_pregrasp()),
        ("grasp", sc.T_base_grasp()),
    ):
        res = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat(), seed=seed, tol_m=tol)
        seed = res.q
        ok = res.ok(tol)
        out[name] = {
            "reachable": ok,
            "position_error_m": res.position_error_m,
            "orientation_error_rad": res.orientation_error_rad,
            "within_limits": res.within_limits,
            "q_rad": res.q,
        }
        if name == "start":
            st.q_start = res.q
        if not ok:
            st.failures.append(
                f"IK: {name} pose not reachable (residual {res.position_error_m * 1e3:.3f} mm, "
                f"{np.degrees(res.orientation_error_rad):.3f} deg, "
                f"within limits {res.within_limits})"
            )
    st.report["reachability"] = out


def _demonstrate(st: _State, demos: Any, demos_source: str | None) -> None:
    if demos is None:
        demos = demonstrate(st.scenario, st.rngs["demonstrate"])
        demos_source = "scripted demonstrator"
    st.demos = demos
    d = st.report["demonstrations"]
    d["source"] = demos_source
    d["approach"] = {"count": len(demos.approach), "lengths": [len(x.t) for x in demos.approach]}
    d["twist"].update(count=len(demos.twist), lengths=[len(x.t) for x in demos.twist])


@dataclass
class Learned:
    """What the learner produced for this scenario (plain arrays plus the fitted primitives).

    candidates : method -> ``lab.learn.Candidate`` (base frame, generalised to the real
    pre-grasp). orientation_t / orientation_xyzw : the orientation DMP's rollout, (n,) s and
    (n, 4), from the start orientation to the pre-grasp one (shared by every candidate: the
    fields act on position only). twist : ``lab.learn.TwistSkill`` in the taught frame.
    T_twist : (L, 4, 4) the GMR twist transferred to the real grasp pose (paper Eq. 12).
    """

    dmp: Any
    qdmp: Any
    candidates: dict[str, Any]
    orientation_t: np.ndarray
    orientation_xyzw: np.ndarray
    twist: Any
    T_twist: np.ndarray
    twist_channel: int
    approach_outliers: int


def _clean_pose6(X: np.ndarray) -> tuple[np.ndarray, int]:
    """Remove sensor glitches from a (n, 6) pose sequence (they would wreck a DMP fit)."""
    res = remove_spikes(X)
    return res.X, int(res.n_replaced)


def _approach_demo(demos: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One approach demonstration to fit: t (n,), positions (n, 3), quats (n, 4), outliers.

    Several demonstrations are averaged on a common normalised time grid (their mean duration,
    the median length), after spike removal each.
    """
    cleaned, outliers = [], 0
    for d in demos:
        X, n = _clean_pose6(d.pose6())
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


def superquadrics(scenario: Scenario, grow_m: float = 0.0) -> list[Any]:
    """The scenario's obstacles as ``lab.learn.Superquadric`` (rotated, base frame).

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


@dataclass(frozen=True)
class SkillFit:
    """The world-independent part of learning: fitted on the demonstrations alone.

    Obstacles, frictions and the grip force do not enter here, so one fit serves every run of
    the same scenario and seed that differs only in those (campaigns share it).
    """

    dmp: Any
    qdmp: Any
    twist: Any
    approach_outliers: int


def _fit_skill(sc: Scenario, demos: Any, rng: np.random.Generator) -> SkillFit:
    """DMP + quaternion DMP on the approach; spikes -> DTW -> GMM(BIC) -> GMR on the twist."""
    cfg = sc.learner
    t, Y, Q, outliers = _approach_demo(demos.approach)
    dmp = DMP(n_basis=cfg.dmp.n_basis, K=cfg.dmp.K, alpha_x=cfg.dmp.alpha_x, form=cfg.dmp.form)
    dmp.fit(t, Y)
    qdmp = QuaternionDMP(n_basis=cfg.dmp.n_basis, K=cfg.dmp.K, alpha_x=cfg.dmp.alpha_x)
    qdmp.fit(t, Q)
    demos6 = [d.pose6() for d in demos.twist]
    skill = learn_twist(
        demos6,
        dt=sc.demonstrator.sample_period_s,
        length=cfg.twist.length,
        k_max=cfg.twist.k_max,
        rng=rng,
        dtw_window=cfg.twist.dtw_window,
    )
    return SkillFit(dmp=dmp, qdmp=qdmp, twist=skill, approach_outliers=outliers)


def _learn(st: _State, fit: SkillFit | None = None) -> None:
    if st.demos is None:
        raise StageMissing("no demonstrations (the demonstrate stage did not run)")
    sc = st.scenario
    cfg = sc.learner
    if fit is None:
        fit = _fit_skill(sc, st.demos, st.rngs["learn"])
    dmp, qdmp, skill, outliers = fit.dmp, fit.qdmp, fit.twist, fit.approach_outliers
    # Approach: the fitted DMPs generalised to the real goal, around this world's obstacles.
    T_start, T_pre = sc.T_base_start(), sc.T_base_pregrasp()
    grow = cfg.obstacle_inflation_m
    obstacles = superquadrics(sc, grow_m=grow)
    st.report["approach"]["planning_obstacles"] = [
        {
            "name": o.name,
            "center_m": sq.center,
            "semi_axes_m": sq.semi_axes,
            "exponents": sq.exponents,
            "grown_by_m": grow,
        }
        for o, sq in zip(sc.obstacles, obstacles, strict=True)
    ]
    candidates = plan_candidates(
        dmp,
        T_start[:3, 3],
        T_pre[:3, 3],
        obstacles,
        cfg.potentials.as_dicts(),
        cfg.dmp.dt,
    )
    t_end = float(next(iter(candidates.values())).t[-1])
    qt, QQ = qdmp.rollout(
        q0=Rotation.from_matrix(T_start[:3, :3]).as_quat(),
        goal=Rotation.from_matrix(T_pre[:3, :3]).as_quat(),
        tau=dmp.tau_,
        dt=cfg.dmp.dt,
        t_end=t_end,
    )
    # Twist: the GMR mean transferred rigidly to the real grasp.
    T_taught = poses_to_matrices(
        skill.mean[:, :3], Rotation.from_euler("xyz", skill.mean[:, 3:6]).as_quat()
    )
    T_twist = transfer_rigid(sc.T_base_grasp(), T_taught[0], T_taught)
    turn = np.abs(skill.mean[-1, 3:6] - skill.mean[0, 3:6])
    st.learned = Learned(
        dmp=dmp,
        qdmp=qdmp,
        candidates=dict(candidates),
        orientation_t=np.asarray(qt),
        orientation_xyzw=np.asarray(QQ),
        twist=skill,
        T_twist=T_twist,
        twist_channel=3 + int(np.argmax(turn)),
        approach_outliers=outliers,
    )
    _report_learned(st)


CHANNELS = ("x", "y", "z", "alpha", "beta", "gamma")


def _report_learned(st: _State) -> None:
    L: Learned = st.learned
    r = st.report
    r["demonstrations"]["approach"]["outliers_removed"] = L.approach_outliers
    r["demonstrations"]["twist"]["outliers_removed"] = L.twist.outliers_removed
    r["approach"]["candidates"] = [
        {
            "method": c.method,
            "error_m": c.error_m,
            "max_error_m": c.max_error_m,
            "end_error_pct": c.end_error_pct,
            "min_clearance_m": None,
            "within_limits": None,
            "collision_free": None,
            "feasible": None,
            "selected": False,
            "reasons": [],
            "planned_min_C": c.min_C,
            "planned_collides": c.collided,
            "duration_s": float(c.t[-1]),
        }
        for c in L.candidates.values()
    ]
    ch = L.twist_channel
    tw = r["twist"]
    tw["gmm_components"] = L.twist.n_components
    tw["bic"] = {str(k): v for k, v in sorted(L.twist.bic.items())}
    tw["smoothness_channel"] = CHANNELS[ch]
    for measure in ("peak_to_peak", "variance"):
        src = L.twist.stats[measure]
        tw[measure] = {k: float(np.asarray(src[k])[ch]) for k in ("raw", "mean", "gmr")}
        tw[f"{measure}_by_channel"] = {
            k: dict(zip(CHANNELS, np.asarray(src[k], dtype=float).tolist(), strict=True))
            for k in ("raw", "mean", "gmr")
        }
    tw["learned_turn_deg"] = float(np.degrees(L.twist.mean[-1, ch] - L.twist.mean[0, ch]))
    tw["gmr_length"] = len(L.twist.t)


@contextlib.contextmanager
def _physics(gui: bool) -> Iterator[int]:
    """A PyBullet client owned by this run (DIRECT, or the GUI for a user at a desktop)."""
    import pybullet as pb  # the world needs a client the pipeline owns; closed on the way out

    client = pb.connect(pb.GUI if gui else pb.DIRECT)
    try:
        yield client
    finally:
        if pb.isConnected(client):
            pb.disconnect(client)


def _build_world(st: _State, client: int) -> Any:
    world = build_world(st.scenario, client)
    st.world_geometry = list(world.geometry)
    return world


def _check(st: _State, ik: Any) -> None:
    if st.learned is None:
        raise StageMissing("no candidates (the learn stage did not run)")
    L: Learned = st.learned
    checks = check_candidates(
        st.scenario,
        L.candidates,
        L.orientation_xyzw,
        ik,
        static_bodies=st.world_geometry,  # the checker skips the world's obstacle copies
        q_start=st.q_start,
    )
    sel = select(checks)
    st.checks, st.selection = checks, sel
    a = st.report["approach"]
    for c in a["candidates"]:
        ck = checks[c["method"]]
        c.update(ck.summary())
        c["selected"] = c["method"] == sel.method
    a["selected"] = sel.method
    a["tie"] = list(sel.ties) or None
    a["selection_reasons"] = list(sel.reasons)
    if sel.method is None:
        st.failures.append("no feasible approach candidate: " + "; ".join(sel.reasons[1:]))
    else:
        a["planned_end_error_pct"] = checks[sel.method].end_error_pct


def _execute(st: _State, world: Any, ik: Any) -> None:
    if st.selection is None:
        raise StageMissing("no checked plan (the check stage did not run)")
    if st.selection.method is None:
        raise StageMissing("not executed: no feasible approach candidate")
    ck = st.checks[st.selection.method]
    L: Learned = st.learned
    plan = ExecutionPlan(
        approach_t=np.asarray(ck.t),
        approach_q=np.asarray(ck.q),
        twist_t=np.asarray(L.twist.t),
        twist_T=L.T_twist,
        approach_goal=st.scenario.T_base_pregrasp()[:3, 3],
    )
    st.execution = execute(st.scenario, world, plan, ik=ik)
    f, tr = st.execution.figures, st.execution.trace
    a, tw = st.report["approach"], st.report["twist"]
    a["executed_end_error_pct"] = f.executed_end_error_pct
    a["executed_min_clearance_m"] = f.executed_min_clearance_m
    tw.update(
        turned_angle_deg=f.turned_angle_deg,
        slip_deg=f.slip_deg,
        axial_advance_mm=f.axial_advance_mm,
        expected_advance_mm=f.expected_advance_mm,
        regrasps=f.regrasps,
        peak_joint_torque_nm=list(f.peak_joint_torque_nm),
    )
    ex = f.as_dict()
    ex["trace_samples"] = len(tr.sim_time)
    ex["sim_time_s"] = float(tr.sim_time[-1]) if len(tr.sim_time) else 0.0
    ex["steps"] = dict(st.execution.steps)
    ex["solver_iterations"] = dict(st.execution.solver_iterations)
    st.report["execution"] = ex
    st.timings["execute_phases"] = dict(st.execution.wall_s)


def _verdict(st: _State) -> None:
    if st.selection is not None and st.selection.method is None:
        return  # judged already: an infeasible plan is a failed verdict (DESIGN.md section 3)
    if st.execution is None:
        raise StageMissing("lab.verdict: nothing was executed to judge")
    v = judge(st.scenario, st.execution.figures)
    st.failures.extend(v.failures)
    st.verdict = v


# -- report and recording -----------------------------------------------------------------------


def _finish_report(st: _State) -> None:
    r = st.report
    stages = r["stages"]
    if not stages["verdict"]["ran"]:
        missing = [k for k in rep.STAGES if k != "record" and not stages[k]["ran"]]
        st.failures.append(
            "not judged: stage(s) " + ", ".join(missing) + " did not run, so no verdict"
        )
    r["failures"] = list(st.failures)
    r["passed"] = bool(stages["verdict"]["ran"] and not st.failures)


def _part(g: Any, color: tuple[int, int, int]) -> Any:
    """One world collision shape (``lab.sim.objects.BodyGeometry``) as a recorder primitive."""
    from lab import record as rec

    size = np.asarray(g.size, dtype=float)
    if g.shape == "box":
        return rec.Part("box", size / 2, color=color)
    if g.shape == "ellipsoid":
        return rec.Part("ellipsoid", size, color=color)
    if g.shape == "cylinder":
        return rec.Part("cylinder", np.array([size[0], size[0], size[1] / 2]), color=color)
    if g.shape == "convex" and g.vertices is not None and g.faces is not None:
        return rec.Part("mesh", size / 2, color=color, vertices=g.vertices, faces=g.faces)
    return None


def _geometry_parts(st: _State) -> Any:
    """World shapes as recorder bodies; the object's links move with the traced joints.

    A moving link's pose at trace time t: ``T_obj · Tz(advance) · Rz(angle) · T_obj⁻¹ · T_build``
    (the advance and turn joints act along and about the object's z; the trace measures both
    from the start of the execution, when the world was as built).
    """
    from lab import record as rec

    colors = {"fixture": (110, 110, 120), "pedestal": (140, 140, 150), "floor": (200, 200, 200)}
    T_obj = st.scenario.T_base_object()
    T_inv = np.linalg.inv(T_obj)
    tr = st.execution.trace if st.execution is not None else None
    bodies = []
    for i, g in enumerate(st.world_geometry):
        if g.name.startswith("obstacle"):
            color = (220, 60, 60)
        elif g.moving:
            color = (230, 190, 60)
        else:
            color = colors.get(g.name, (160, 160, 160))
        part = _part(g, color)
        if part is None:
            continue
        name = "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in g.name)
        T0 = np.asarray(g.T_base, dtype=float)
        t = Ts = None
        if g.moving and tr is not None and len(tr.sim_time):
            k = len(tr.sim_time)
            M = np.tile(np.eye(4), (k, 1, 1))
            ang = np.asarray(tr.object_angle, dtype=float)
            M[:, :3, :3] = Rotation.from_rotvec(np.outer(ang, [0.0, 0.0, 1.0])).as_matrix()
            M[:, 2, 3] = np.asarray(tr.object_advance)
            Ts = T_obj @ M @ (T_inv @ T0)
            t = np.asarray(tr.sim_time, dtype=float)
        bodies.append(rec.Body(f"{name}_{i}", (part,), T0, t=t, T_base_body_t=Ts))
    return tuple(bodies)


def _series(st: _State) -> tuple[Any, ...]:
    """Time series of the execution trace on ``sim_time``."""
    from lab import record as rec

    if st.execution is None:
        return ()
    tr, f, sc = st.execution.trace, st.execution.figures, st.scenario
    t = np.asarray(tr.sim_time, dtype=float)
    if not len(t):
        return ()
    k = len(t)
    out = []
    clear = np.asarray(tr.clearance, dtype=float)
    out.append(
        rec.Series(
            "clearance",
            t,
            np.column_stack([np.where(np.isfinite(clear), clear, np.nan), np.full(k, _margin(sc))]),
            ("clearance_m", "margin_m"),
        )
    )
    lower, upper = np.radians(f.joint_lower_deg), np.radians(f.joint_upper_deg)
    q = np.asarray(tr.q, dtype=float)
    tau = np.asarray(tr.joint_torque, dtype=float)
    tmax = np.asarray(f.max_joint_torque_nm, dtype=float)
    for j in range(q.shape[1]):
        out.append(
            rec.Series(
                f"joints/A{j + 1}",
                t,
                np.degrees(np.column_stack([q[:, j], np.full(k, lower[j]), np.full(k, upper[j])])),
                (f"A{j + 1}_deg", "lower_deg", "upper_deg"),
            )
        )
        out.append(
            rec.Series(
                f"torques/A{j + 1}",
                t,
                np.column_stack([tau[:, j], np.full(k, -tmax[j]), np.full(k, tmax[j])]),
                (f"A{j + 1}_nm", "min_nm", "max_nm"),
            )
        )
    angle = sc.turn_sign * np.degrees(np.asarray(tr.object_angle, dtype=float))
    out.append(
        rec.Series(
            "twist/angle_deg",
            t,
            np.column_stack([angle, np.full(k, sc.task.turn_deg)]),
            ("turned_deg", "target_deg"),
        )
    )
    adv = np.asarray(tr.object_advance, dtype=float) * 1000.0
    out.append(
        rec.Series(
            "twist/advance_mm",
            t,
            np.column_stack([adv, np.full(k, sc.expected_advance_m * 1000.0)]),
            ("advance_mm", "expected_mm"),
        )
    )
    out.append(
        rec.Series("twist/slip_deg", t, np.degrees(np.asarray(tr.slip, dtype=float)), ("slip_deg",))
    )
    out.append(
        rec.Series(
            "grip/force_n",
            t,
            np.column_stack([np.asarray(tr.grip_force, float), np.full(k, sc.grasp.force_n)]),
            ("pad_force_n", "commanded_n"),
        )
    )
    out.append(rec.Series("grip/phase", t, np.asarray(tr.phase, dtype=float), ("phase_index",)))
    return tuple(out)


def _margin(sc: Scenario) -> float:
    m = sc.expect.min_clearance_m
    return sc.checks.clearance_margin_m if m is None else m


def _twist_profile(st: _State) -> Any:
    """Turned angle (deg, in the task's sense) against progress (%) for the 2-D twist plot."""
    from lab import record as rec

    L: Learned = st.learned
    ch, sign = L.twist_channel, st.scenario.turn_sign

    def curve(X: np.ndarray) -> np.ndarray:
        a = np.asarray(X, dtype=float)[:, ch]
        return np.column_stack([np.linspace(0.0, 100.0, len(a)), sign * np.degrees(a - a[0])])

    raw = []
    for d in st.demos.twist:
        X = d.pose6()
        X[:, 3:6] -= 2 * np.pi * np.round((X[0, 3:6] - L.twist.mean[0, 3:6]) / (2 * np.pi))
        raw.append(curve(X))
    aligned = [curve(a) for a in L.twist.aligned]
    mean = curve(np.mean(L.twist.aligned, axis=0))
    return rec.Profile(
        raw=tuple(raw),
        aligned=tuple(aligned),
        mean=mean,
        gmr=curve(L.twist.mean),
        gmr_sigma_deg=np.degrees(np.sqrt(np.clip(L.twist.cov[:, ch, ch], 0.0, None))),
    )


def _recording_data(st: _State) -> Any:
    """Copy what the stages produced into the recorder's plain-array form."""
    from lab import record as rec

    robot = tcp_t = tcp_p = None
    arm = tuple(f"iiwa_joint_{i}" for i in range(1, 8))
    if st.execution is not None and len(st.execution.trace.sim_time):
        tr = st.execution.trace
        tcp_t, tcp_p = np.asarray(tr.sim_time), np.asarray(tr.tcp_pos)
        robot = rec.JointMotion(
            tcp_t,
            (*arm, "finger_joint_left", "finger_joint_right"),
            np.column_stack([np.asarray(tr.q), np.asarray(tr.fingers)]),
        )
    elif st.q_start is not None:
        # Nothing executed: the robot standing at the IK answer for the start pose.
        robot = rec.JointMotion(np.zeros(1), arm, np.asarray(st.q_start, dtype=float)[None, :])
    demos_approach = tuple(np.asarray(d.position) for d in st.demos.approach) if st.demos else ()
    demos_twist = tuple(np.asarray(d.position) for d in st.demos.twist) if st.demos else ()
    candidates: tuple[Any, ...] = ()
    gmr = profile = None
    if st.learned is not None:
        by_method = {c["method"]: c for c in st.report["approach"]["candidates"]}
        candidates = tuple(
            rec.CandidatePath(
                m,
                np.asarray(c.Y),
                by_method[m]["feasible"],
                bool(by_method[m]["selected"]),
            )
            for m, c in st.learned.candidates.items()
        )
        tw = st.learned.twist
        gmr = rec.GMRBand(np.asarray(tw.mean[:, :3]), np.asarray(tw.cov[:, :3, :3]))
        profile = _twist_profile(st)
    return rec.RecordingData(
        scenario=st.scenario.name,
        seed=st.scenario.seed,
        verdict_md=rep.verdict_markdown(rep.to_jsonable(st.report)),  # as the JSON file reads
        provenance_md=rep.provenance_markdown(st.report),
        robot=robot,
        bodies=_geometry_parts(st),
        tcp_t=tcp_t,
        tcp_positions=tcp_p,
        series=_series(st),
        demos_approach=demos_approach,
        demos_twist=demos_twist,
        gmr=gmr,
        candidates=candidates,
        profile=profile,
    )


# -- skill shared across runs (campaigns) --------------------------------------------------------


@dataclass(frozen=True)
class PreparedSkill:
    """Demonstrations and the fit learned on them, for one scenario and seed.

    ``run_scenario(..., prepared=p)`` gives the same report (timings aside) as a fresh run of
    any scenario that differs from ``p.scenario`` only in the world (obstacles, frictions,
    grip force); deciding that is the caller's job (see ``lab.campaign.skills``).
    """

    scenario: Scenario
    demos: Any
    demos_source: str | None
    fit: SkillFit
    timings_s: dict[str, float]


def prepare_skill(
    scenario: Scenario, *, demos: Any = None, demos_source: str | None = None
) -> PreparedSkill:
    """Demonstrate (or take ``demos``) and fit, drawing from the run's own child generators."""
    rngs = dict(
        zip(RNG_ORDER, np.random.default_rng(scenario.seed).spawn(len(RNG_ORDER)), strict=True)
    )
    t0 = time.perf_counter()
    if demos is None:
        demos = demonstrate(scenario, rngs["demonstrate"])
        demos_source = "scripted demonstrator"
    t1 = time.perf_counter()
    fit = _fit_skill(scenario, demos, rngs["learn"])
    timings = {"demonstrate": t1 - t0, "learn": time.perf_counter() - t1}
    return PreparedSkill(scenario, demos, demos_source, fit, timings)


def run_scenario(
    scenario: Scenario,
    *,
    scenario_file: str | Path | None = None,
    out_dir: str | Path | None = "recordings",
    record: bool = True,
    demos: Any = None,
    demos_source: str | None = None,
    gui: bool = False,
    on_stage: StageCallback | None = None,
    prepared: PreparedSkill | None = None,
) -> RunOutcome:
    """Run one scenario end to end; write ``out_dir/<name>.json`` (+ ``.rrd`` when ``record``).

    ``demos`` (a ``DemoSet``, e.g. from ``load_demos``) replaces the scripted demonstrator.
    ``out_dir=None`` writes nothing (benchmarks); the report is returned either way.
    ``prepared`` (from :func:`prepare_skill`) replaces demonstrate + the fit of learn.
    """
    if prepared is not None:
        demos, demos_source = prepared.demos, prepared.demos_source
    t_total = time.perf_counter()
    rng = np.random.default_rng(scenario.seed)
    children = rng.spawn(len(RNG_ORDER))
    st = _State(
        scenario=scenario,
        rngs=dict(zip(RNG_ORDER, children, strict=True)),
        report=rep.skeleton(scenario),
    )
    st.report["provenance"] = rep.provenance(scenario, scenario_file)
    stages = _Stages(st, on_stage)

    from lab.sim.ik import IKSolver

    with IKSolver() as ik, _physics(gui) as client:
        world = None
        with stages.run("demonstrate"):
            _demonstrate(st, demos, demos_source)
        with stages.run("learn"):
            _learn(st, prepared.fit if prepared is not None else None)
        with stages.run("world", timing="execute"):
            world = _build_world(st, client)
        with stages.run("check"):
            _reachability(st, ik)
            _check(st, ik)
        with stages.run("execute"):
            if world is None:
                raise StageMissing("no world (the world stage did not run)")
            _execute(st, world, ik)
        with stages.run("verdict", timing="execute"):
            _verdict(st)

    out = Path(out_dir) if out_dir is not None else None
    rrd_path: Path | None = None
    st.report["stages"]["record"] = {"ran": False, "reason": "--no-record"}
    _finish_report(st)
    if record:
        try:
            with stages.run("record"):
                from lab import record as rec

                data = _recording_data(st)
                if out is not None:
                    rrd_path = rec.write_recording(out / f"{scenario.name}.rrd", data)
                    st.report["recording"] = rrd_path.name
        except Exception as exc:  # keep the report: a failed recording is named, not lost
            traceback.print_exc()
            st.report["stages"]["record"] = {"ran": False, "reason": f"failed: {exc}"}
            st.failures.append(f"recording failed: {type(exc).__name__}: {exc}")
            st.report["failures"] = list(st.failures)
            st.report["passed"] = False
    st.timings["total"] = time.perf_counter() - t_total
    st.report["timings_s"] = {k: st.timings.get(k, 0.0) for k in rep.TIMING_KEYS}
    if "execute_phases" in st.timings:
        st.report["timings_s"]["execute_phases"] = st.timings["execute_phases"]
    report = rep.to_jsonable(st.report)  # what is returned is exactly what the file holds
    json_path = None
    if out is not None:
        json_path = rep.write_json_atomic(out / f"{scenario.name}.json", report)
    return RunOutcome(scenario.name, report, json_path, rrd_path)
