"""Check a trajectory file before anything moves: joint ranges, speeds, accelerations and the
FCL clearance of its densely sampled motion.

Why the file and not the plan: the file is what a controller will execute, and a file can be
edited. Speeds and accelerations are taken from the file's positions by finite differences (and
from its stated velocities, when it has them), so an edit of either shows. The clearance is the
checker's certified sweep (:func:`lab.check.clearance.sweep_clearance`) over the file's own
samples, not the planner's waypoints: against the scenario's obstacles along the whole motion,
and against the static set-up (pedestal, fixture, object) during the approach, before the pads
reach the part on purpose. The gripper is modelled open throughout (the closed fingers lie
inside that envelope, so the figure is conservative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lab.check.clearance import TOL_M, ClearanceResult, self_collision_pairs, sweep_clearance
from lab.check.collision_model import RobotCollisionModel
from lab.check.limits import LIMIT_TOLERANCE, joint_rates, over_limit
from lab.check.scene import build_scene
from lab.export.limits import ExportLimits
from lab.export.motion import finger_opening_m
from lab.export.trajectory import Trajectory
from lab.scenario import Scenario


@dataclass(frozen=True)
class ClearanceFigure:
    """Least distance [m] (None: nothing to measure), the robot body, the scene body, when."""

    min_m: float | None
    link: str | None
    body: str | None
    time_s: float | None
    samples: int
    queries: int

    @classmethod
    def of(cls, cr: ClearanceResult) -> ClearanceFigure:
        return cls(
            cr.min_clearance_m, cr.min_body, cr.min_obstacle, cr.min_time_s, cr.samples, cr.queries
        )


@dataclass(frozen=True)
class TrajectoryCheck:
    """Peak ratios per joint (to the data-sheet speed and the acceleration limit), the joint
    range reached [rad], the clearances, and every reason to refuse the file."""

    velocity_ratio: np.ndarray
    acceleration_ratio: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    obstacles: ClearanceFigure
    approach_static: ClearanceFigure
    reasons: list[str] = field(default_factory=list)

    @property
    def accepted(self) -> bool:
        return not self.reasons


def _rates(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Speeds and accelerations ``(n,7)`` from the positions (and the stated velocities)."""
    qd, qdd = joint_rates(traj.t, traj.q)
    qd = np.where(np.abs(traj.qd) > np.abs(qd), traj.qd, qd)
    return qd, qdd


def _limit_reasons(
    traj: Trajectory, lim: ExportLimits, qd: np.ndarray, qdd: np.ndarray
) -> list[str]:
    out: list[str] = []
    t = traj.t
    for j, name in enumerate(lim.names):
        k = int(np.argmax(np.abs(qd[:, j])))
        if over_limit(abs(qd[k, j]), lim.velocity[j]):
            out.append(
                f"{name} at {math.degrees(abs(qd[k, j])):.1f} deg/s exceeds its "
                f"{math.degrees(lim.velocity[j]):.0f} deg/s data-sheet speed at t = {t[k]:.3f} s"
            )
        k = int(np.argmax(np.abs(qdd[:, j])))
        if over_limit(abs(qdd[k, j]), lim.acceleration[j]):
            out.append(
                f"{name} accelerates at {math.degrees(abs(qdd[k, j])):.0f} deg/s² beyond its "
                f"{math.degrees(lim.acceleration[j]):.0f} deg/s² limit at t = {t[k]:.3f} s"
            )
        lo, hi = lim.lower[j], lim.upper[j]
        a, b = float(traj.q[:, j].min()), float(traj.q[:, j].max())
        if a < lo - LIMIT_TOLERANCE * abs(lo) or b > hi + LIMIT_TOLERANCE * abs(hi):
            out.append(
                f"{name} spans [{math.degrees(a):.1f}, {math.degrees(b):.1f}] deg, outside its "
                f"[{math.degrees(lo):.0f}, {math.degrees(hi):.0f}] deg range"
            )
    return out


def _approach_end(traj: Trajectory) -> float:
    """When the approach phase ends (the next phase's start; the end if it is the only one)."""
    for a, b in zip(traj.phases, traj.phases[1:], strict=False):
        if a.phase == "approach":
            return b.time_s
    return traj.duration


def _clearance_reasons(fig: ClearanceFigure, margin: float, what: str) -> list[str]:
    if fig.min_m is None or fig.min_m >= margin:
        return []
    if fig.min_m < 0:
        how = f"penetrates '{fig.body}' by {-fig.min_m * 1000:.1f} mm"
    else:
        how = f"comes {fig.min_m * 1000:.1f} mm from '{fig.body}' (< {margin * 1000:g} mm margin)"
    return [f"{what}: {fig.link} {how} at t = {fig.time_s:.3f} s"]


def check_trajectory(
    scenario: Scenario, traj: Trajectory, lim: ExportLimits, geometry: tuple = ()
) -> TrajectoryCheck:
    """Every check of a trajectory file for ``scenario`` (``geometry``: the world's static
    collision shapes, ``lab.sim.world.World.geometry``)."""
    qd, qdd = _rates(traj)
    reasons = _limit_reasons(traj, lim, qd, qdd)
    model = RobotCollisionModel(finger_position_m=finger_opening_m(scenario))
    pairs = self_collision_pairs(model)[0]
    margin = float(scenario.checks.clearance_margin_m)
    obstacles = sweep_clearance(
        model, build_scene(scenario), traj.t, traj.q, margin, self_pairs=pairs, tol_m=TOL_M
    )
    ob = ClearanceFigure.of(obstacles)
    reasons += _clearance_reasons(ob, margin, "clearance")
    for p in obstacles.self_pairs[:3]:
        reasons.append(f"self-collision: {p.a} touches {p.b} at t = {p.t_s:.3f} s")
    end = _approach_end(traj)
    m = traj.t <= end + 1e-9
    statics = [g for g in geometry if not str(g.name).startswith("obstacle:")]
    st = ClearanceFigure(None, None, None, None, 0, 0)
    if statics and np.count_nonzero(m) >= 2:
        scene = build_scene(scenario, statics)
        only_static = type(scene)(
            tuple(b for b, k in zip(scene.bodies, scene.kinds, strict=True) if k == "static"),
            tuple(k for k in scene.kinds if k == "static"),
        )
        st = ClearanceFigure.of(
            sweep_clearance(model, only_static, traj.t[m], traj.q[m], margin, tol_m=TOL_M)
        )
        reasons += _clearance_reasons(st, margin, "approach clearance to the set-up")
    v_ratio = np.max(np.abs(qd), axis=0) / lim.velocity
    a_ratio = np.max(np.abs(qdd), axis=0) / lim.acceleration
    return TrajectoryCheck(
        v_ratio, a_ratio, traj.q.min(axis=0), traj.q.max(axis=0), ob, st, reasons
    )
