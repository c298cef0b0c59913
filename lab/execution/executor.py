"""Run a checked plan in the world, phase by phase, and hand back what was measured."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from lab.check.twist import TwistPlan, TwistProfile, check_twist
from lab.execution import phases
from lab.execution.plan import ExecutionPlan
from lab.execution.run_figures import (
    GripSpan,
    Measured,
    execution_figures,
    grip_figures,
)
from lab.execution.tightening_figures import tightening_figures
from lab.execution.tightening_stop import TighteningMonitor
from lab.measurements import ExecutionFigures, Trace
from lab.models.objects import object_model
from lab.scenario import Scenario
from lab.sim.ik import IKSolver
from lab.sim.runner import Runner, place_robot
from lab.sim.world import World

#: Pads stand off the part by this much per side when open [m].
PAD_GAP_M = 0.006
#: How far the world's object angle may differ from the one a given twist plan assumed [rad].
OBJECT_ANGLE_TOL_RAD = 1e-9


@dataclass(frozen=True)
class Execution:
    """The measured figures, the trace for the recorder, and the twist plan that was executed.

    ``wall_s``/``steps`` per phase are timings (not part of the deterministic figures).
    """

    figures: ExecutionFigures
    trace: Trace
    twist_plan: TwistPlan
    wall_s: dict[str, float] = field(default_factory=dict)
    steps: dict[str, int] = field(default_factory=dict)
    solver_iterations: dict[str, int] = field(default_factory=dict)
    physics_wall_s: dict[str, float] = field(default_factory=dict)
    bare_wall_s: dict[str, float] = field(default_factory=dict)
    replay_wall_s: dict[str, float] = field(default_factory=dict)
    plan_wall_s: float = 0.0

    @property
    def profile(self) -> TwistProfile:
        return self.twist_plan.profile


def execute(
    scenario: Scenario,
    world: World,
    plan: ExecutionPlan,
    *,
    ik: IKSolver | None = None,
    sample_every: int = 8,
    bench: bool = False,
) -> Execution:
    """Run the plan in ``world`` (freshly built for ``scenario``) and measure what happened.

    The twist is executed as ``plan.twist`` says; without one it is checked here first
    (:func:`lab.check.twist.check_twist` on ``ik``, a shadow-client IK service made and closed
    here if not given). A twist plan that is not executable is not executed: the figures
    carry its reasons (``executed=False``) and the verdict fails. ``bench=True`` also times a
    bare ``stepSimulation`` loop per phase (bench/execute.py).
    """
    twist, plan_wall = twist_plan(scenario, world, plan, ik)
    opening = min(object_model(scenario).part_radius_m + PAD_GAP_M, world.robot.finger_stroke)
    q_path = np.asarray(plan.approach_q, dtype=float)
    place_robot(world, q_path[0], opening)
    world.set_solver_iterations(phases.FREE_SOLVER_ITERATIONS)
    run = Runner(world, sample_every=sample_every, bench=bench)
    r = world.robot
    run.command_fingers_position(opening, r.finger_force, phases.FINGER_OPEN_SPEED_M_S)
    if not twist.executable:
        return _not_executed(scenario, run, twist)
    measured = _run_phases(scenario, run, plan, twist, opening)
    return Execution(
        figures=_figures(scenario, run, twist, measured, executed=True),
        trace=run.trace(),
        twist_plan=twist,
        wall_s=dict(run.phase_wall),
        steps=dict(run.phase_steps),
        solver_iterations=dict(run.solver_iterations),
        physics_wall_s=dict(run.physics_wall),
        bare_wall_s=dict(run.bare_wall),
        replay_wall_s=dict(run.replay_wall),
        plan_wall_s=plan_wall,
    )


def twist_plan(
    scenario: Scenario, world: World, plan: ExecutionPlan, ik: IKSolver | None
) -> tuple[TwistPlan, float]:
    """The plan's twist check, or (none given) the check run now; and its wall time [s].

    What :func:`execute` runs before its first step; public so that a run can check the twist
    once and hand it to several executions (``ExecutionPlan.twist``).
    """
    angle = world.object_angle()
    if plan.twist is not None:
        if abs(plan.twist.object_angle - angle) > OBJECT_ANGLE_TOL_RAD:
            raise ValueError(
                f"the twist plan assumes the object at {plan.twist.object_angle:.6f} rad, "
                f"the world has it at {angle:.6f} rad: check the twist on this world"
            )
        return plan.twist, 0.0
    own_ik = ik is None
    solver = IKSolver() if ik is None else ik
    try:
        wall0 = time.perf_counter()
        twist = check_twist(
            scenario,
            solver,
            plan.twist_t,
            plan.twist_T,
            np.asarray(plan.approach_q, dtype=float)[-1],
            object_angle=angle,
            allow_regrasp=plan.allow_regrasp,
            strokes=plan.strokes,
        )
        return twist, time.perf_counter() - wall0
    finally:
        if own_ik:
            solver.close()


def _run_phases(
    scenario: Scenario, run: Runner, plan: ExecutionPlan, twist: TwistPlan, opening: float
) -> Measured:
    """Approach, settle, then per grip descend/close/twist/release/turn back, then retract."""
    world, r = run.world, run.r
    q_path = np.asarray(plan.approach_q, dtype=float)
    y0, _ = r.tcp_pose()
    goal = (
        np.asarray(plan.approach_goal, dtype=float)
        if plan.approach_goal is not None
        else scenario.T_base_pregrasp()[:3, 3]
    )
    retimed = {"approach": phases.approach(run, plan.approach_t, q_path)}
    phases.settle(run, q_path[-1])
    y_end, _ = r.tcp_pose()
    end_error_m = float(np.linalg.norm(goal - y_end))
    end_error_pct = 100.0 * end_error_m / float(np.linalg.norm(goal - y0))

    lead = object_model(scenario).lead_m_per_rad(scenario.thread)
    monitor = TighteningMonitor.for_scenario(scenario, lead)
    grips, grip_forces, psi = _grips(scenario, run, twist, opening, lead, monitor, retimed)
    theta_release = world.object_angle()
    retimed["retract"] = phases.retract(run, twist.kinematics, scenario.task.pregrasp_height_m, psi)
    run.finish()
    theta_end = world.object_angle()
    return Measured(
        turned=theta_end - run.theta_start,
        advance=world.object_advance() - run.adv_start,
        grip_force=min(grip_forces),
        end_error_pct=end_error_pct,
        end_error_m=end_error_m,
        release_disturbance=abs(theta_end - theta_release),
        retimed=_retimed(retimed, twist),
        grips=grip_figures(grips, theta_end, scenario.turn_sign),
        tightening=None
        if monitor is None
        else tightening_figures(
            scenario,
            monitor,
            world,
            grip_force_n=min(grip_forces),
            grip_slip_deg=math.degrees(max(g.slip for g in grips)),
        ),
    )


def _grips(
    scenario: Scenario,
    run: Runner,
    twist: TwistPlan,
    opening: float,
    lead: float,
    monitor: TighteningMonitor | None,
    retimed: dict[str, float],
) -> tuple[list[GripSpan], list[float], float]:
    """Descend, then per stroke close, twist, release and turn back; a tightening stops once
    tightened. Returns each grip's span, its pad force [N] and the wrist's last yaw [rad]; the
    descent's and the turn-backs' (the largest) retiming go into ``retimed``."""
    world = run.world
    kin, segments = twist.kinematics, twist.segments.segments
    psi = kin.psi_ref
    grips: list[GripSpan] = []
    forces: list[float] = []
    for i, seg in enumerate(segments):
        adv = world.object_advance()
        if i == 0:
            h_pre = scenario.task.pregrasp_height_m
            retimed["descend"] = phases.descend(run, kin, h_pre, adv, psi, seg.psi0)
        psi = seg.psi0
        q_grip = kin.q(adv, psi)
        forces.append(phases.close(run, scenario, q_grip, "close" if i == 0 else "regrip"))
        run.start_grip()
        start = (world.object_angle(), world.object_advance())
        if monitor is not None:
            monitor.begin_grip(start[0], float(run.r.arm_q()[6]))
        q_last, psi = phases.twist(
            run,
            kin,
            twist.profile,
            seg,
            warp=len(segments) > 1,
            lead=lead,
            psi=psi,
            q_grip=q_grip,
            monitor=monitor,
        )
        slip = run.end_grip()
        grips.append(GripSpan(start, (world.object_angle(), world.object_advance()), slip))
        phases.release(run, q_last, opening)
        if monitor is not None and monitor.stopped:
            break  # tightened: the strokes left are not needed
        if seg.turn_back_rad != 0.0:
            psi, scale = phases.turn_back(run, kin, psi, seg.turn_back_rad)
            retimed["turn_back"] = max(retimed.get("turn_back", 1.0), scale)
    return grips, forces, psi


def _retimed(moves: dict[str, float], twist: TwistPlan) -> dict[str, float]:
    """Every commanded move's time factor (executed / planned duration) in execution order:
    the approach, the descent, the twist strokes, the turn-backs (the largest) and the
    retract; 1.0 where the move fitted the speed limits as planned."""
    order = ("approach", "descend", "twist", "turn_back", "retract")
    out = {**moves, "twist": twist.time_scale}
    return {k: float(out[k]) for k in order if k in out}


def _figures(
    scenario: Scenario, run: Runner, twist: TwistPlan, m: Measured, *, executed: bool
) -> ExecutionFigures:
    """:func:`execution_figures` of a checked plan: its reasons, regrasps and grip choice."""
    return execution_figures(
        scenario,
        run,
        m,
        executed=executed,
        regrasps=twist.regrasps if executed else 0,
        plan_failures=twist.failures,
        grasp_yaw=twist.segments.grasp_yaw,
    )


def _not_executed(scenario: Scenario, run: Runner, twist: TwistPlan) -> Execution:
    """The figures of a plan that was rejected before the first step (NaN where unmeasured)."""
    nan = math.nan
    run.q_min[:] = np.nan
    run.q_max[:] = np.nan
    m = Measured(0.0, 0.0, nan, nan, nan, 0.0, {})
    return Execution(_figures(scenario, run, twist, m, executed=False), run.trace(), twist)
