"""The physics loop of an execution: commands, one step, and what is measured on the way.

The executor (``lab.execution``) decides what to command in which phase; this is the only
place that sends its motor commands to PyBullet and reads the states back.

Measured every step (cheap, one ``getJointStates`` call): joint positions, speeds and applied
motor torques, for the peaks the verdict compares with the data sheet. Measured every
``sample_every`` steps: the trace sample, TCP pose, object angle and advance, slip, grip force
from the pad contacts, clearance to every obstacle (``getClosestPoints``), obstacle contacts,
the thread's coupling error and the end stop.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from itertools import chain
from operator import itemgetter

import numpy as np
import pybullet as pb

from lab.measurements import PHASES, Trace
from lab.models.grasp import tcp_yaw_in_object
from lab.sim.world import World

#: Arm position-motor gains (velocity motor: v* = kp (q_t - q)/dt + kd (v_t - v)); 0.3 tracks a
#: feed-forward path to ~0.02° at data-sheet speeds without ringing against contacts.
ARM_POSITION_GAIN = 0.3
ARM_VELOCITY_GAIN = 1.0
#: Position gains of A1..A6 while the gripped part turns (A7, which turns it, keeps
#: ``ARM_POSITION_GAIN``). The part is held on its axis by the thread's stiff joints and the
#: arm by its own motors: with 0.3 on every joint, a few µm between the arm's target and the
#: part's real axis ask for correcting speeds of the order of the advance itself, the two fight
#: through the pads and A6 (or A4 on a tilted fixture) saturates. A compliant arm around a
#: stiff turning joint is how a torque-sensing arm screws in impedance mode; the velocity
#: feed-forward carries the motion. Measured over seeds 1-10 of the 720 deg M24, the tilted
#: M20, the steel M24 and the cap: 0.01 and 0.03 let the pads creep past the 2 deg allowance
#: on the 720 deg bolt (2.3 deg), 0.1 passes all 40 with A6 at most 25 N m (40 = saturated at
#: 0.3 on the tilted M20). A softer arm is not the cure for a slipping cap on a tilted fixture:
#: 0.05 still let the free-yaw cap tilted 20 deg slip 2.4-2.6 deg in 4 of 5 seeds; the creep
#: was the contacts' (``ROUND_PART_REFRESH_DEG``, lab.sim.world friction anchors).
TWIST_COMPLIANT_GAIN = 0.1
#: While a round part (an implicit cylinder: no SAT polygon) is gripped, its pad contacts are
#: rebuilt each time it has turned this far [deg] since the last rebuild. GJK adds one point
#: per step and Bullet's persistent manifold keeps every cached point's world normal while
#: pads and part turn together: stale normals, up to 90 deg off the pad axis, then lock the
#: cap against the pads (seen: 46 N on a pad commanded 20 N, 1.0 N m held against a Coulomb
#: bound of 0.50 N m). A normal goes stale by the angle turned, so the rebuild goes by angle:
#: loaded normals stay within 1.7 deg of the pad axis and the cap holds its bound. Every
#: rebuild also starts the contacts' friction afresh, and rebuilding on a step count (every 8
#: steps) did so hundreds of times while the wrist crept through the slow start and end of a
#: stroke: the cap ran 0.3-0.6 deg ahead of the hand in every grip (3 deg over a 1080 deg cap
#: turn in five grips); by angle it turns its stroke within 0.01 deg.
ROUND_PART_REFRESH_DEG = 1.5
_ROUND_PART_REFRESH_RAD = math.radians(ROUND_PART_REFRESH_DEG)
#: Clearance queries look this far [m]; farther counts as this value.
CLEARANCE_RANGE_M = 0.5
#: Joint states buffered before they are folded into the peaks.
REDUCE_BLOCK = 512
#: Position, velocity and applied torque of one ``getJointStates`` entry.
_QVT = itemgetter(0, 1, 3)
TRACE_KEYS = (
    "sim_time",
    "q",
    "fingers",
    "tcp_pos",
    "tcp_xyzw",
    "object_angle",
    "object_advance",
    "slip",
    "joint_torque",
    "grip_force",
    "clearance",
    "phase",
)


@dataclass
class GripState:
    """Slip bookkeeping of one gripped phase (angles unwrapped, rad)."""

    psi0: float
    theta0: float
    last_psi: float
    psi: float
    peak_abs_slip: float = 0.0


@dataclass
class Runner:
    """Steps a :class:`World` and keeps every measurement of the execution."""

    world: World
    sample_every: int = 8
    t: float = 0.0
    phase: str = "approach"
    grip: GripState | None = None
    peak_torque: np.ndarray = field(default_factory=lambda: np.zeros(7))
    peak_speed: np.ndarray = field(default_factory=lambda: np.zeros(7))
    q_min: np.ndarray = field(default_factory=lambda: np.full(7, np.inf))
    q_max: np.ndarray = field(default_factory=lambda: np.full(7, -np.inf))
    clearance: dict[str, float] = field(default_factory=dict)
    contacts: set[str] = field(default_factory=set)
    coupling_error: float = 0.0
    end_stop: bool = False
    max_abs_angle: float = 0.0
    #: The largest peak |slip| of any one grip [rad] (each grip is judged on its own).
    slip_worst: float = 0.0
    phase_time: dict[str, float] = field(default_factory=dict)
    phase_wall: dict[str, float] = field(default_factory=dict)
    phase_steps: dict[str, int] = field(default_factory=dict)
    #: Wall time inside ``World.step`` per phase, and (``bench=True``) of a bare
    #: ``stepSimulation`` loop of the same steps from the phase's start state.
    physics_wall: dict[str, float] = field(default_factory=dict)
    bare_wall: dict[str, float] = field(default_factory=dict)
    bench: bool = False
    replay_wall: dict[str, float] = field(default_factory=dict)
    #: Contact solver iterations each phase ran with.
    solver_iterations: dict[str, int] = field(default_factory=dict)
    _log: list = field(default_factory=list)
    _k: int = 0
    _physics: float = 0.0
    _raw: list = field(default_factory=list)
    _arm_cmd: tuple = (None, None)
    _refreshed_at: float = 0.0
    _nearest_link: dict[int, int | None] = field(default_factory=dict)
    _rows: dict[str, list] = field(default_factory=dict)

    def __post_init__(self) -> None:
        w = self.world
        self.c = w.client
        self.r = w.robot
        self.T_obj = w.scenario.T_base_object()
        self.dt = w.dt
        self.kp = [ARM_POSITION_GAIN] * 7
        self.kd = [ARM_VELOCITY_GAIN] * 7
        self.forces = self.r.max_torque.tolist()
        self.clearance = {name: math.inf for name in w.obstacles}
        self._obstacle_names = {b: n for n, b in w.obstacles.items()}
        self._rows = {k: [] for k in TRACE_KEYS}
        self.theta_start = w.object_angle()
        self.adv_start = w.object_advance()
        self._wall0 = time.perf_counter()

    # -- commands -----------------------------------------------------------------------------
    def command_arm(self, q: np.ndarray | list, v: np.ndarray | list) -> None:
        """Position motors at the data-sheet torque limits, with velocity feed-forward.

        ``q``, ``v`` (7,) rad, rad/s (arrays or lists). A motor target persists until it is
        changed, so a command equal to the last one (a hold) is not sent again.
        """
        ql = q.tolist() if isinstance(q, np.ndarray) else q
        vl = v.tolist() if isinstance(v, np.ndarray) else v
        if ql == self._arm_cmd[0] and vl == self._arm_cmd[1]:
            return
        self._arm_cmd = (ql, vl)
        if self.bench:
            self._log.append((self.world.steps, "arm", (ql, vl)))
        self.command_arm_raw(ql, vl)

    def command_arm_raw(self, q: list, v: list) -> None:
        """The arm command without bookkeeping (bench loops); ``q``, ``v`` lists of 7."""
        pb.setJointMotorControlArray(
            self.r.body,
            self.r.arm,
            pb.POSITION_CONTROL,
            targetPositions=q,
            targetVelocities=v,
            forces=self.forces,
            positionGains=self.kp,
            velocityGains=self.kd,
            physicsClientId=self.c,
        )

    def command_fingers_velocity(self, v: float, force: float) -> None:
        """Both fingers (URDF ``<mimic>`` is ignored): velocity motor capped at ``force`` N."""
        if self.bench:
            self._log.append((self.world.steps, "fv", (v, force)))
        pb.setJointMotorControlArray(
            self.r.body,
            self.r.fingers,
            pb.VELOCITY_CONTROL,
            targetVelocities=[v, v],
            forces=[force, force],
            physicsClientId=self.c,
        )

    def command_fingers_position(self, q: float, force: float, speed: float) -> None:
        """Both fingers to opening ``q`` m each, at most ``speed`` m/s (the 2F-85 range)."""
        if self.bench:
            self._log.append((self.world.steps, "fp", (q, force, speed)))
        for j in self.r.fingers:
            pb.setJointMotorControl2(
                self.r.body,
                j,
                pb.POSITION_CONTROL,
                targetPosition=q,
                force=force,
                maxVelocity=speed,
                positionGain=0.2,
                physicsClientId=self.c,
            )

    def finger_speeds(self) -> list[float]:
        """Current speed of each finger joint [m/s]."""
        states = pb.getJointStates(self.r.body, self.r.fingers, physicsClientId=self.c)
        return [s[1] for s in states]

    # -- stepping ------------------------------------------------------------------------------
    def begin(self, phase: str, solver_iterations: int | None = None) -> None:
        """Start ``phase`` (a ``PHASES`` label), with that many solver iterations if given.

        The previous phase is closed first, so a bench replay of it runs at its own setting.
        """
        self._close_phase()
        if solver_iterations is not None:
            if self.world.solver_iterations != solver_iterations:
                self.world.set_solver_iterations(solver_iterations)
            self.solver_iterations[phase] = solver_iterations
        self._arm_cmd = (None, None)  # each phase sends its first arm command (bench replay)
        twist = phase == "twist"
        self.kp = [TWIST_COMPLIANT_GAIN if twist else ARM_POSITION_GAIN] * 6 + [ARM_POSITION_GAIN]
        self.phase = phase
        self._phase_t0 = self.t
        self._phase_w0 = time.perf_counter()
        self._phase_n0 = self.world.steps
        self._physics = 0.0
        if self.bench:
            self._bench_q = self.r.arm_q()
            self._bench_state = pb.saveState(physicsClientId=self.c)
            self._bench_thread = dict(vars(self.world.thread))
            self._log = []

    def _reduce(self) -> None:
        """Fold the buffered joint states into the peaks (speed, torque) and the joint range."""
        raw = self._raw
        if raw:
            n = len(raw)
            b = np.fromiter(
                chain.from_iterable(chain.from_iterable(map(_QVT, s) for s in raw)),
                dtype=float,
                count=21 * n,
            ).reshape(n, 21)
            np.maximum(self.peak_torque, np.abs(b[:, 2::3]).max(axis=0), out=self.peak_torque)
            np.maximum(self.peak_speed, np.abs(b[:, 1::3]).max(axis=0), out=self.peak_speed)
            np.minimum(self.q_min, b[:, 0::3].min(axis=0), out=self.q_min)
            np.maximum(self.q_max, b[:, 0::3].max(axis=0), out=self.q_max)
            raw.clear()

    def _close_phase(self) -> None:
        if hasattr(self, "_phase_t0"):
            p = self.phase
            self.phase_time[p] = self.phase_time.get(p, 0.0) + self.t - self._phase_t0
            self.phase_wall[p] = self.phase_wall.get(p, 0.0) + time.perf_counter() - self._phase_w0
            n = self.world.steps - self._phase_n0
            self.phase_steps[p] = self.phase_steps.get(p, 0) + n
            self.physics_wall[p] = self.physics_wall.get(p, 0.0) + self._physics
            if self.bench:
                self.bare_wall[p] = self.bare_wall.get(p, 0.0) + self._bare_loop(n)

    def _bare_loop(self, n: int) -> float:
        """Bench only: time ``n`` steps of the phase twice from its start state, then go on.

        Bare: ``stepSimulation`` alone, arm held (contacts settle and the solver may stop
        early, so this is a lower bound). Replay (``replay_wall``): the same motor commands
        replayed from a list, ``World.step`` (thread coupling + ``stepSimulation``) and nothing
        else, i.e. the same motion without our control and measurement code.
        """
        end = pb.saveState(physicsClientId=self.c)
        thread = self.world.thread
        saved = dict(vars(thread))
        pb.restoreState(self._bench_state, physicsClientId=self.c)
        self.command_arm_raw(self._bench_q.tolist(), [0.0] * 7)
        t0 = time.perf_counter()
        for _ in range(n):
            pb.stepSimulation(physicsClientId=self.c)
        bare = time.perf_counter() - t0
        pb.restoreState(self._bench_state, physicsClientId=self.c)
        vars(thread).update(self._bench_thread)
        log = self._log
        self._log = []
        events: dict[int, list] = {}
        for k, kind, args in log:
            events.setdefault(k - self._phase_n0, []).append((kind, args))
        self.bench = False
        t0 = time.perf_counter()
        for i in range(n):
            for kind, args in events.get(i, ()):
                if kind == "arm":
                    self.command_arm_raw(*args)
                elif kind == "fv":
                    self.command_fingers_velocity(*args)
                else:
                    self.command_fingers_position(*args)
            thread.update()
            pb.stepSimulation(physicsClientId=self.c)
        replay = time.perf_counter() - t0
        self.bench = True
        vars(thread).update(saved)
        pb.restoreState(end, physicsClientId=self.c)
        # Motor modes are not part of a saved state: put the turn joint back on its friction
        # motor (an end-stop hold re-engages at the next update if the handle pushes on it).
        if getattr(thread, "_holding", False):
            thread._holding = False
        thread._set_friction_motor()
        pb.removeState(end, physicsClientId=self.c)
        pb.removeState(self._bench_state, physicsClientId=self.c)
        p = self.phase
        self.replay_wall[p] = self.replay_wall.get(p, 0.0) + replay
        return bare

    def finish(self) -> None:
        self._reduce()
        self._close_phase()
        del self._phase_t0

    def step(self) -> tuple:
        """One physics step; returns the arm's joint states (``getJointStates``, valid one step).

        Per step only the raw states are kept (a list append); speeds, torques and positions
        are folded into the peaks and the joint range per block of steps (``_reduce``).
        """
        if self.grip is not None and self.world.round_part:
            angle = self.world.object_angle()
            if abs(angle - self._refreshed_at) >= _ROUND_PART_REFRESH_RAD:
                self.refresh_pad_contacts()
                self._refreshed_at = angle
        t0 = time.perf_counter()
        self.world.step()
        self._physics += time.perf_counter() - t0
        self.t += self.dt
        states = pb.getJointStates(self.r.body, self.r.arm, physicsClientId=self.c)
        raw = self._raw
        raw.append(states)
        if len(raw) == REDUCE_BLOCK:
            self._reduce()
        self._k += 1
        if self._k % self.sample_every == 0:
            self.sample(states)
        return states

    # -- measurements --------------------------------------------------------------------------
    def tcp_yaw(self, xyzw: np.ndarray | None = None) -> float:
        """Yaw of the TCP about the object axis [rad]; ``xyzw`` the TCP orientation if read."""
        if xyzw is None:
            _, xyzw = self.r.tcp_pose()
        R = np.array(pb.getMatrixFromQuaternion(xyzw.tolist())).reshape(3, 3)
        return tcp_yaw_in_object(self.T_obj, R)

    def pad_forces(self) -> tuple[float, float]:
        """Normal force [N] on the object from each pad (summed over the contact points)."""
        out = []
        for link in self.r.fingers:
            pts = pb.getContactPoints(
                bodyA=self.r.body,
                bodyB=self.world.object_body,
                linkIndexA=link,
                physicsClientId=self.c,
            )
            out.append(float(sum(p[9] for p in pts)))
        return out[0], out[1]

    def refresh_pad_contacts(self) -> None:
        """Drop and rebuild the pad-part contact manifolds, without a physics step.

        Bullet's persistent manifold keeps each cached point's world normal when both bodies
        rotate together, so while the gripped part turns, old points keep normals that are up
        to the turned angle stale; on release such a point holds a pad shut (seen: 190 N on a
        pad that was commanded open, dragging the arm). Toggling the pair's collision filter
        and re-running collision detection leaves only fresh points. Done before opening,
        and every ``ROUND_PART_REFRESH_DEG`` of turn while a round part is gripped (a hex
        head or a tab is clipped afresh every step by SAT, lab.sim.world; without SAT a
        refresh left a box tab a one-point manifold for a step and it jumped by degrees).
        """
        w = self.world
        for value in (0, 1):
            for f in self.r.fingers:
                pb.setCollisionFilterPair(
                    self.r.body, w.object_body, f, w.part_link, value, physicsClientId=self.c
                )
            pb.performCollisionDetection(physicsClientId=self.c)

    def start_grip(self) -> None:
        self._refreshed_at = self.world.object_angle()
        psi = self.tcp_yaw()
        self.grip = GripState(psi, self.world.object_angle(), psi, psi)

    def end_grip(self) -> float:
        """Close the gripped phase's slip account; returns its peak |slip| [rad]."""
        assert self.grip is not None
        self._update_slip()
        peak = self.grip.peak_abs_slip
        self.slip_worst = max(self.slip_worst, peak)
        self.grip = None
        return peak

    def current_slip(self) -> float:
        """Hand yaw minus part angle since the grip started [rad] (0 when not gripping)."""
        return self._update_slip()

    def _update_slip(self, xyzw: np.ndarray | None = None) -> float:
        g = self.grip
        if g is None:
            return 0.0
        raw = self.tcp_yaw(xyzw)
        d = raw - g.last_psi
        g.psi += math.atan2(math.sin(d), math.cos(d))
        g.last_psi = raw
        slip = (g.psi - g.psi0) - (self.world.object_angle() - g.theta0)
        g.peak_abs_slip = max(g.peak_abs_slip, abs(slip))
        return slip

    def sample(self, states: tuple) -> None:
        """Trace sample and the sampled figures; ``states`` is this step's arm joint states."""
        w = self.world
        rows = self._rows
        pos, xyzw = self.r.tcp_pose()
        slip = self._update_slip(xyzw)
        fingers = pb.getJointStates(self.r.body, self.r.fingers, physicsClientId=self.c)
        angle = w.object_angle() - self.theta_start
        self.max_abs_angle = max(self.max_abs_angle, abs(angle))
        self.coupling_error = max(self.coupling_error, abs(w.thread_coupling_error()))
        if w.end_stop_exceeded():
            self.end_stop = True
        near = math.inf
        for body, name in self._obstacle_names.items():
            d = self._clearance_to(body)
            self.clearance[name] = min(self.clearance[name], d)
            near = min(near, d)
            for p in pb.getContactPoints(bodyA=body, physicsClientId=self.c):
                other = w.names.get((p[2], p[4]), f"body {p[2]}")
                self.contacts.add(f"{other} touched obstacle '{name}'")
        grip = 0.0
        if self.grip is not None or self.phase in ("close", "regrip"):
            grip = 0.5 * sum(self.pad_forces())
        rows["sim_time"].append(self.t)
        rows["q"].append([x[0] for x in states])
        rows["fingers"].append((fingers[0][0], fingers[1][0]))
        rows["tcp_pos"].append(pos)
        rows["tcp_xyzw"].append(xyzw)
        rows["object_angle"].append(angle)
        rows["object_advance"].append(w.object_advance() - self.adv_start)
        rows["slip"].append(slip)
        rows["joint_torque"].append([x[3] for x in states])
        rows["grip_force"].append(grip)
        rows["clearance"].append(near)
        rows["phase"].append(PHASES.index(self.phase))

    def _clearance_to(self, body: int) -> float:
        """Exact distance [m] from the robot to obstacle ``body`` (farther: ``CLEARANCE_RANGE_M``).

        One ``getClosestPoints`` over every robot link within 0.5 m costs a GJK per link
        (~100-190 µs against a convex obstacle). The link that was nearest at the last sample
        gives an upper bound ``u`` (one GJK); the whole-robot query limited to ``u`` then runs
        the narrow phase only for links whose bounding boxes come within ``u``, and returns
        every pair closer than ``u``: the minimum is the same as the unbounded query's.
        """
        c, robot = self.c, self.r.body
        u = CLEARANCE_RANGE_M
        link = self._nearest_link.get(body)
        if link is not None:
            pts = pb.getClosestPoints(robot, body, u, linkIndexA=link, physicsClientId=c)
            u = min((p[8] for p in pts), default=u)
        d = u
        for p in pb.getClosestPoints(robot, body, u, physicsClientId=c):
            if p[8] < d:
                d, link = p[8], p[3]
        self._nearest_link[body] = link
        return d

    def trace(self) -> Trace:
        r = self._rows
        n = len(r["sim_time"])

        def arr(key: str, width: int | None) -> np.ndarray:
            shape = (n,) if width is None else (n, width)
            return np.asarray(r[key], dtype=float).reshape(shape)

        return Trace(
            sim_time=arr("sim_time", None),
            q=arr("q", 7),
            fingers=arr("fingers", 2),
            tcp_pos=arr("tcp_pos", 3),
            tcp_xyzw=arr("tcp_xyzw", 4),
            object_angle=arr("object_angle", None),
            object_advance=arr("object_advance", None),
            slip=arr("slip", None),
            joint_torque=arr("joint_torque", 7),
            grip_force=arr("grip_force", None),
            clearance=arr("clearance", None),
            phase=np.asarray(r["phase"], dtype=np.int64).reshape(n),
        )


def place_robot(world: World, q_arm: np.ndarray, finger_opening: float) -> None:
    """Put the arm at ``q_arm`` (7,) rad and both fingers at ``finger_opening`` m, at rest,
    without a physics step (the state an execution starts from)."""
    r = world.robot
    r.set_arm(q_arm)
    for j in r.fingers:
        pb.resetJointState(r.body, j, finger_opening, 0.0, physicsClientId=world.client)
