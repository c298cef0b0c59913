"""The exported trajectory as plain data: samples at a fixed rate, gripper events, phases.

One type for every format (:mod:`lab.export.formats` writes and reads it), so what playback
executes is exactly what was written: the file is read back into this, never the planner's
objects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lab.export.motion import GripperCommand
from lab.export.timing import TimedSegment

SCHEMA = "screwlab.trajectory/1"
#: KUKA FRI's 5 ms cycle: the default sample rate of every format [Hz].
DEFAULT_RATE_HZ = 200.0
#: Joint names of the iiwa's ROS 2 drivers: lbr_fri_ros2_stack (default), iiwa_ros2.
JOINT_NAMING = {
    "lbr_fri": tuple(f"lbr_A{i}" for i in range(1, 8)),
    "iiwa_ros2": tuple(f"joint_a{i}" for i in range(1, 8)),
}


@dataclass(frozen=True)
class GripperEvent:
    """A gripper command at ``time_s`` from the start (see
    :class:`lab.export.motion.GripperCommand`)."""

    time_s: float
    action: str
    width_m: float
    speed_m_s: float
    force_n: float


@dataclass(frozen=True)
class PhaseMark:
    """Phase ``phase`` (a ``lab.measurements.PHASES`` label) starts at ``time_s``."""

    time_s: float
    phase: str


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Samples ``t (n,)`` s (from 0, increasing), ``q``/``qd``/``qdd`` ``(n,7)`` rad, rad/s,
    rad/s²; the gripper events and phase marks; which scenario it was made for."""

    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    gripper: tuple[GripperEvent, ...]
    phases: tuple[PhaseMark, ...]
    scenario: str
    scenario_sha256: str
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def gripper_state(self, t: np.ndarray) -> np.ndarray:
        """Index into ``gripper`` of the command in force at each time (-1: none yet)."""
        times = np.array([e.time_s for e in self.gripper])
        return np.searchsorted(times, np.asarray(t, dtype=float) + 1e-9, side="right") - 1

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities ``(m,7)`` at ``times`` (clipped to the file's span).

        Cubic Hermite between samples through their positions and velocities, as a joint
        trajectory controller interpolates (ros2_control's is cubic with velocities, quintic
        with accelerations too): at 200 Hz it is the straight line to 1e-9 rad, at a low
        ``--rate`` it follows the curve the controller would.
        """
        t = self.t
        times = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 2)
        h = (t[i + 1] - t[i])[:, None]
        s = ((times - t[i])[:, None]) / h
        q0, q1, v0, v1 = self.q[i], self.q[i + 1], self.qd[i] * h, self.qd[i + 1] * h
        s2, s3 = s * s, s * s * s
        q = (2 * s3 - 3 * s2 + 1) * q0 + (s3 - 2 * s2 + s) * v0 + (-2 * s3 + 3 * s2) * q1
        q += (s3 - s2) * v1
        dq = (6 * s2 - 6 * s) * q0 + (3 * s2 - 4 * s + 1) * v0 + (-6 * s2 + 6 * s) * q1
        dq += (3 * s2 - 2 * s) * v1
        return q, dq / h


def sample_times(duration: float, rate_hz: float) -> np.ndarray:
    """``0, 1/rate, ...`` up to and including ``duration`` s."""
    n = math.floor(duration * rate_hz + 1e-9)
    t = np.arange(n + 1) / rate_hz
    if duration - t[-1] > 1e-9:
        t = np.append(t, duration)
    return t


def sample(
    timed: list[TimedSegment],
    rate_hz: float,
    joint_names: tuple[str, ...],
    scenario: str,
    scenario_sha256: str,
    meta: dict[str, object] | None = None,
) -> Trajectory:
    """The timed segments sampled every ``1/rate_hz`` s, with their events and phases."""
    duration = timed[-1].t0 + timed[-1].duration
    t = sample_times(duration, rate_hz)
    q, qd, qdd = (np.empty((t.size, 7)) for _ in range(3))
    starts = np.array([s.t0 for s in timed])
    idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(timed) - 1)
    for k, seg in enumerate(timed):
        m = idx == k
        if np.any(m):
            q[m], qd[m], qdd[m] = seg.evaluate(t[m] - seg.t0)
    events = []
    for s in timed:
        cmd = s.gripper
        if isinstance(cmd, GripperCommand):
            events.append(GripperEvent(s.t0, cmd.action, cmd.width_m, cmd.speed_m_s, cmd.force_n))
    marks: list[PhaseMark] = []
    for s in timed:
        if not marks or marks[-1].phase != s.phase:
            marks.append(PhaseMark(s.t0, s.phase))
    return Trajectory(
        joint_names,
        t,
        q,
        qd,
        qdd,
        tuple(events),
        tuple(marks),
        scenario,
        scenario_sha256,
        dict(meta or {}),
    )
