"""One function per execution phase, in the order ``lab.measurements.PHASES`` lists them.

Each phase starts itself on the runner (its label and contact solver iterations, at least 200
while the pads touch the part) and leaves the arm holding its last command. The phases only
command and step through :class:`lab.sim.runner.Runner`; they never call PyBullet.
"""

from __future__ import annotations

import math

import numpy as np

from lab.check.twist import WRIST_SPEED_FRACTION, AxisKinematics, Segment, TwistProfile
from lab.execution.paths import JointPath, min_jerk, retime, trim_still_tail
from lab.execution.tightening_stop import TighteningMonitor
from lab.scenario import Scenario
from lab.sim.runner import Runner

#: Peak joint speed of the retimed approach, as a fraction of each data-sheet limit; the axis
#: moves (descent, turn-back, retract) are slowed to it where they would exceed it.
APPROACH_SPEED_FRACTION = 0.8
#: The approach path ends where all its remaining motion is within this of its end [rad]
#: (per joint; the DMP's settle tail). The followed path then deviates from the checked one
#: by at most this (≈ 3e-5 m at the TCP for a 1.3 m arm), and the settle hold that follows
#: commands the same last configuration as before.
APPROACH_TAIL_RAD = 1e-5
#: Peak TCP speed along the object axis of the descent, turn-back and retract moves [m/s].
AXIS_SPEED_M_S = 0.1
#: Contact solver iterations while the pads touch the object, and in free motion.
CONTACT_SOLVER_ITERATIONS = 200
FREE_SOLVER_ITERATIONS = 50
#: Settling: the arm counts as at rest below this joint speed [rad/s] held for SETTLE_HOLD_S.
SETTLE_SPEED = 2e-4
SETTLE_HOLD_S = 0.1
SETTLE_MAX_S = 1.5
#: Closing: the slow phase ends when both pads touch and the fingers stall; the squeeze phase
#: runs the motors at a velocity they cannot reach so they saturate at the commanded force.
CLOSE_TIMEOUT_S = 1.5
#: The close checks the pads for a stall every this many (world) steps.
CLOSE_CHECK_EVERY = 4
SQUEEZE_VELOCITY_M_S = -1.0
SQUEEZE_S = 0.25
FINGER_OPEN_SPEED_M_S = 0.1
RELEASE_S = 0.35
#: Hold at the end of each gripped stroke before the slip account closes [s].
STROKE_HOLD_S = 0.05
#: Time stretch of a regrasp segment's min-jerk warp (1.875 = min-jerk peak rate).
WARP_STRETCH = 1.875


# -- motion helpers ----------------------------------------------------------------------------
def follow(run: Runner, path: JointPath, hold_s: float = 0.0, steps: int | None = None) -> None:
    """Follow ``path`` then hold its end: ``steps`` steps (default: its duration + ``hold_s``)."""
    n = math.ceil((path.duration + hold_s) / run.dt) if steps is None else steps
    Q, V = path.dense(run.dt, n)
    Q, V = Q.tolist(), V.tolist()
    for i in range(n):
        run.command_arm(Q[i], V[i])
        run.step()


def hold(run: Runner, q: np.ndarray, seconds: float) -> None:
    """Hold the arm at ``q`` (7,) rad for ``seconds`` (a motor target persists until changed)."""
    run.command_arm(q, np.zeros(7))
    for _ in range(round(seconds / run.dt)):
        run.step()


def axis_path(
    kin: AxisKinematics, h0: float, h1: float, psi0: float, psi1: float, max_speed: np.ndarray
) -> JointPath:
    """Joint path moving the TCP along the axis (``h``) while A7 turns (``psi``), min-jerk."""
    T = max(
        1.875 * abs(h1 - h0) / AXIS_SPEED_M_S,
        1.875 * abs(psi1 - psi0) / (WRIST_SPEED_FRACTION * float(max_speed[6])),
        0.2,
    )
    s = np.linspace(0.0, 1.0, max(int(T * 60), 20))
    b = min_jerk(s)
    q = np.array([kin.q(h0 + (h1 - h0) * x, psi0 + (psi1 - psi0) * x) for x in b])
    return JointPath(s * T, q)


def axis_move(
    kin: AxisKinematics, h0: float, h1: float, psi0: float, psi1: float, max_speed: np.ndarray
) -> tuple[JointPath, float]:
    """:func:`axis_path`, slowed down uniformly (never sped up) by the one retiming rule of
    :func:`lab.execution.paths.retime` where a joint would exceed ``APPROACH_SPEED_FRACTION``
    of its data-sheet speed or the acceleration bound; and that time factor (1.0: as timed).

    The TCP speed bound alone does not bound the joints: near a stretched or folded posture
    (a tilted axis, a low fixture) a few cm/s along the axis can ask a wrist joint for more.
    """
    path = axis_path(kin, h0, h1, psi0, psi1, max_speed)
    slowed = retime(path.t, path.q, max_speed, APPROACH_SPEED_FRACTION, slow_only=True)
    return slowed, slowed.duration / path.duration


def trimmed_approach(path: JointPath, dt: float, sample_every: int) -> tuple[JointPath, int]:
    """The approach without its still tail, and how many steps to follow it.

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
    return short, min(n, full)


# -- the phases --------------------------------------------------------------------------------
def approach(run: Runner, t: np.ndarray, q: np.ndarray) -> float:
    """The checked joint path ``t (n,)`` s, ``q (n,7)`` rad, retimed inside the data sheet;
    returns the time scale of the retiming (executed / planned duration)."""
    run.begin("approach", FREE_SOLVER_ITERATIONS)
    path = retime(t, q, run.r.max_speed, APPROACH_SPEED_FRACTION)
    short, steps = trimmed_approach(path, run.dt, run.sample_every)
    follow(run, short, steps=steps)
    return path.duration / float(t[-1] - t[0])


def settle(run: Runner, q_end: np.ndarray) -> None:
    """Hold the approach's last configuration until the arm has come to rest."""
    run.begin("settle", FREE_SOLVER_ITERATIONS)
    run.command_arm(q_end, np.zeros(7))
    still = 0
    for _ in range(int(SETTLE_MAX_S / run.dt)):
        states = run.step()
        still = still + 1 if max(abs(x[1]) for x in states) < SETTLE_SPEED else 0
        if still * run.dt >= SETTLE_HOLD_S:
            break


def descend(
    run: Runner, kin: AxisKinematics, h_pre: float, h_to: float, psi_from: float, psi_to: float
) -> float:
    """Straight down the axis from the pre-grasp height ``h_pre`` to ``h_to`` m, the wrist
    turning to the grip yaw (hex flats to the pads); returns the retiming factor."""
    run.begin("descend", FREE_SOLVER_ITERATIONS)
    path, scale = axis_move(kin, h_pre, h_to, psi_from, psi_to, run.r.max_speed)
    follow(run, path)
    return scale


def close(run: Runner, scenario: Scenario, q_hold: np.ndarray, phase: str = "close") -> float:
    """Close slowly until both pads touch and stall, then squeeze; returns the pad force [N]."""
    run.begin(phase, CONTACT_SOLVER_ITERATIONS)
    F = scenario.grasp.force_n
    run.command_fingers_velocity(-scenario.grasp.close_speed_m_s, F)
    run.command_arm(q_hold, np.zeros(7))  # held (the target persists until changed)
    stalled = 0
    for _ in range(int(CLOSE_TIMEOUT_S / run.dt)):
        run.step()
        if run.world.steps % CLOSE_CHECK_EVERY:
            continue
        left, right = run.pad_forces()
        v = run.finger_speeds()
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


def twist(
    run: Runner,
    kin: AxisKinematics,
    profile: TwistProfile,
    seg: Segment,
    *,
    warp: bool,
    lead: float,
    psi: float,
    q_grip: np.ndarray,
    monitor: TighteningMonitor | None = None,
) -> tuple[np.ndarray, float]:
    """One gripped stroke: A7 follows the profile over ``seg``, A1..A6 the thread's advance.

    The advance is predicted from the commanded angle corrected by the measured slip, so the
    pads do not fight the thread. With ``warp`` (a regrasp cuts the profile where the wrist is
    moving) the stroke is re-timed by a minimum-jerk time warp so it starts and stops at rest
    (angles in the learned order, never faster than the learned peak rate). Returns the last
    commanded joints (7,) rad, held for ``STROKE_HOLD_S``, and the yaw [rad] they command.
    A ``monitor`` (a tightening) reads A7's torque every control step and may stop the stroke
    there; the arm then holds that step's command. It also keeps the followed advance at the
    seat, where the head rests on the face.
    """
    seated = None if monitor is None else monitor.solver_iterations
    run.begin("twist", seated or CONTACT_SOLVER_ITERATIONS)
    world, every = run.world, run.sample_every
    adv_grip = world.object_advance()
    a0 = profile.at(seg.t0)
    span = seg.t1 - seg.t0
    duration = WARP_STRETCH * span if warp else span
    n = math.ceil(duration / run.dt)
    q_prev = q_grip
    slip = turn = 0.0
    for k in range(n + 1):
        s = min((k + 1) * run.dt / duration, 1.0)
        tau = seg.t0 + span * (float(min_jerk(np.array(s))) if warp else s)
        turn = profile.at(tau) - a0
        if run.grip is not None and k % every == 0:
            g = run.grip
            slip = (g.psi - g.psi0) - (world.object_angle() - g.theta0)
        adv = adv_grip + lead * (turn - slip)
        if monitor is not None:
            adv = monitor.limit_advance(adv)
        q_cmd = kin.q(adv, psi + turn)
        run.command_arm(q_cmd, (q_cmd - q_prev) / run.dt)
        q_prev = q_cmd
        states = run.step()
        if monitor is not None and monitor.observe(states, world.thread):
            break
    hold(run, q_prev, STROKE_HOLD_S)
    return q_prev, psi + turn


def release(run: Runner, q_hold: np.ndarray, opening: float) -> None:
    """Open both fingers to ``opening`` m each while the arm holds ``q_hold``."""
    run.begin("release", CONTACT_SOLVER_ITERATIONS)
    run.refresh_pad_contacts()
    run.command_fingers_position(opening, run.r.finger_force, FINGER_OPEN_SPEED_M_S)
    hold(run, q_hold, RELEASE_S)


def turn_back(run: Runner, kin: AxisKinematics, psi: float, back: float) -> tuple[float, float]:
    """Open, turn the wrist back by ``back`` rad for the next grip; returns the new yaw and
    the retiming factor."""
    run.begin("turn_back", CONTACT_SOLVER_ITERATIONS)
    adv = run.world.object_advance()
    path, scale = axis_move(kin, adv, adv, psi, psi - back, run.r.max_speed)
    follow(run, path)
    return psi - back, scale


def retract(run: Runner, kin: AxisKinematics, h_pre: float, psi: float) -> float:
    """Straight up the axis by the pre-grasp height ``h_pre`` m, then a short hold; returns
    the retiming factor."""
    run.begin("retract", CONTACT_SOLVER_ITERATIONS)
    adv = run.world.object_advance()
    path, scale = axis_move(kin, adv, adv + h_pre, psi, psi, run.r.max_speed)
    follow(run, path, hold_s=0.1)
    return scale
