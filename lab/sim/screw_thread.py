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

An optional seat (``lab.tightening.Seating``) makes the joint tighten: once the part has turned
``seat_rad`` in the tightening sense its head (or the cap) rests on the face, the advance stops
there, and the turn joint's friction motor resists with the running torque plus
``rate * (angle past the seat)``. The motor is the joint: the pads, the wrist and A7's drive feel
that torque through the contacts, so the grip can slip under it. A velocity motor resists but
never pushes back, so a tightened part stays tightened when released (self-locking thread).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pybullet as pb

from lab.models.objects import END_STOP_TOLERANCE_DEG
from lab.tightening import Seating

#: Prismatic thread motor: position gain, velocity gain, force limit [N].
THREAD_POSITION_GAIN = 1.0
THREAD_VELOCITY_GAIN = 1.0
THREAD_FORCE_N = 5000.0
#: End stop: holding torque of the stop [Nm] and the overshoot counted as "exceeded" [rad].
END_STOP_TORQUE_NM = 30.0
END_STOP_TOLERANCE_RAD = math.radians(END_STOP_TOLERANCE_DEG)
#: Speed cap of a seated part's turn joint [rad/s]. PyBullet clamps a joint's speed before the
#: constraint solve, which caps the torque a joint motor can resist at about I * v_max / dt:
#: with the object's 500 rad/s (lab.sim.objects) and its 5e-5 kg m^2 that is ~6 N m, so a seated
#: joint gave way at 4-6 N m whatever its stated rate (seen). 20 000 rad/s lifts the cap to
#: ~240 N m, six times A7's 40 N m; a part never turns that fast, so nothing else changes.
SEATED_MAX_JOINT_VELOCITY = 20_000.0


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
    #: Where and how stiffly the joint seats, or None: the thread runs free (constant friction).
    seating: Seating | None = None
    _tau: float = field(default=0.0, init=False)
    _motor_force: float = field(default=0.0, init=False)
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
        if self.seating is not None:
            pb.changeDynamics(
                self.body,
                self.turn_joint,
                maxJointVelocity=SEATED_MAX_JOINT_VELOCITY,
                physicsClientId=self.client,
            )
        self._set_friction_motor()
        self.update()

    def _read(self) -> tuple[float, float]:
        s = pb.getJointState(self.body, self.turn_joint, physicsClientId=self.client)
        self._tau = float(s[3])
        return float(s[0]), float(s[1])

    def _set_friction_motor(self) -> None:
        force = self.resisting_torque_nm()
        self._motor_force = force
        pb.setJointMotorControl2(
            self.body,
            self.turn_joint,
            pb.VELOCITY_CONTROL,
            targetVelocity=0.0,
            force=force,
            physicsClientId=self.client,
        )

    def past_seat_rad(self) -> float:
        """How far the part has turned past its seat in the tightening sense [rad] (0 before)."""
        st = self.seating
        if st is None:
            return 0.0
        return max(st.sense * self._angle - st.seat_rad, 0.0)

    def resisting_torque_nm(self) -> float:
        """The torque the joint resists a turn with now: running torque + seat rise [N m]."""
        st = self.seating
        if st is None:
            return self.friction_torque_nm
        return self.friction_torque_nm + st.rate_nm_per_rad * self.past_seat_rad()

    def clamp_force_n(self) -> float:
        """Clamp force the seated joint holds [N]: ``rate / (K d)`` per rad past the seat."""
        st = self.seating
        return 0.0 if st is None else st.clamp_n_per_rad * self.past_seat_rad()

    def reaction_torque_nm(self) -> float:
        """The turn motor's torque of the last step, in the tightening sense [N m] (what the
        joint pushed back with: the simulation's own reference for A7's torque sensor)."""
        sense = 1.0 if self.seating is None else self.seating.sense
        return -sense * self._tau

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
        theta, omega = self._coupled_angle(), self._omega
        st = self.seating
        if st is not None:
            if theta != self._angle:  # the head rests on the face: no more advance
                omega = 0.0
            if self.resisting_torque_nm() != self._motor_force and not self._holding:
                self._set_friction_motor()
        pb.setJointMotorControl2(
            self.body,
            self.advance_joint,
            pb.POSITION_CONTROL,
            targetPosition=self.lead_m_per_rad * theta,
            targetVelocity=self.lead_m_per_rad * omega,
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

    def _coupled_angle(self) -> float:
        """The angle the advance follows [rad]: the turn, held at the seat once seated."""
        st = self.seating
        if st is not None and st.sense * self._angle > st.seat_rad:
            return st.sense * st.seat_rad
        return self._angle

    def coupling_error(self) -> float:
        """``advance - lead * angle`` [m] (the angle held at a seat), with both read now (µm
        when the thread works)."""
        return self.advance() - self.lead_m_per_rad * self._coupled_angle()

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
