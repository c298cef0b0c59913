"""The tightening stop: decided every control step from A7's measured torque, as a nutrunner does.

The learned twist is the motion; this watches it. Each step it reads A7's joint torque (the
iiwa's joint torque sensor: the drive's applied torque, which PyBullet reports per joint) and
A7's angle, and next to them the thread's own reaction torque, the simulation's reference the
sensor is compared with afterwards. ``torque`` stops at the first step whose measured torque
reaches the target; ``torque_angle`` marks the snug point where the torque first reaches the snug
torque and stops once the tool has turned ``final_angle_deg`` past it (or, early, when the torque
passes the top of its window: the joint is harder than stated). Both also stop at a torque drop
(the grip let go). ``angle`` never stops early.

Signs: A7 turning by +a yaws the tool about the object's +z by -a (the tool points down the
axis), so in the task's sense (``turn_sign`` about +z) the tool angle is ``-turn_sign * dq7`` and
the torque it applies ``-turn_sign * tau7``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from lab.scenario import Scenario
from lab.sim.screw_thread import ScrewThread

#: Contact solver iterations of a twist whose joint seats. With the usual 200, a seated joint
#: driven through the pads gave way at 4-5 N m on some learned twists (its motor's reaction
#: stayed below the resisting torque while the part turned: the solve had not converged);
#: 600 held every one of them (docs/tightening.md).
SEATED_SOLVER_ITERATIONS = 600
#: A torque that falls below this share of the grip's peak, once that peak has passed the snug
#: torque, is a torque drop: the grip let go (a nutrunner's cam-out). The twist stops there, so
#: the pads do not grind on and re-catch the head's next flats.
TORQUE_DROP_SHARE = 0.5
#: Index of A7 in the arm's joint states; fields of one state: position, applied torque.
A7 = 6
_POSITION, _TORQUE = 0, 3


@dataclass
class TighteningMonitor:
    """Per-step torque and angle of the tightening, the snug point and the stop."""

    strategy: str
    sign: float
    target_nm: float | None
    snug_nm: float
    final_angle_deg: float | None
    torque_high_nm: float | None
    #: Signed advance [m] (the object's +z, as ``World.object_advance``) at which the head seats.
    seat_advance_m: float | None
    angle_deg: list[float] = field(default_factory=list)
    torque_nm: list[float] = field(default_factory=list)
    thread_nm: list[float] = field(default_factory=list)
    object_deg: list[float] = field(default_factory=list)
    snug_index: int | None = None
    stop_index: int | None = None
    stopped_by: str = "end of turn"
    #: Contact solver iterations the twist needs (None: the phase's usual ones).
    solver_iterations: int | None = None
    _tool0: float = 0.0
    _q70: float = 0.0
    _grip_peak: float = 0.0

    @classmethod
    def for_scenario(cls, scenario: Scenario, lead_m_per_rad: float) -> TighteningMonitor | None:
        t = scenario.tightening
        if t is None:
            return None
        seat = t.seat_angle_deg(scenario.pitch_m)
        seat_adv = None
        if seat is not None:
            seat_adv = lead_m_per_rad * scenario.turn_sign * math.radians(seat)
        window = t.torque_window()
        assert scenario.thread is not None  # the schema requires a thread for a tightening
        return cls(
            strategy=t.strategy,
            sign=scenario.turn_sign,
            target_nm=t.target_torque_nm,
            snug_nm=t.snug_nm(scenario.thread.friction_torque_nm),
            final_angle_deg=t.final_angle_deg,
            torque_high_nm=None if window is None else window[1],
            seat_advance_m=seat_adv,
            solver_iterations=None if seat is None else SEATED_SOLVER_ITERATIONS,
        )

    @property
    def stopped(self) -> bool:
        return self.stop_index is not None

    def begin_grip(self, object_angle_rad: float, q7: float) -> None:
        """A new grip starts: the tool angle continues from the object's (task sense)."""
        self._tool0 = self.sign * math.degrees(object_angle_rad)
        self._q70 = q7
        self._grip_peak = 0.0

    def observe(self, states: tuple, thread: ScrewThread) -> bool:
        """One control step's reading; True when the twist must stop now."""
        q7, tau7 = states[A7][_POSITION], states[A7][_TORQUE]
        angle = self._tool0 - self.sign * math.degrees(q7 - self._q70)
        torque = -self.sign * tau7
        i = len(self.angle_deg)
        self.angle_deg.append(angle)
        self.torque_nm.append(torque)
        self.thread_nm.append(thread.reaction_torque_nm())
        self.object_deg.append(self.sign * math.degrees(thread.angle()))
        if self.snug_index is None and torque >= self.snug_nm:
            self.snug_index = i
        stop = self._stop_reason(i, angle, torque)
        if stop is not None:
            self.stop_index, self.stopped_by = i, stop
        return stop is not None

    def _stop_reason(self, i: int, angle: float, torque: float) -> str | None:
        if self.strategy == "angle":
            return None
        self._grip_peak = max(self._grip_peak, torque)
        if self._grip_peak >= self.snug_nm and torque < TORQUE_DROP_SHARE * self._grip_peak:
            return "torque drop"
        if self.strategy == "torque":
            assert self.target_nm is not None
            return "torque" if torque >= self.target_nm else None
        if self.strategy == "torque_angle":
            if self.snug_index is None:
                return None
            assert self.final_angle_deg is not None
            if angle - self.angle_deg[self.snug_index] >= self.final_angle_deg:
                return "angle"
            if self.torque_high_nm is not None and torque > self.torque_high_nm:
                return "torque window"
        return None

    def limit_advance(self, advance_m: float) -> float:
        """The advance the arm should follow: the thread's, but never past the seat."""
        s = self.seat_advance_m
        if s is None:
            return advance_m
        return max(advance_m, s) if s < 0.0 else min(advance_m, s)
