"""A grip probed in physics: what the pads press and what the grip holds before it slips.

The arm is put at the grasp pose (A7 at the first stroke's yaw) and the executor's close runs
(slow close, then the squeeze at the commanded force). The hand then turns the part as a twist
does (A7 at ``speed_deg_s``, A1..A6 compliant, following the thread's advance) by
``preturn_deg`` with no load, stops, and holds while a torque on the part's turn joint, pushing
it back, rises from 0 at ``rate`` times the part's predicted holding torque per second
(:func:`lab.models.grip_hold.holding_torque_nm`), up to ``max_ratio`` times it. Turning pads
and part together first matters: a still hand never showed the stale contact normals
(docs/traps.md). Used by ``bench/grip.py`` and the tests.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from lab.check.twist import AxisKinematics, check_twist
from lab.execution import ideal_twist, phases
from lab.models.grip_hold import coulomb_torque_nm, holding_torque_nm
from lab.scenario import Scenario
from lab.sim.ik import IKSolver
from lab.sim.runner import Runner
from lab.sim.world import build_world

#: Contacts carrying less than this are left out of the normal-angle figure [N].
LOADED_N = 1.0
#: Speed the load's motor aims at against the turn [rad/s]: never reached, so it pushes at its
#: force limit, the load.
LOAD_SPEED_RAD_S = 5.0


@dataclass(frozen=True)
class GripProbe:
    """One probed grip: forces [N], angles [deg], torques [N m]."""

    scenario: str
    force_n: float
    preturn_deg: float
    #: Each pad's normal force and each finger motor's applied force after the squeeze.
    pad_normal_closed_n: tuple[float, float]
    finger_motor_closed_n: tuple[float, float]
    #: Largest pad normal force, finger motor force and loaded contact normal's angle from the
    #: finger axis, from the squeeze until slip.
    pad_normal_peak_n: float
    finger_motor_peak_n: float
    normal_off_axis_peak_deg: float
    #: The load at gross slip; None: held up to the largest load.
    held_nm: float | None
    coulomb_nm: float
    friction_form_nm: float

    def as_dict(self) -> dict:
        out = asdict(self)
        h = self.held_nm
        out["held_over_coulomb"] = None if h is None else h / self.coulomb_nm
        out["held_over_friction_form"] = None if h is None else h / self.friction_form_nm
        return out


def grip_pose(sc: Scenario, ik: IKSolver) -> tuple[AxisKinematics, float]:
    """The twist's axis kinematics and the first stroke's grip yaw [rad] (checked as a run
    would, from an IK solution at the pre-grasp)."""
    T = sc.T_base_pregrasp()
    q_pre = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat()).q
    tt, TT = ideal_twist(sc, turn_deg=90.0, duration_s=1.5)
    twist = check_twist(sc, ik, tt, TT, q_pre)
    return twist.kinematics, twist.segments.segments[0].psi0


def normal_angle_deg(run: Runner) -> float:
    """Largest angle between a loaded pad contact's normal and its finger's axis [deg]."""
    worst = 0.0
    for link in run.r.fingers:
        axis = np.array(pb.getLinkState(run.r.body, link, physicsClientId=run.c)[5])
        R = np.array(pb.getMatrixFromQuaternion(axis.tolist())).reshape(3, 3)
        pts = pb.getContactPoints(
            bodyA=run.r.body, bodyB=run.world.object_body, linkIndexA=link, physicsClientId=run.c
        )
        for p in pts:
            if p[9] > LOADED_N:
                c = abs(float(np.dot(R[:, 1], p[7])))
                worst = max(worst, math.degrees(math.acos(min(c, 1.0))))
    return worst


def probe_grip(
    sc: Scenario,
    ik: IKSolver,
    *,
    preturn_deg: float = 90.0,
    speed_deg_s: float = 45.0,
    rate: float = 1.0,
    max_ratio: float = 20.0,
    slip_deg: float = 2.0,
) -> GripProbe:
    """Close on ``sc``'s part with its grasp force, turn it by ``preturn_deg``, then load it
    until it is ``slip_deg`` behind the hand (module docstring)."""
    kin, psi = grip_pose(sc, ik)
    F = sc.grasp.force_n
    predicted = holding_torque_nm(sc, F)
    client = pb.connect(pb.DIRECT)
    try:
        world = build_world(sc, client, with_obstacles=False)
        run = Runner(world)
        q = kin.q(world.object_advance(), psi)
        world.robot.set_arm(q)
        run.begin("settle", phases.FREE_SOLVER_ITERATIONS)
        phases.hold(run, q, 0.2)
        phases.close(run, sc, q)
        closed = run.pad_forces()
        fingers = pb.getJointStates(world.robot.body, world.robot.fingers, physicsClientId=client)
        run.begin("twist", phases.CONTACT_SOLVER_ITERATIONS)
        run.start_grip()
        peak_pad = peak_motor = peak_angle = 0.0
        held = math.nan
        omega = sc.turn_sign * math.radians(speed_deg_s)
        q_prev = q
        n0 = round(math.radians(preturn_deg) / abs(omega) / run.dt)
        for k in range(n0 + int(max_ratio / rate / run.dt)):
            tau = rate * predicted * max(k - n0, 0) * run.dt
            pb.setJointMotorControl2(
                world.object_body,
                world.turn_joint,
                pb.VELOCITY_CONTROL,
                targetVelocity=-LOAD_SPEED_RAD_S * sc.turn_sign,
                force=tau,
                physicsClientId=client,
            )
            q_cmd = kin.q(world.object_advance(), psi + omega * min(k + 1, n0) * run.dt)
            run.command_arm(q_cmd, (q_cmd - q_prev) / run.dt)
            q_prev = q_cmd
            run.step()
            if abs(math.degrees(run.current_slip())) > slip_deg:
                held = tau
                break
            peak_pad = max(peak_pad, *run.pad_forces())
            states = pb.getJointStates(
                world.robot.body, world.robot.fingers, physicsClientId=client
            )
            peak_motor = max(peak_motor, *(abs(s[3]) for s in states))
            peak_angle = max(peak_angle, normal_angle_deg(run))
        return GripProbe(
            scenario=sc.name,
            force_n=F,
            preturn_deg=preturn_deg,
            pad_normal_closed_n=closed,
            finger_motor_closed_n=(abs(fingers[0][3]), abs(fingers[1][3])),
            pad_normal_peak_n=peak_pad,
            finger_motor_peak_n=peak_motor,
            normal_off_axis_peak_deg=peak_angle,
            held_nm=None if math.isnan(held) else held,
            coulomb_nm=coulomb_torque_nm(sc, F),
            friction_form_nm=predicted,
        )
    finally:
        pb.disconnect(client)
