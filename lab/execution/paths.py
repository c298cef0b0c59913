"""Joint-space paths the executor follows, timed under the data sheet's speed limits.

POSITION_CONTROL ignores the URDF velocity limits, so a path is retimed
here before it is commanded: uniformly, so its shape (the planned, checked path) is kept, and so
that no joint's speed exceeds a fraction of its data-sheet limit and no joint accelerates faster
than :data:`ACCEL_RAMP_S` allows. The motors are capped at the data-sheet torques, so a path the
drives cannot follow shows up as saturation, not as a superhuman robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lab.check.limits import joint_rates

#: The acceleration bound of a retimed path: no joint accelerates by more than its data-sheet
#: speed per this many seconds (A1: 98°/s per 0.25 s = 392°/s²). The data sheet gives no
#: acceleration limits; the drives' torque caps are the real bound, and a DMP rollout sped up
#: to the speed limits starts with a jerk of some 30 rad/s² in A1 whose reaction saturates A3
#: (faucet_obstacle, seed 10). With this bound no approach of the shipped scenarios saturates
#: a drive under seeds 1-20 (bench/seeds.py).
ACCEL_RAMP_S = 0.25


@dataclass(frozen=True)
class JointPath:
    """A timed joint path: ``t (n,)`` s from 0, ``q (n,7)`` rad, linear between samples."""

    t: np.ndarray
    q: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def dense(self, dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Targets at ``dt, 2 dt, ..., n dt``: positions ``(n,7)`` rad, velocities ``(n,7)`` rad/s.

        Vectorised once per move, so the per-step control cost is an index, not a search.
        """
        t, q = self.t, self.q
        times = np.minimum(dt * np.arange(1, n + 1), t[-1])
        i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 2)
        span = t[i + 1] - t[i]
        s = ((times - t[i]) / span)[:, None]
        pos = q[i] + s * (q[i + 1] - q[i])
        vel = (q[i + 1] - q[i]) / span[:, None]
        vel[dt * np.arange(1, n + 1) >= t[-1]] = 0.0
        return pos, vel


def peak_speed(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Per-joint peak of the finite-difference speed ``(7,)`` rad/s."""
    dt = np.diff(t)
    return np.max(np.abs(np.diff(q, axis=0)) / dt[:, None], axis=0)


def peak_accel(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Per-joint peak of the finite-difference acceleration ``(7,)`` rad/s² (zeros for fewer
    than three samples)."""
    if t.size < 3:
        return np.zeros(q.shape[1])
    return np.max(np.abs(joint_rates(t, q)[1]), axis=0)


def retime(
    t: np.ndarray,
    q: np.ndarray,
    max_speed: np.ndarray,
    speed_fraction: float,
    min_duration: float = 0.2,
    accel_ramp_s: float = ACCEL_RAMP_S,
    *,
    slow_only: bool = False,
) -> JointPath:
    """Scale time uniformly so the peak joint speed is ``speed_fraction`` of its limit, or
    slower where the acceleration bound ``max_speed / accel_ramp_s`` needs it.

    The shape of the path and its relative speed profile (a DMP's smooth bell) are kept; the
    path may get faster or slower than planned (a time scale ``k`` divides speeds by ``k`` and
    accelerations by ``k²``). ``t (n,)`` s, ``q (n,7)`` rad; ``accel_ramp_s = 0``: no
    acceleration bound. ``slow_only``: a path that already fits keeps its timing (a move
    timed by its own rule, e.g. the axis moves' TCP speed, is only ever slowed down).
    """
    t = np.asarray(t, dtype=float) - float(t[0])
    q = np.asarray(q, dtype=float)
    if t.size < 2 or t[-1] <= 0:
        raise ValueError("a joint path needs at least two samples over a positive duration")
    ratio = float(np.max(peak_speed(t, q) / (speed_fraction * max_speed)))
    scale = max(ratio, min_duration / float(t[-1]))
    if accel_ramp_s > 0:
        accel_ratio = float(np.max(peak_accel(t, q) * accel_ramp_s / max_speed))
        scale = max(scale, float(np.sqrt(accel_ratio)))
    if slow_only:
        scale = max(scale, 1.0)
    return JointPath(t * scale, q)


def trim_still_tail(path: JointPath, tol_rad: float) -> JointPath:
    """End ``path`` where all its remaining motion is within ``tol_rad`` of its last sample.

    A DMP rollout runs to its settle time, long after the arm has stopped moving; following
    that still tail costs simulated (and wall) time and measures nothing. The kept samples are
    ``q[:k]`` plus the path's own last sample at ``t[k]``, where ``k`` is the first sample from
    which every later one is within ``tol_rad`` (every joint) of the end: the trimmed path
    ends exactly where the original does and deviates from it by at most ``tol_rad`` per joint
    (its last segment's speed differs from the original's ``q[k-1] -> q[k]`` by at most
    ``tol_rad`` over that segment's duration). A path that moves by more than ``tol_rad``
    in its last segment is returned unchanged.
    """
    q = path.q
    dev = np.max(np.abs(q - q[-1]), axis=1)
    still = np.flatnonzero(np.maximum.accumulate(dev[::-1])[::-1] > tol_rad)
    k = int(still[-1]) + 1 if still.size else 0
    k = max(k, 1)
    if k >= q.shape[0] - 1:
        return path
    return JointPath(path.t[: k + 1].copy(), np.vstack([q[:k], q[-1:]]))


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk blend ``10 s^3 - 15 s^4 + 6 s^5`` of ``s`` in [0, 1] (peak rate 1.875)."""
    return 10 * s**3 - 15 * s**4 + 6 * s**5
