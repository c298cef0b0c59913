"""The robot hand-guided through a demonstration: the demonstrator's own small simulation.

Why a rig of its own: the recorded demonstrations must be what a robot measures while a hand
drags it, so the arm tracks the hand's joint targets in physics (a DIRECT client with the robot
alone: no contacts, gravity compensated as in real hand-guiding) and its TCP pose is read back.
The arm's response is a first-order lag (``LAG_TIME_CONSTANT_S``) followed by the data-sheet
joint speeds (POSITION_CONTROL ignores URDF velocity limits, so the command is rate-limited
here) and torque limits.

:class:`ShadowArm` gives the demonstrator's differential IK the TCP pose and Jacobian on an IK
solver's shadow robot, so that no code outside ``lab/sim`` calls PyBullet.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
from scipy.signal import lfilter

from lab.sim.ik import IKSolver
from lab.sim.robot import RobotModel, load_robot

__all__ = ["SIM_DT_S", "HandGuidingRig", "ShadowArm"]

#: Nominal physics step for free motion (s); rounded so a sample period is a whole number.
SIM_DT_S = 1.0 / 120.0
#: No contacts in a demonstration: a few solver iterations are enough for the joint motors.
SOLVER_ITERATIONS = 20
#: Time constant of the arm's response to the hand (s): the robot lags the hand a little.
LAG_TIME_CONSTANT_S = 0.01
#: Position gain of PyBullet's joint motor (fraction of the error removed per step).
POSITION_GAIN = 0.3
#: Data-sheet speeds are used up to this fraction.
SPEED_USE = 0.98


class ShadowArm:
    """TCP pose and Jacobian of the arm on an IK solver's shadow client (no physics step)."""

    def __init__(self, ik: IKSolver) -> None:
        self._client = ik.client
        r: RobotModel = ik.robot
        self._robot = r
        movable = [
            j
            for j in range(pb.getNumJoints(r.body, physicsClientId=ik.client))
            if pb.getJointInfo(r.body, j, physicsClientId=ik.client)[2] != pb.JOINT_FIXED
        ]
        self._cols = [movable.index(j) for j in r.arm]
        self._zeros = [0.0] * len(movable)
        self._q_all = [0.0] * len(movable)
        self._arm = list(r.arm)
        self.lower, self.upper = r.lower, r.upper

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(6, 7) TCP Jacobian in the base frame (linear m/rad; angular rad/rad)."""
        q_all = self._q_all
        for c, qi in zip(self._cols, np.asarray(q, dtype=float).tolist(), strict=True):
            q_all[c] = qi
        lin_ang = pb.calculateJacobian(
            self._robot.body,
            self._robot.tcp,
            [0.0, 0.0, 0.0],
            q_all,
            self._zeros,
            self._zeros,
            physicsClientId=self._client,
        )
        # one array of both (2, 3, n): the demonstrator asks for it once per Newton step
        return np.array(lin_ang).reshape(6, -1)[:, self._cols]

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (m) and orientation (xyzw) at arm joints ``q`` (one reset call)."""
        pb.resetJointStatesMultiDof(
            self._robot.body,
            self._arm,
            [[x] for x in np.asarray(q, dtype=float).tolist()],
            physicsClientId=self._client,
        )
        return self._robot.tcp_pose()


def _rate_limit(q: np.ndarray, step_max: np.ndarray) -> np.ndarray:
    """(n, 7) joint command following ``q`` with at most ``step_max`` (7,) rad per step."""
    d = np.diff(q, axis=0)
    if np.all(np.abs(d) <= step_max):
        return q.copy()  # the common case: the hand is slower than the arm's limits
    out = np.empty_like(q)
    out[0] = q[0]
    for i in range(1, q.shape[0]):
        out[i] = out[i - 1] + np.clip(q[i] - out[i - 1], -step_max, step_max)
    return out


class HandGuidingRig:
    """The robot alone in its own DIRECT client, tracking a hand's joint targets."""

    def __init__(self) -> None:
        self.client = pb.connect(pb.DIRECT)
        # Hand-guiding runs with the arm's gravity compensated (the hand never carries the
        # arm). With gravity on, PyBullet's motors at this solver setting sag by ~0.6 mm.
        pb.setGravity(0, 0, 0, physicsClientId=self.client)
        pb.setPhysicsEngineParameter(
            numSolverIterations=SOLVER_ITERATIONS, physicsClientId=self.client
        )
        self.robot = load_robot(self.client)

    def close(self) -> None:
        if pb.isConnected(self.client):
            pb.disconnect(self.client)

    def __enter__(self) -> HandGuidingRig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def follow(
        self, q_des: np.ndarray, dt: float, substeps: int
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Track the joint targets (n_fine, 7) rad at physics step ``dt``, recording the TCP
        every ``substeps`` steps: returns P (n, 3) m, Q (n, 4) xyzw and the largest joint
        speed commanded as a fraction of the data sheet's."""
        r, c = self.robot, self.client
        pb.setTimeStep(dt, physicsClientId=c)
        r.set_arm(q_des[0])  # the teacher places the robot at the start (set-up)
        for j in r.fingers:
            pb.resetJointState(r.body, j, 0.0, 0.0, physicsClientId=c)
        pb.setJointMotorControlArray(
            r.body,
            list(r.fingers),
            pb.POSITION_CONTROL,
            targetPositions=[0.0, 0.0],
            forces=[r.finger_force] * 2,
            physicsClientId=c,
        )
        # The arm's lag: a first-order response to the hand, then the data-sheet speed limit.
        alpha = dt / (LAG_TIME_CONSTANT_S + dt)
        lagged = lfilter([alpha], [1.0, alpha - 1.0], q_des - q_des[0], axis=0) + q_des[0]
        step_max = SPEED_USE * r.max_speed * dt
        cmd = _rate_limit(lagged, step_max)
        vel = np.vstack([np.zeros((1, 7)), np.diff(cmd, axis=0) / dt])
        peak = float(np.max(np.abs(vel) / r.max_speed))
        n_fine = q_des.shape[0]
        n = (n_fine - 1) // substeps + 1
        P = np.empty((n, 3))
        Q = np.empty((n, 4))
        P[0], Q[0] = r.tcp_pose()
        arm = list(r.arm)
        forces = r.max_torque.tolist()
        kp = [POSITION_GAIN] * 7
        kd = [1.0] * 7
        cmd_list, vel_list = cmd.tolist(), vel.tolist()
        motor, step = pb.setJointMotorControlArray, pb.stepSimulation
        for i in range(1, n_fine):
            motor(
                r.body,
                arm,
                pb.POSITION_CONTROL,
                targetPositions=cmd_list[i],
                targetVelocities=vel_list[i],
                forces=forces,
                positionGains=kp,
                velocityGains=kd,
                physicsClientId=c,
            )
            step(physicsClientId=c)
            if i % substeps == 0:
                P[i // substeps], Q[i // substeps] = r.tcp_pose()
        return P, Q, peak
