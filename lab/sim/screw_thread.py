"""The thread: a revolute "turn" joint coupled to a prismatic "advance" joint by the lead.

PyBullet has no helical joint. What works: each step, drive the prismatic
joint by a stiff, strong position motor to ``lead * theta`` (``lead = ±pitch / 2π``, + for a
right-hand thread: turning about +z, i.e. ccw seen from +z, moves the part out along +z), and put a
velocity motor with target 0 on the revolute joint whose force limit is the thread's friction
torque, so the part only turns when more than that torque is applied. The residual
``advance - lead * theta`` is the coupling error, logged as a health figure.

An optional end stop (the faucet) is enforced here too, because PyBullet joint limits are soft:
at a stop the turn joint's motor switches to a strong position hold (and the URDF limit helps);
the stop is also *checked* after every step (``end_stop_exceeded``, latched) so a handle forced
through it is reported, not hidden.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pybullet as pb

from lab.models.objects import END_STOP_TOLERANCE_DEG

#: Prismatic thread motor: position gain, velocity gain, force limit [N].
THREAD_POSITION_GAIN = 1.0
THREAD_VELOCITY_GAIN = 1.0
THREAD_FORCE_N = 5000.0
#: End stop: holding torque of the stop [Nm] and the overshoot counted as "exceeded" [rad].
END_STOP_TORQUE_NM = 30.0
END_STOP_TOLERANCE_RAD = math.radians(END_STOP_TOLERANCE_DEG)


@dataclass
class ScrewThread:
    """Coupling state of one object's turn/advance joint pair (angles unwrapped over steps)."""

    client: int
    body: int
    turn_joint: int
    advance_joint: int
    #: Signed advance along +z per rad about +z [m/rad]; 0 holds the advance at 0 (faucet).
    lead_m_per_rad: float
    friction_torque_nm: float
    #: Allowed turn range (low, high) [rad] about +z, or None for no end stop.
    stop_range_rad: tuple[float, float] | None = None
    #: Physics step [s], to look one step ahead at the end stop.
    dt: float = 1.0 / 240.0
    _angle: float = field(default=0.0, init=False)
    _raw: float = field(default=0.0, init=False)
    _raw0: float = field(default=0.0, init=False)
    _omega: float = field(default=0.0, init=False)
    _holding: bool = field(default=False, init=False)
    _hold_side: float = field(default=0.0, init=False)
    _peak_overshoot: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        if self.friction_torque_nm < 0:
            raise ValueError(f"thread friction torque {self.friction_torque_nm} Nm must be >= 0")
        if self.stop_range_rad is not None and not self.stop_range_rad[0] < self.stop_range_rad[1]:
            raise ValueError(f"end stop range {self.stop_range_rad} rad must have low < high")
        self._raw0 = self._raw = self._read()[0]
        self._set_friction_motor()
        self.update()

    def _read(self) -> tuple[float, float]:
        s = pb.getJointState(self.body, self.turn_joint, physicsClientId=self.client)
        return float(s[0]), float(s[1])

    def _set_friction_motor(self) -> None:
        pb.setJointMotorControl2(
            self.body,
            self.turn_joint,
            pb.VELOCITY_CONTROL,
            targetVelocity=0.0,
            force=self.friction_torque_nm,
            physicsClientId=self.client,
        )

    def sync(self) -> None:
        """Read the turn joint (call after every ``stepSimulation``).

        PyBullet does not wrap a multibody revolute joint's position, so the angle since the
        start is the position minus its start value, unwrapped however far it turns.
        """
        raw, omega = self._read()
        self._angle = raw - self._raw0
        self._raw = raw
        self._omega = omega
        if self.stop_range_rad is not None:
            lo, hi = self.stop_range_rad
            over = max(self._angle - hi, lo - self._angle, 0.0)
            self._peak_overshoot = max(self._peak_overshoot, over)

    def update(self, resync: bool = True) -> None:
        """Re-aim the prismatic motor at ``lead * theta`` and apply the end stop.

        ``resync=False`` skips re-reading the turn joint when nothing has stepped since the
        last :meth:`sync` (``World.step`` syncs after every step, so its next update need not
        read the joint again: one read per step on the hot path instead of two).

        Call once before every ``stepSimulation`` (``World.step`` does, then ``sync``).
        """
        if resync:
            self.sync()
        pb.setJointMotorControl2(
            self.body,
            self.advance_joint,
            pb.POSITION_CONTROL,
            targetPosition=self.lead_m_per_rad * self._angle,
            targetVelocity=self.lead_m_per_rad * self._omega,
            positionGain=THREAD_POSITION_GAIN,
            velocityGain=THREAD_VELOCITY_GAIN,
            force=THREAD_FORCE_N,
            physicsClientId=self.client,
        )
        if self.stop_range_rad is not None:
            self._end_stop()

    def _end_stop(self) -> None:
        """A unilateral stop from a bilateral motor: hold while pushed outwards, else release.

        Engage a strong position hold at the stop when this step would carry the handle past
        it (so a fast handle is caught at the stop, not a step beyond); release to the friction
        motor once the hold's own torque points outwards, i.e. something pulls the handle back.
        """
        assert self.stop_range_rad is not None
        lo, hi = self.stop_range_rad
        if self._holding:
            tau = pb.getJointState(self.body, self.turn_joint, physicsClientId=self.client)[3]
            if self._hold_side * tau > 0.0:
                self._set_friction_motor()
                self._holding = False
            return
        ahead = self._angle + self._omega * self.dt
        if lo <= ahead <= hi:
            return
        self._hold_side = 1.0 if ahead > hi else -1.0
        target = hi if ahead > hi else lo
        pb.setJointMotorControl2(
            self.body,
            self.turn_joint,
            pb.POSITION_CONTROL,
            targetPosition=target + (self._raw - self._angle),
            targetVelocity=0.0,
            positionGain=1.0,
            velocityGain=1.0,
            force=END_STOP_TORQUE_NM,
            physicsClientId=self.client,
        )
        self._holding = True

    def angle(self) -> float:
        """Signed rotation about +z since the start [rad], unwrapped, as of the last sync."""
        return self._angle

    def angular_velocity(self) -> float:
        """Turn rate about +z at the last update [rad/s]."""
        return self._omega

    def advance(self) -> float:
        """Signed displacement along the object's +z since the start [m]."""
        s = pb.getJointState(self.body, self.advance_joint, physicsClientId=self.client)
        return float(s[0])

    def coupling_error(self) -> float:
        """``advance - lead * angle`` [m], with both read now (µm when the thread works)."""
        return self.advance() - self.lead_m_per_rad * self._angle

    def end_stop_exceeded(self, tolerance_rad: float = END_STOP_TOLERANCE_RAD) -> bool:
        """True once the turn has been past an end stop by more than ``tolerance_rad``.

        Latched over the episode (checked after every step): the stop holds a handle pushed
        slowly against it, but a sudden large torque on a light handle carries it up to one
        step's travel past the stop before the hold engages, and that must be reported.
        """
        return self.stop_range_rad is not None and self._peak_overshoot > tolerance_rad

    def peak_overshoot(self) -> float:
        """Largest overshoot past an end stop seen at any update [rad] (0 without a stop)."""
        return self._peak_overshoot
