"""Physical execution: approach, grasp by friction, threaded twist (with regrasps), release.

The planner says a skill should work; this stage shows in PyBullet whether it does. Nothing is
welded: no fixed constraint joins gripper and object, torque passes from the pads to the part by
friction and by form only, through force-limited finger motors that really reach the commanded
grip force. Phases (``lab.exec.figures.PHASES``):

1. ``approach``/``settle``: the checked joint path, retimed inside the data-sheet speeds, under
   torque-capped position control (50 solver iterations, free motion), up to where its
   remaining motion is below ``APPROACH_TAIL_RAD`` (the DMP's still settle tail is not
   followed); the settled end error (paper Eq. 11) is measured after the arm has come to rest
   at the path's last configuration, not at a tolerance stop.
2. ``descend``: straight down the object axis from the pre-grasp, the wrist turning to the grip
   yaw that ``lab.exec.twist.plan_twist`` chose (hex flats to the pads).
3. ``close``: slowly, then a large target velocity, so the force-limited motors saturate at
   exactly ``grasp.force_n`` (≥ 200 solver iterations from here on, DESIGN.md section 6).
4. ``twist``: A7 follows the learned angle profile; A1..A6 follow the thread's axial advance,
   predicted from the commanded angle corrected by the measured slip, so the pads do not fight
   the thread. Between segments: ``release``, ``turn_back`` (open), ``regrip``.
5. ``release``/``retract``: open, then straight up the axis.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from lab import catalog
from lab.exec.figures import PHASES, ExecutionFigures, Trace
from lab.exec.runner import Runner
from lab.exec.track import JointPath, retime, trim_still_tail
from lab.exec.twist import (
    AxisKinematics,
    TwistPlanResult,
    TwistProfile,
    plan_twist,
    profile_from_curve,
)
from lab.scenario import Scenario
from lab.sim.ik import IKSolver
from lab.sim.world import World

__all__ = [
    "PHASES",
    "Execution",
    "ExecutionFigures",
    "ExecutionPlan",
    "Trace",
    "execute",
    "ideal_twist",
]

#: Peak joint speed of the retimed approach, as a fraction of each data-sheet limit.
APPROACH_SPEED_FRACTION = 0.8
#: The approach path ends where all its remaining motion is within this of its end [rad]
#: (per joint; the DMP's settle tail). The followed path then deviates from the checked one
#: by at most this (≈ 3e-5 m at the TCP for a 1.3 m arm), and the settle hold that follows
#: commands the same last configuration as before.
APPROACH_TAIL_RAD = 1e-5
#: Wrist and descent moves: fraction of the A7 speed limit, peak TCP speed along the axis [m/s].
WRIST_SPEED_FRACTION = 0.8
AXIS_SPEED_M_S = 0.1
#: Contact solver iterations while the pads touch the object (DESIGN.md section 6).
CONTACT_SOLVER_ITERATIONS = 200
FREE_SOLVER_ITERATIONS = 50
#: Settling: the arm counts as at rest below this joint speed [rad/s] held for SETTLE_HOLD_S.
SETTLE_SPEED = 2e-4
SETTLE_HOLD_S = 0.1
SETTLE_MAX_S = 1.5
#: Pads stand off the part by this much per side when open [m].
PAD_GAP_M = 0.006
#: Closing: the slow phase ends when both pads touch and the fingers stall; the squeeze phase
#: runs the motors at a velocity they cannot reach so they saturate at the commanded force.
CLOSE_TIMEOUT_S = 1.5
#: The close checks the pads for a stall every this many (world) steps.
CLOSE_CHECK_EVERY = 4
SQUEEZE_VELOCITY_M_S = -1.0
SQUEEZE_S = 0.25
FINGER_OPEN_SPEED_M_S = 0.1
RELEASE_S = 0.35
#: Time stretch of a regrasp segment's min-jerk warp (1.875 = min-jerk peak rate).
WARP_STRETCH = 1.875


@dataclass(frozen=True)
class ExecutionPlan:
    """What to execute.

    ``approach_t (n,)`` s and ``approach_q (n,7)`` rad: the selected candidate's joint path from
    the checker, ending at the pre-grasp. ``twist_T (m,4,4)`` TCP poses in the base frame of
    the learned twist already transferred to this object's start pose (paper Eq. 12, see
    :func:`lab.learn.transfer.transfer_rigid`), ``twist_t (m,)`` s. ``approach_goal`` (3,) m
    is ``g`` of Eq. 11 (default: the scenario's pre-grasp position). ``allow_regrasp=False``
    makes a turn beyond A7's range a rejected plan instead of a regrasp plan.
    """

    approach_t: np.ndarray
    approach_q: np.ndarray
    twist_t: np.ndarray
    twist_T: np.ndarray
    approach_goal: np.ndarray | None = None
    allow_regrasp: bool = True


@dataclass(frozen=True)
class Execution:
    """The measured figures, the trace for the recorder, and how the twist was planned.

    ``wall_s``/``steps`` per phase are timings (not part of the deterministic figures).
    """

    figures: ExecutionFigures
    trace: Trace
    twist_plan: TwistPlanResult | None
    profile: TwistProfile
    wall_s: dict[str, float] = field(default_factory=dict)
    steps: dict[str, int] = field(default_factory=dict)
    solver_iterations: dict[str, int] = field(default_factory=dict)
    physics_wall_s: dict[str, float] = field(default_factory=dict)
    bare_wall_s: dict[str, float] = field(default_factory=dict)
    replay_wall_s: dict[str, float] = field(default_factory=dict)
    plan_wall_s: float = 0.0


# ---------------------------------------------------------------------------------------------
# Twist curves
# ---------------------------------------------------------------------------------------------
def ideal_twist(
    scenario: Scenario,
    turn_deg: float | None = None,
    duration_s: float = 4.0,
    sample_period_s: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """An ideal twist curve (what a perfect demonstrator would teach) for this object.

    A minimum-jerk rotation by ``turn_deg`` (default: the task's) in the task's sense about the
    object axis, the TCP following the thread's advance, sampled like a demonstration.
    Returns ``t (m,)`` s and ``T (m,4,4)`` TCP poses in the base frame. For tests and benches
    that must not depend on the learner.
    """
    turn = math.radians(scenario.task.turn_deg if turn_deg is None else turn_deg)
    t = np.arange(0.0, duration_s + 1e-9, sample_period_s)
    s = t / t[-1]
    phi = scenario.turn_sign * turn * (10 * s**3 - 15 * s**4 + 6 * s**5)
    lead = 0.0
    if scenario.thread is not None:
        hand = 1.0 if scenario.thread.hand == "right" else -1.0
        lead = hand * scenario.pitch_m / (2 * math.pi)
    T0 = scenario.T_base_grasp()
    axis = scenario.T_base_object()[:3, 2]
    out = np.tile(np.eye(4), (t.size, 1, 1))
    for i, a in enumerate(phi):
        R = Rotation.from_rotvec(axis * a).as_matrix()
        out[i, :3, :3] = R @ T0[:3, :3]
        out[i, :3, 3] = T0[:3, 3] + axis * lead * a
    return t, out


# ---------------------------------------------------------------------------------------------
# Execution
# ---------------------------------------------------------------------------------------------
def _part_radius(scenario: Scenario) -> float:
    """Largest radius of the gripped part about the axis (what the open pads must clear)."""
    kind = scenario.object.kind
    if kind == "bolt":
        return catalog.BOLTS[scenario.object.size].across_flats / math.sqrt(3.0)
    if kind == "bottle_cap":
        return catalog.CAP_DIAMETER_M / 2.0
    tx, ty, _ = catalog.FAUCET_TAB_SIZE_M
    return 0.5 * math.hypot(tx, ty)


def _lead(scenario: Scenario) -> float:
    if scenario.thread is None:
        return 0.0
    hand = 1.0 if scenario.thread.hand == "right" else -1.0
    return hand * scenario.pitch_m / (2 * math.pi)


def _min_jerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _axis_path(
    kin: AxisKinematics, h0: float, h1: float, psi0: float, psi1: float, max_speed: np.ndarray
) -> JointPath:
    """Joint path moving the TCP along the axis (``h``) while A7 turns (``psi``), min-jerk."""
    T = max(
        1.875 * abs(h1 - h0) / AXIS_SPEED_M_S,
        1.875 * abs(psi1 - psi0) / (WRIST_SPEED_FRACTION * float(max_speed[6])),
        0.2,
    )
    s = np.linspace(0.0, 1.0, max(int(T * 60), 20))
    b = _min_jerk(s)
    q = np.array([kin.q(h0 + (h1 - h0) * x, psi0 + (psi1 - psi0) * x) for x in b])
    return JointPath(s * T, q)


def _follow(run: Runner, path: JointPath, hold_s: float = 0.0, steps: int | None = None) -> None:
    """Follow ``path`` then hold its end: ``steps`` steps (default: its duration + ``hold_s``)."""
    n = math.ceil((path.duration + hold_s) / run.dt) if steps is None else steps
    Q, V = path.dense(run.dt, n)
    Q, V = Q.tolist(), V.tolist()
    for i in range(n):
        run.command_arm(Q[i], V[i])
        run.step()


def _trimmed_approach(
    path: JointPath, dt: float, sample_every: int
) -> tuple[JointPath, float, int]:
    """The approach without its still tail, and how many steps to follow it (``_follow`` args).

    The measurement samples (every ``sample_every`` steps, which feed the twist's slip
    correction) and the close's stall checks (every ``CLOSE_CHECK_EVERY``) run on the global
    step count, so the later phases depend on the approach's step count modulo both. The
    number of skipped steps is therefore rounded down to a multiple of their lcm (at most a
    few ms more of holding the end). Seen on the seven scenarios: the arm's state after the
    settle matches the untrimmed run's to ~1e-11 rad, all figures are bit-identical on six,
    and the bottle cap's two-grip twist amplifies that round-off to 0.04 deg of turn.
    """
    full = math.ceil(path.duration / dt)
    short = trim_still_tail(path, APPROACH_TAIL_RAD)
    n = math.ceil(short.duration / dt)
    n += (full - n) % math.lcm(sample_every, CLOSE_CHECK_EVERY)
    return short, 0.0, min(n, full)


def _hold(run: Runner, q: np.ndarray, seconds: float) -> None:
    # A motor target persists until changed: command once, then step.
    run.command_arm(q, np.zeros(7))
    for _ in range(round(seconds / run.dt)):
        run.step()


def _close(run: Runner, scenario: Scenario, q_hold: np.ndarray) -> float:
    """Close slowly until both pads touch and stall, then squeeze; returns the pad force [N]."""
    F = scenario.grasp.force_n
    zero = np.zeros(7)
    run.command_fingers_velocity(-scenario.grasp.close_speed_m_s, F)
    run.command_arm(q_hold, zero)  # held (the target persists until changed)
    stalled = 0
    for _ in range(int(CLOSE_TIMEOUT_S / run.dt)):
        run.step()
        if run.world.steps % CLOSE_CHECK_EVERY:
            continue
        left, right = run.pad_forces()
        fingers = run.r.fingers
        v = [s[1] for s in pb.getJointStates(run.r.body, fingers, physicsClientId=run.c)]
        stalled = stalled + 1 if left > 0 and right > 0 and max(abs(x) for x in v) < 1e-3 else 0
        if stalled >= 3:
            break
    run.command_fingers_velocity(SQUEEZE_VELOCITY_M_S, F)
    forces = []
    n = int(SQUEEZE_S / run.dt)
    for i in range(n):
        run.step()
        if i >= n // 2:
            forces.append(0.5 * sum(run.pad_forces()))
    return float(np.mean(forces))


def _open(run: Runner, q_hold: np.ndarray, half_open: float, force: float) -> None:
    run.refresh_pad_contacts()
    run.command_fingers_position(half_open, force, FINGER_OPEN_SPEED_M_S)
    _hold(run, q_hold, RELEASE_S)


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

    ``ik`` is a shadow-client IK service (one is made and closed here if not given);
    ``bench=True`` also times a bare ``stepSimulation`` loop per phase (bench/execute.py). A twist
    the plan-time A7 check rejects is not executed: the figures carry the reasons
    (``executed=False``) and the verdict fails, as an infeasible plan should (DESIGN.md 3).
    """
    own_ik = ik is None
    ik = ik if ik is not None else IKSolver()
    try:
        return _execute(scenario, world, plan, ik, sample_every, bench)
    finally:
        if own_ik:
            ik.close()


def _execute(
    scenario: Scenario,
    world: World,
    plan: ExecutionPlan,
    ik: IKSolver,
    sample_every: int,
    bench: bool,
) -> Execution:
    r = world.robot
    q_path = np.asarray(plan.approach_q, dtype=float)
    profile = profile_from_curve(scenario, plan.twist_t, plan.twist_T)
    # A7 speed: slow the profile down uniformly if it asks for more than the wrist allows.
    rate = np.max(np.abs(np.diff(profile.angle)) / np.diff(profile.t))
    limit = WRIST_SPEED_FRACTION * float(r.max_speed[6])
    if rate > limit:
        profile = TwistProfile(
            profile.t * rate / limit, profile.angle, profile.off_axis_m, profile.tilt_rad
        )
    wall0 = time.perf_counter()
    theta0 = world.object_angle()
    twist_plan, kin = plan_twist(
        scenario, ik, profile, q_path[-1], object_angle=theta0, allow_regrasp=plan.allow_regrasp
    )
    plan_failures = list(twist_plan.reasons)
    plan_wall = time.perf_counter() - wall0
    if scenario.object.kind == "faucet":
        stop = scenario.object.end_stop_deg
        if abs(math.degrees(profile.total)) > stop:
            plan_failures.append(
                f"the twist commands {abs(math.degrees(profile.total)):.1f} deg, past the "
                f"faucet's {stop:.1f} deg end stop"
            )

    # -- set-up (kinematic, before the first step) ---------------------------------------------
    half_open = min(_part_radius(scenario) + PAD_GAP_M, r.finger_stroke)
    r.set_arm(q_path[0])
    for j in r.fingers:
        pb.resetJointState(r.body, j, half_open, 0.0, physicsClientId=world.client)
    world.set_solver_iterations(FREE_SOLVER_ITERATIONS)
    run = Runner(world, sample_every=sample_every, bench=bench)
    iters: dict[str, int] = {}
    run.command_fingers_position(half_open, r.finger_force, FINGER_OPEN_SPEED_M_S)
    y0, _ = r.tcp_pose()
    goal = (
        np.asarray(plan.approach_goal, dtype=float)
        if plan.approach_goal is not None
        else scenario.T_base_pregrasp()[:3, 3]
    )

    def begin(phase: str, iterations: int) -> None:
        if world.solver_iterations != iterations:
            world.set_solver_iterations(iterations)
        iters[phase] = iterations
        run.begin(phase)

    if not twist_plan.feasible:
        return _not_executed(scenario, world, run, twist_plan, profile, plan_failures)

    # -- approach + settle ---------------------------------------------------------------------
    begin("approach", FREE_SOLVER_ITERATIONS)
    path = retime(plan.approach_t, q_path, r.max_speed, APPROACH_SPEED_FRACTION)
    _follow(run, *_trimmed_approach(path, run.dt, sample_every))
    begin("settle", FREE_SOLVER_ITERATIONS)
    run.command_arm(q_path[-1], np.zeros(7))
    still = 0
    for _ in range(int(SETTLE_MAX_S / run.dt)):
        states = run.step()
        still = still + 1 if max(abs(x[1]) for x in states) < SETTLE_SPEED else 0
        if still * run.dt >= SETTLE_HOLD_S:
            break
    y_end, _ = r.tcp_pose()
    end_error_m = float(np.linalg.norm(goal - y_end))
    end_error_pct = 100.0 * end_error_m / float(np.linalg.norm(goal - y0))

    # -- grasp, twist, regrasps ----------------------------------------------------------------
    lead = _lead(scenario)
    h_pre = scenario.task.pregrasp_height_m
    psi = kin.psi_ref
    grip_forces: list[float] = []
    for i, seg in enumerate(twist_plan.segments):
        adv = world.object_advance()
        if i == 0:
            begin("descend", FREE_SOLVER_ITERATIONS)
            _follow(run, _axis_path(kin, h_pre, adv, psi, seg.psi0, r.max_speed))
        psi = seg.psi0
        q_grip = kin.q(adv, psi)
        begin("close" if i == 0 else "regrip", CONTACT_SOLVER_ITERATIONS)
        grip_forces.append(_close(run, scenario, q_grip))
        run.start_grip()
        begin("twist", CONTACT_SOLVER_ITERATIONS)
        adv_grip = world.object_advance()
        a0 = profile.at(seg.t0)
        # A regrasp cuts the profile where the wrist is moving: such a segment is re-timed by
        # a minimum-jerk time warp so it starts and stops at rest (angles in the learned order,
        # never faster than the learned peak rate).
        span = seg.t1 - seg.t0
        warp = len(twist_plan.segments) > 1
        duration = WARP_STRETCH * span if warp else span
        n = math.ceil(duration / run.dt)
        q_prev = q_grip
        slip = 0.0
        for k in range(n + 1):
            s = min((k + 1) * run.dt / duration, 1.0)
            tau = seg.t0 + span * (float(_min_jerk(np.array(s))) if warp else s)
            turn = profile.at(tau) - a0
            if run.grip is not None and k % sample_every == 0:
                g = run.grip
                slip = (g.psi - g.psi0) - (world.object_angle() - g.theta0)
            q_cmd = kin.q(adv_grip + lead * (turn - slip), psi + turn)
            run.command_arm(q_cmd, (q_cmd - q_prev) / run.dt)
            q_prev = q_cmd
            run.step()
        psi = psi + (seg.angle1 - seg.angle0)
        _hold(run, q_prev, 0.05)
        run.end_grip()
        begin("release", CONTACT_SOLVER_ITERATIONS)
        _open(run, q_prev, half_open, r.finger_force)
        if seg.turn_back_rad != 0.0:
            begin("turn_back", CONTACT_SOLVER_ITERATIONS)
            adv = world.object_advance()
            _follow(run, _axis_path(kin, adv, adv, psi, psi - seg.turn_back_rad, r.max_speed))
            psi -= seg.turn_back_rad
    theta_release = world.object_angle()
    begin("retract", CONTACT_SOLVER_ITERATIONS)
    adv = world.object_advance()
    _follow(run, _axis_path(kin, adv, adv + h_pre, psi, psi, r.max_speed), hold_s=0.1)
    run.finish()

    theta_end = world.object_angle()
    figures = _figures(
        scenario,
        world,
        run,
        twist_plan,
        plan_failures,
        executed=True,
        turned=theta_end - run.theta_start,
        advance=world.object_advance() - run.adv_start,
        grip_force=min(grip_forces),
        end_error_pct=end_error_pct,
        end_error_m=end_error_m,
        release_disturbance=abs(theta_end - theta_release),
    )
    return Execution(
        figures=figures,
        trace=run.trace(),
        twist_plan=twist_plan,
        profile=profile,
        wall_s=dict(run.phase_wall),
        steps=dict(run.phase_steps),
        solver_iterations=iters,
        physics_wall_s=dict(run.physics_wall),
        bare_wall_s=dict(run.bare_wall),
        replay_wall_s=dict(run.replay_wall),
        plan_wall_s=plan_wall,
    )


def _figures(
    scenario: Scenario,
    world: World,
    run: Runner,
    twist_plan: TwistPlanResult,
    plan_failures: list[str],
    *,
    executed: bool,
    turned: float,
    advance: float,
    grip_force: float,
    end_error_pct: float,
    end_error_m: float,
    release_disturbance: float,
) -> ExecutionFigures:
    r = world.robot
    deg = [float(x) for x in np.degrees(r.max_speed)]
    return ExecutionFigures(
        executed=executed,
        plan_failures=tuple(plan_failures),
        target_angle_deg=float(scenario.task.turn_deg),
        turned_angle_deg=math.degrees(turned) * scenario.turn_sign,
        axial_advance_mm=advance * 1000.0,
        expected_advance_mm=scenario.expected_advance_m * 1000.0,
        slip_deg=math.degrees(run.slip_total),
        regrasps=twist_plan.regrasps if executed else 0,
        grip_force_commanded_n=float(scenario.grasp.force_n),
        grip_force_reached_n=grip_force,
        thread_coupling_error_mm=run.coupling_error * 1000.0,
        executed_end_error_pct=end_error_pct,
        executed_end_error_m=end_error_m,
        executed_min_clearance_m=min(run.clearance.values(), default=math.inf),
        clearance_by_obstacle_m=dict(run.clearance),
        obstacle_contact=bool(run.contacts),
        obstacle_contacts=tuple(sorted(run.contacts)),
        end_stop_passed=run.end_stop,
        max_object_angle_deg=math.degrees(run.max_abs_angle),
        release_disturbance_deg=math.degrees(release_disturbance),
        peak_joint_torque_nm=tuple(float(x) for x in run.peak_torque),
        max_joint_torque_nm=tuple(float(x) for x in r.max_torque),
        peak_joint_speed_deg_s=tuple(float(x) for x in np.degrees(run.peak_speed)),
        max_joint_speed_deg_s=tuple(deg),
        joint_min_deg=tuple(float(x) for x in np.degrees(run.q_min)),
        joint_max_deg=tuple(float(x) for x in np.degrees(run.q_max)),
        joint_lower_deg=tuple(float(x) for x in np.degrees(r.lower)),
        joint_upper_deg=tuple(float(x) for x in np.degrees(r.upper)),
        phase_sim_time_s=dict(run.phase_time),
    )


def _not_executed(
    scenario: Scenario,
    world: World,
    run: Runner,
    twist_plan: TwistPlanResult,
    profile: TwistProfile,
    plan_failures: list[str],
) -> Execution:
    nan = math.nan
    run.q_min[:] = np.nan
    run.q_max[:] = np.nan
    figures = _figures(
        scenario,
        world,
        run,
        twist_plan,
        plan_failures,
        executed=False,
        turned=0.0,
        advance=0.0,
        grip_force=nan,
        end_error_pct=nan,
        end_error_m=nan,
        release_disturbance=0.0,
    )
    return Execution(figures, run.trace(), twist_plan, profile)
