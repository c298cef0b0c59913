"""Wires the stages of one run and times each; the only place they meet.

scenario -> demonstrate (or load ``--demos``) -> learn (skill, then the plan for this world)
-> world -> check + select -> execute -> verdict -> report (+ recording).

Why it is written this way:

- Every random draw comes from the run's generators (:mod:`lab.rng`), spawned up front in a
  fixed order, so loading demonstrations or reusing a prepared skill shifts no other stream.
- What does not depend on the world (demonstrations, the fitted DMPs, the GMR twist) is a
  :class:`~lab.stage_results.PreparedSkill`: :func:`prepare_skill` makes one, and
  :func:`run_scenario` reuses it when given one (``demonstrations.reused`` in the report).
- No run ends without a verdict. A stage whose input is missing is "did not run"; a stage that
  fails says so in plain words; an unexpected exception is a bug, named in one line with its
  traceback in ``<name>.log`` beside the report. Either way the run is not a pass, and the
  report and the recording up to that point are written. Only interrupts (Ctrl-C, SIGTERM)
  leave a run without a report.
- Filling the report is :mod:`lab.report`'s job, building the recording :mod:`lab.record`'s;
  the recorder is an observer that reads the stages' results after the fact.
"""

from __future__ import annotations

import contextlib
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from lab import report as rep
from lab.check import check_candidates, select_candidate
from lab.check.twist import TwistPlan, profile_from_curve, taught_strokes
from lab.demo.data import DemoSet
from lab.demo.demonstrator import DemonstrationError, demonstrate
from lab.execution import ExecutionPlan, execute, twist_plan
from lab.learn import (
    DMP,
    QuaternionDMP,
    learn_twist,
    plan_candidates,
    poses_to_matrices,
    transfer_rigid,
)
from lab.learn.demos import approach_demo, tool_column_obstacles
from lab.models.robot import robot_description
from lab.rng import run_rngs
from lab.scenario import Scenario
from lab.sim.client import PhysicsError, physics_client
from lab.sim.ik import IKSolver
from lab.sim.world import World, build_world
from lab.stage_results import (
    Checked,
    Plan,
    PlanningObstacle,
    PoseReach,
    PreparedPlan,
    PreparedSkill,
    Reachability,
    RunResults,
    plan_key,
    skill_key,
)
from lab.verdict import judge, judge_plan

#: ``on_stage(scenario_name, stage, event)`` with event "start" | "done" | "skip" | "fail".
StageCallback = Callable[[str, str, str], None]

__all__ = [
    "OutputError",
    "PreparedSkill",
    "RunOutcome",
    "StageCallback",
    "StageFailed",
    "StageMissing",
    "checked_plan",
    "checked_twist",
    "prepare_plans",
    "prepare_skill",
    "run_scenario",
]


class StageMissing(Exception):
    """A stage cannot run (its input is missing): reported as "did not run" with the reason."""


class StageFailed(Exception):
    """A stage could not do its job, for a reason in plain words (not a bug)."""

    def __init__(self, stage: str, reason: str) -> None:
        super().__init__(f"{stage}: {reason}")
        self.stage = stage
        self.reason = reason

    def __reduce__(self) -> tuple:
        return type(self), (self.stage, self.reason)


class OutputError(OSError):
    """The report or its log could not be written (e.g. a full disk): one line, exit 1."""


@dataclass
class RunOutcome:
    """What one scenario run produced (the report dict is exactly what was written).

    ``bugs`` holds one line per unexpected exception inside a stage (their tracebacks are in
    ``log_path`` when the run wrote files, else in ``tracebacks``).
    """

    scenario: str
    report: dict[str, Any]
    json_path: Path | None
    rrd_path: Path | None
    log_path: Path | None = None
    bugs: list[str] = field(default_factory=list)
    tracebacks: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return bool(self.report["passed"])


def _plain_reason(exc: Exception) -> str | None:
    """The reason in plain words for a failure that is not a bug, else None."""
    if isinstance(exc, StageFailed):
        return exc.reason
    if isinstance(exc, DemonstrationError):
        return f"the {exc.phase} demonstration cannot be made: {exc.problem}"
    if isinstance(exc, PhysicsError):
        return f"the physics simulation failed: {exc}"
    return None


class _Stages:
    """Runs named stages with timing, progress events and "did not run" / "failed" bookkeeping."""

    def __init__(self, name: str, report: dict[str, Any], on_stage: StageCallback | None) -> None:
        self.name, self.report, self.on_stage = name, report, on_stage
        self.timings: dict[str, Any] = {}
        self.failures: list[str] = []
        self.bugs: list[str] = []
        self.tracebacks: list[str] = []

    def _emit(self, stage: str, event: str) -> None:
        if self.on_stage is not None:
            self.on_stage(self.name, stage, event)

    @contextlib.contextmanager
    def run(self, stage: str, timing: str | None = None) -> Iterator[None]:
        """Run a stage. Its exceptions are recorded, never raised: only interrupts pass."""
        info: dict[str, Any] = {"ran": False}
        self._emit(stage, "start")
        t0 = time.perf_counter()
        try:
            yield
            info["ran"] = True
            self._emit(stage, "done")
        except StageMissing as exc:
            info["reason"] = str(exc)
            self._emit(stage, "skip")
        except Exception as exc:
            self._failed(stage, exc, info)
            self._emit(stage, "fail")
        finally:
            key = timing or stage
            self.timings[key] = self.timings.get(key, 0.0) + time.perf_counter() - t0
            self.report["stages"][stage] = info

    def _failed(self, stage: str, exc: Exception, info: dict[str, Any]) -> None:
        reason = _plain_reason(exc)
        if reason is None:
            reason = f"internal error (a bug): {type(exc).__name__}: {exc}"
            info["log"] = f"{self.name}.log"
            self.bugs.append(f"{self.name}: {stage}: {reason}")
            self.tracebacks.append(f"stage {stage}:\n{traceback.format_exc()}")
        info.update(failed=True, reason=reason)
        self.failures.append(f"stage {stage} failed: {reason}")


# -- the skill: demonstrate and learn, independent of the world ----------------------------------


def _demonstrations(
    scenario: Scenario, rng: np.random.Generator, demos: DemoSet | None, source: str | None
) -> tuple[DemoSet, str]:
    if demos is not None:
        return demos, source or "given"
    return demonstrate(scenario, rng), "scripted demonstrator"


def _learn_skill(
    scenario: Scenario, demos: DemoSet, source: str, rng: np.random.Generator
) -> PreparedSkill:
    """Fit the approach DMPs and learn the twist (spikes -> DTW -> GMM(BIC) -> GMR)."""
    cfg = scenario.learner
    t, Y, Q, outliers = approach_demo(demos.approach)
    dmp = DMP(n_basis=cfg.dmp.n_basis, K=cfg.dmp.K, alpha_x=cfg.dmp.alpha_x, form=cfg.dmp.form)
    dmp.fit(t, Y)
    qdmp = QuaternionDMP(n_basis=cfg.dmp.n_basis, K=cfg.dmp.K, alpha_x=cfg.dmp.alpha_x)
    qdmp.fit(t, Q)
    twist = learn_twist(
        [d.pose6() for d in demos.twist],
        dt=scenario.demonstrator.sample_period_s,
        length=cfg.twist.length,
        k_max=cfg.twist.k_max,
        rng=rng,
        dtw_window=cfg.twist.dtw_window,
    )
    turn = np.abs(twist.mean[-1, 3:6] - twist.mean[0, 3:6])
    return PreparedSkill(
        key=skill_key(scenario),
        demos=demos,
        demos_source=source,
        dmp=dmp,
        qdmp=qdmp,
        twist=twist,
        twist_channel=3 + int(np.argmax(turn)),
        approach_outliers=outliers,
    )


def prepare_skill(
    scenario: Scenario, *, demos: DemoSet | None = None, demos_source: str | None = None
) -> PreparedSkill:
    """Demonstrate (or take ``demos``) and learn: all of a run that does not depend on the world.

    The result can be passed to :func:`run_scenario` for any scenario with the same
    :func:`~lab.stage_results.skill_key` (it may differ in obstacles, frictions, materials, grip
    and the potential fields). Raises :class:`StageFailed` (``.stage``, ``.reason``) when the
    demonstrations cannot be made; any other exception is a bug.
    """
    rngs = run_rngs(scenario)
    try:
        demo_set, source = _demonstrations(scenario, rngs["demonstrate"], demos, demos_source)
    except DemonstrationError as exc:
        raise StageFailed("demonstrate", str(_plain_reason(exc))) from exc
    return _learn_skill(scenario, demo_set, source, rngs["learn"])


# -- the world-dependent stages -------------------------------------------------------------------


def _plan(scenario: Scenario, skill: PreparedSkill) -> Plan:
    """Generalise the skill to this world: candidates around the obstacles, the real grasp."""
    cfg = scenario.learner
    T_start, T_pre = scenario.T_base_start(), scenario.T_base_pregrasp()
    grow = cfg.obstacle_inflation_m
    grown = tool_column_obstacles(scenario, T_start[:3, 3], T_pre[:3, 3])
    shapes = [g.shape for g in grown]
    candidates = plan_candidates(
        skill.dmp, T_start[:3, 3], T_pre[:3, 3], shapes, cfg.potentials.as_dicts(), cfg.dmp.dt
    )
    qt, QQ = skill.qdmp.rollout(
        q0=Rotation.from_matrix(T_start[:3, :3]).as_quat(),
        goal=Rotation.from_matrix(T_pre[:3, :3]).as_quat(),
        tau=skill.dmp.tau_,
        dt=cfg.dmp.dt,
        t_end=float(next(iter(candidates.values())).t[-1]),
    )
    mean = skill.twist.mean
    T_taught = poses_to_matrices(mean[:, :3], Rotation.from_euler("xyz", mean[:, 3:6]).as_quat())
    obstacles = tuple(
        PlanningObstacle(o.name, sq.center, sq.semi_axes, sq.exponents, grow)
        for o, sq in zip(scenario.obstacles, shapes, strict=True)
    )
    return Plan(
        obstacles=obstacles,
        candidates=dict(candidates),
        orientation_t=np.asarray(qt),
        orientation_xyzw=np.asarray(QQ),
        T_twist=transfer_rigid(scenario.T_base_grasp(), T_taught[0], T_taught),
    )


def _reachability(scenario: Scenario, ik: IKSolver) -> Reachability:
    """IK of the start, pre-grasp and grasp poses (figures the later stages build on)."""
    tol = scenario.checks.ik_tolerance_m
    poses: dict[str, PoseReach] = {}
    failures: list[str] = []
    seed = None
    for name, T in (
        ("start", scenario.T_base_start()),
        ("pregrasp", scenario.T_base_pregrasp()),
        ("grasp", scenario.T_base_grasp()),
    ):
        res = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat(), seed=seed, tol_m=tol)
        seed = res.q
        ok = bool(res.ok(tol))
        poses[name] = PoseReach(
            ok, res.position_error_m, res.orientation_error_rad, res.within_limits, res.q
        )
        if not ok:
            failures.append(_unreachable(name, res))
    return Reachability(poses, tuple(failures))


def _unreachable(name: str, res: Any) -> str:
    """Why a pose is not reachable, in words: the residual, and the joints IK had to put past
    their limits (a pose reached exactly but only out of range says which joint stops it)."""
    text = (
        f"IK: {name} pose not reachable (residual {res.position_error_m * 1e3:.3f} mm, "
        f"{np.degrees(res.orientation_error_rad):.3f} deg"
    )
    if res.within_limits:
        return text + ")"
    robot = robot_description()
    q = np.asarray(res.q, dtype=float)
    past = [
        f"{axis} {np.degrees(v):.1f} deg outside [{np.degrees(lo):.1f}, {np.degrees(hi):.1f}]"
        for axis, v, lo, hi in zip(robot.axis_names, q, robot.lower, robot.upper, strict=True)
        if not lo <= v <= hi
    ]
    return text + (f"; {', '.join(past)})" if past else "; outside the joint limits)")


def _check(results: RunResults, world: World | None, ik: IKSolver) -> Checked:
    """Check every candidate against the robot's limits and the world's shapes; select one."""
    if world is None:
        raise StageMissing("no world to check against (the world stage did not run)")
    if results.plan is None:
        raise StageMissing("no candidates (the learn stage did not run)")
    assert results.reach is not None  # the check stage computes it first
    checks = check_candidates(
        results.scenario,
        results.plan.candidates,
        results.plan.orientation_xyzw,
        ik,
        static_bodies=results.world_geometry,  # the checker skips the world's obstacle copies
        q_start=results.reach.q_start,
    )
    return Checked(checks, select_candidate(checks))


def _execute(results: RunResults, world: World | None, ik: IKSolver) -> Any:
    """Execute the selected candidate and the transferred twist in physics."""
    if world is None:
        raise StageMissing("no world (the world stage did not run)")
    if results.checked is None:
        raise StageMissing("no checked plan (the check stage did not run)")
    method = results.checked.selection.method
    if method is None:
        raise StageMissing("not executed: no feasible approach candidate")
    assert results.plan is not None and results.skill is not None  # checked implies both
    prepared = results.prepared_plan
    plan = _execution_plan(results, None if prepared is None else prepared.twist)
    return execute(results.scenario, world, plan, ik=ik)


def _execution_plan(results: RunResults, twist: TwistPlan | None) -> ExecutionPlan:
    """The selected candidate and the transferred twist (with its check when already made),
    the learned stroke repeated as often as the task's turn needs."""
    assert results.checked is not None and results.plan is not None and results.skill
    sc, twist_t = results.scenario, np.asarray(results.skill.twist.t)
    ck = results.checked.checks[results.checked.selection.method]
    return ExecutionPlan(
        approach_t=np.asarray(ck.t),
        approach_q=np.asarray(ck.q),
        twist_t=twist_t,
        twist_T=results.plan.T_twist,
        approach_goal=sc.T_base_pregrasp()[:3, 3],
        twist=twist,
        strokes=taught_strokes(sc, profile_from_curve(sc, twist_t, results.plan.T_twist)),
    )


def checked_twist(results: RunResults, world: World, ik: IKSolver) -> TwistPlan:
    """The selected approach's twist check, made as :func:`lab.execution.execute` makes it
    (``lab export`` re-plans with it; a prepared plan keeps it)."""
    twist, _ = twist_plan(results.scenario, world, _execution_plan(results, None), ik)
    return twist


def _verdict(results: RunResults) -> list[str]:
    """The failures of the verdict: the executed figures and the plan expectations."""
    if results.checked is None:
        raise StageMissing("lab.verdict: nothing was planned to judge")
    plan_fails = judge_plan(results.scenario, results.checked.checks, results.checked.selection)
    if results.checked.selection.method is None:
        return plan_fails  # an infeasible plan is a failed verdict already (no feasible candidate)
    if results.execution is None:
        raise StageMissing("lab.verdict: nothing was executed to judge")
    results.verdict = judge(results.scenario, results.execution.figures)
    return [*results.verdict.failures, *plan_fails]


@contextlib.contextmanager
def checked_plan(
    scenario: Scenario, *, prepared: PreparedSkill | None = None
) -> Iterator[tuple[RunResults, World, IKSolver]]:
    """A run up to its checked selection, no physics step taken (``lab export`` re-plans so).

    The same stages and generators as :func:`run_scenario`, so the same scenario and seed give
    the same candidates and selection; a stage that cannot run raises (:class:`StageFailed`).
    Yields the results, the world as built and the IK solver, both closed on exit.
    """
    results = RunResults(scenario)
    results.skill = prepared or prepare_skill(scenario)
    results.plan = _plan(scenario, results.skill)
    with contextlib.ExitStack() as held:
        ik = held.enter_context(IKSolver())
        client = held.enter_context(physics_client(False))
        world = held.enter_context(build_world(scenario, client))
        results.world_geometry = tuple(world.geometry)
        results.reach = _reachability(scenario, ik)
        results.checked = _check(results, world, ik)
        yield results, world, ik


def prepare_plans(skill: PreparedSkill, scenarios: Iterable[Scenario]) -> PreparedSkill:
    """``skill`` with a :class:`~lab.stage_results.PreparedPlan` for each scenario's world.

    Made by the same stages and in the same order as :func:`run_scenario` (plan, IK of the
    poses, every candidate's check, the selected approach's twist check), so a run that takes
    one gives the report it would have computed (``approach.plan_reused`` aside). Runs whose
    scenarios differ only in :data:`~lab.stage_results.PHYSICS_KEYS` (frictions, grip force)
    share one; a campaign prepares them where several runs would otherwise repeat the work.
    Raises ``ValueError`` for a scenario of another skill, :class:`StageFailed` when the
    world cannot be built.
    """
    plans = dict(skill.plans)
    for sc in scenarios:
        if skill_key(sc) != skill.key:
            raise ValueError(f"{sc.name}: the skill was prepared for another task")
        key = plan_key(sc)
        if key not in plans:
            plans[key] = _prepared_plan(sc, skill, key)
    return replace(skill, plans=plans)


def _prepared_plan(scenario: Scenario, skill: PreparedSkill, key: str) -> PreparedPlan:
    with checked_plan(scenario, prepared=skill) as (results, world, ik):
        assert results.reach is not None and results.checked is not None and results.plan
        twist = None
        if results.checked.selection.method is not None:
            twist = checked_twist(results, world, ik)
    return PreparedPlan(key, results.plan, results.reach, results.checked, twist)


# -- one run ------------------------------------------------------------------------------------


def _skill_stages(
    results: RunResults,
    report: dict[str, Any],
    stages: _Stages,
    rngs: dict[str, np.random.Generator],
    given: tuple[DemoSet | None, str | None, PreparedSkill | None],
) -> None:
    """The demonstrate and learn stages (the skill's part taken from ``prepared`` when given)."""
    demos, source, prepared = given
    sc = results.scenario
    demo_set: tuple[DemoSet, str] | None = None
    with stages.run("demonstrate"):
        if prepared is not None:
            demo_set = prepared.demos, prepared.demos_source
        else:
            demo_set = _demonstrations(sc, rngs["demonstrate"], demos, source)
        rep.fill_demonstrations(report, *demo_set, reused=prepared is not None)
    with stages.run("learn"):
        if demo_set is None:
            raise StageMissing("no demonstrations (the demonstrate stage did not run)")
        skill = prepared or _learn_skill(sc, *demo_set, rngs["learn"])
        results.skill, results.reused = skill, prepared is not None
        rep.fill_skill(report, skill)
        results.prepared_plan = skill.plans.get(plan_key(sc)) if skill.plans else None
        if results.prepared_plan is not None:
            results.plan = results.prepared_plan.plan
            report["approach"]["plan_reused"] = True
        else:
            results.plan = _plan(sc, skill)
        rep.fill_plan(report, results.plan)


def _world_stages(results: RunResults, report: dict[str, Any], stages: _Stages, gui: bool) -> None:
    """World, check, execute and verdict, inside the run's physics client and IK solver."""
    with contextlib.ExitStack() as held:
        ik = held.enter_context(IKSolver())
        client = held.enter_context(physics_client(gui))
        world: World | None = None
        with stages.run("world", timing="execute"):
            world = held.enter_context(build_world(results.scenario, client))
            results.world_geometry = tuple(world.geometry)
        with stages.run("check"):
            prepared = results.prepared_plan
            results.reach = _reachability(results.scenario, ik) if not prepared else prepared.reach
            rep.fill_reachability(report, results.reach)
            stages.failures.extend(results.reach.failures)
            results.checked = _check(results, world, ik) if not prepared else prepared.checked
            rep.fill_check(report, results.checked)
            sel = results.checked.selection
            if sel.method is None:
                stages.failures.append(
                    "no feasible approach candidate: " + "; ".join(sel.reasons[1:])
                )
        with stages.run("execute"):
            results.execution = _execute(results, world, ik)
            rep.fill_execution(report, results.execution)
            stages.timings["execute_phases"] = dict(results.execution.wall_s)
        with stages.run("verdict", timing="execute"):
            stages.failures.extend(_verdict(results))


def _record(
    results: RunResults, report: dict[str, Any], stages: _Stages, out: Path | None
) -> Path | None:
    """Write the recording of what the stages produced; a failure is named, never lost."""
    from lab import record as rec  # rerun is imported only by runs that record

    rrd_path: Path | None = None
    with stages.run("record"):
        data = rec.recording_data(results, report)
        if out is not None:
            path = out / f"{results.scenario.name}.rrd"
            try:
                rrd_path = rec.write_recording(path, data)
            except OSError as exc:
                raise StageFailed("record", f"cannot write {path.name}: {_why(exc)}") from exc
            report["recording"] = rrd_path.name
    rep.finish(report, stages.failures)
    return rrd_path


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _write_outputs(
    name: str, report: dict[str, Any], stages: _Stages, out: Path, rrd_path: Path | None
) -> tuple[Path, Path | None]:
    """The log of the bugs (if any) and the JSON report, both atomic; an error is one line."""
    log_path = None
    target = out / f"{name}.json"
    try:
        if stages.tracebacks:
            log_path = out / f"{name}.log"
            rep.write_text_atomic(log_path, "\n".join(stages.tracebacks))
        rep.write_json_atomic(target, report)
    except OSError as exc:
        if rrd_path is not None:  # a recording without its report would be an orphan
            rrd_path.unlink(missing_ok=True)
        raise OutputError(f"{name}: cannot write {target}: {_why(exc)}") from exc
    except BaseException:
        if rrd_path is not None:
            rrd_path.unlink(missing_ok=True)
        raise
    return target, log_path


def run_scenario(
    scenario: Scenario,
    *,
    scenario_file: str | Path | None = None,
    out_dir: str | Path | None = "recordings",
    record: bool = True,
    demos: DemoSet | None = None,
    demos_source: str | None = None,
    gui: bool = False,
    on_stage: StageCallback | None = None,
    prepared: PreparedSkill | None = None,
) -> RunOutcome:
    """Run one scenario end to end; write ``out_dir/<name>.json`` (+ ``.rrd`` when ``record``).

    ``demos`` (a ``DemoSet``, e.g. from ``load_demos``) replaces the scripted demonstrator;
    ``prepared`` (from :func:`prepare_skill`) replaces demonstrating and learning the skill.
    ``out_dir=None`` writes nothing (benchmarks); the report is returned either way. Raises
    :class:`OutputError` when the report cannot be written, ``ValueError`` for a ``prepared``
    skill of another task; every failure inside a stage ends in the report instead.
    """
    if prepared is not None and (demos is not None or prepared.key != skill_key(scenario)):
        raise ValueError(
            f"{scenario.name}: the prepared skill is for another task (or demos were also given)"
        )
    t_total = time.perf_counter()
    results = RunResults(scenario)
    report = rep.skeleton(scenario)
    report["provenance"] = rep.provenance(scenario, scenario_file)
    stages = _Stages(scenario.name, report, on_stage)
    _skill_stages(results, report, stages, run_rngs(scenario), (demos, demos_source, prepared))
    _world_stages(results, report, stages, gui)
    report["stages"]["record"] = {"ran": False, "reason": "--no-record"}
    rep.finish(report, stages.failures)
    out = Path(out_dir) if out_dir is not None else None
    rrd_path = _record(results, report, stages, out) if record else None
    stages.timings["total"] = time.perf_counter() - t_total
    rep.fill_timings(report, stages.timings)
    report = rep.to_jsonable(report)  # what is returned is exactly what the file holds
    json_path = log_path = None
    if out is not None:
        json_path, log_path = _write_outputs(scenario.name, report, stages, out, rrd_path)
    return RunOutcome(
        scenario.name, report, json_path, rrd_path, log_path, stages.bugs, stages.tracebacks
    )
