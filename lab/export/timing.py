"""TOPP-RA time-parameterisation of each motion segment, and the timed whole.

Why TOPP-RA (``toppra``): it finds the fastest timing of a geometric path under joint speed
and acceleration bounds by reachability analysis, a solved problem not worth a hand-written
retiming. Each motion segment is a cubic spline through its waypoints in a chord-length
parameter (``toppra.SplineInterpolator``), timed from rest to rest, so every segment joins the
next (and every dwell) at zero velocity. TOPP-RA meets the acceleration bound at its grid
points; between them the spline's curvature can exceed it a little, so the peak is measured
on a fine grid afterwards and the segment re-timed with bounds scaled down until it holds.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

#: TOPP-RA grid points per segment: at least this many, and this many per waypoint.
GRID_MIN = 1000
GRID_PER_WAYPOINT = 4
#: Samples per grid interval of the check that the timed segment is inside its bounds.
CHECK_PER_GRID = 4
#: Re-timings with tightened bounds before a segment is given up as untimeable.
MAX_RETRIES = 4
#: Allowed excess of a timed segment over the bounds it was timed to (share of the bound).
BOUND_TOLERANCE = 1e-3


class TimingError(ValueError):
    """A segment TOPP-RA could not time (infeasible bounds or a degenerate path)."""


@dataclass(frozen=True, eq=False)
class TimedSegment:
    """One timed piece: ``t0`` s into the trajectory, ``duration`` s, and a way to evaluate it.

    A dwell holds ``q_hold``; a motion evaluates its TOPP-RA trajectory ``traj``. ``ss`` and
    ``waypoints`` are the spline's knots (chord parameter in [0, 1]) and joint waypoints, for the
    overshoot figure.
    """

    phase: str
    t0: float
    duration: float
    traj: object | None = None
    q_hold: np.ndarray | None = None
    ss: np.ndarray | None = None
    waypoints: np.ndarray | None = None
    path: object | None = None
    gripper: object | None = None

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities, accelerations ``(m,7)`` at local times ``t (m,)`` s."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        if self.traj is None:
            assert self.q_hold is not None
            q = np.tile(self.q_hold, (t.size, 1))
            return q, np.zeros_like(q), np.zeros_like(q)
        tr = self.traj
        return tr(t), tr(t, 1), tr(t, 2)  # type: ignore[operator]


def chord_parameter(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints without repeats and their chord-length parameter in [0, 1]."""
    q = np.asarray(q, dtype=float)
    step = np.linalg.norm(np.diff(q, axis=0), axis=1)
    keep = np.concatenate([[True], step > 1e-12])
    q = q[keep]
    if len(q) < 2:
        raise TimingError("a motion segment needs two distinct waypoints")
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    return s / s[-1], q


def _toppra(path: object, vmax: np.ndarray, amax: np.ndarray, grid: np.ndarray) -> object:
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.ERROR)
    cons = [
        constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax])),
        constraint.JointAccelerationConstraint(np.column_stack([-amax, amax])),
    ]
    inst = algo.TOPPRA(cons, path, parametrizer="ParametrizeConstAccel", gridpoints=grid)
    traj = inst.compute_trajectory(0.0, 0.0)
    if traj is None:
        raise TimingError("TOPP-RA found no timing inside the bounds")
    return traj


def time_path(
    q: np.ndarray, vmax: np.ndarray, amax: np.ndarray
) -> tuple[object, object, np.ndarray, np.ndarray]:
    """TOPP-RA timing of the path through ``q (k,7)`` rad from rest to rest, inside ``vmax``
    rad/s and ``amax`` rad/s² (checked on a fine grid, re-timed tighter if needed).

    Returns the trajectory (``traj(t)``, ``traj(t, 1)``, ``traj(t, 2)``), the geometric spline,
    the knots ``ss`` and the waypoints.
    """
    import toppra

    ss, wp = chord_parameter(q)
    path = toppra.SplineInterpolator(ss, wp)
    grid = np.linspace(0.0, 1.0, max(GRID_MIN, GRID_PER_WAYPOINT * len(wp)))
    scale = 1.0
    for _ in range(MAX_RETRIES + 1):
        traj = _toppra(path, vmax * scale, amax * scale, grid)
        T = float(traj.duration)  # type: ignore[attr-defined]
        ts = np.linspace(0.0, T, CHECK_PER_GRID * len(grid))
        over = max(
            float(np.max(np.abs(traj(ts, 1)) / vmax)),  # type: ignore[operator]
            float(np.max(np.abs(traj(ts, 2)) / amax)),  # type: ignore[operator]
        )
        if over <= 1.0 + BOUND_TOLERANCE:
            return traj, path, ss, wp
        scale *= 0.98 / over
    raise TimingError(f"the timed path stays {over:.3f} x over its bounds after re-timing")


def time_segments(segments: list, vmax: np.ndarray, amax: np.ndarray) -> list[TimedSegment]:
    """Every :class:`lab.export.motion.MotionSegment` timed, one after the other.

    Each motion starts where the previous segment ended (the previous end is prepended when
    the builders' joints differ by round-off), so the whole trajectory is continuous.
    """
    out: list[TimedSegment] = []
    t = 0.0
    q_end: np.ndarray | None = None
    for seg in segments:
        if seg.is_dwell:
            q_hold = seg.q[0] if q_end is None else q_end
            out.append(TimedSegment(seg.phase, t, seg.dwell_s, q_hold=q_hold, gripper=seg.gripper))
            t += seg.dwell_s
            continue
        q = np.asarray(seg.q, dtype=float)
        if q_end is not None and np.max(np.abs(q[0] - q_end)) > 0.0:
            q = np.vstack([q_end, q])
        v = vmax if seg.max_velocity is None else np.minimum(vmax, seg.max_velocity)
        a = amax if seg.max_acceleration is None else np.minimum(amax, seg.max_acceleration)
        traj, path, ss, wp = time_path(q, v, a)
        T = float(traj.duration)  # type: ignore[attr-defined]
        out.append(TimedSegment(seg.phase, t, T, traj, None, ss, wp, path, gripper=seg.gripper))
        t += T
        q_end = np.asarray(traj(T), dtype=float)  # type: ignore[operator]
        q_end = wp[-1].copy() if np.max(np.abs(q_end - wp[-1])) < 1e-9 else q_end
    return out
